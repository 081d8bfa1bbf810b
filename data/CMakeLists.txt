# The procedural sample maps (header-only), shared by their PNG generator and the benchmark (bench/).
add_library(reliefdf_sample_maps INTERFACE)
target_include_directories(reliefdf_sample_maps INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# The generator of the sample height maps committed in this directory: reliefdf_make_samples data
add_executable(reliefdf_make_samples make_samples.cpp)
target_link_libraries(reliefdf_make_samples PRIVATE reliefdf_sample_maps OpenImageIO::OpenImageIO)
