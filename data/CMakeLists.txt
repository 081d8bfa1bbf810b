# The generator of the sample height maps committed in this directory (scripts/make-samples.sh).
add_executable(reliefdf_make_samples make_samples.cpp)
target_link_libraries(reliefdf_make_samples PRIVATE OpenImageIO::OpenImageIO)
