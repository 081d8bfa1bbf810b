# The subcommands and their parser, apart from main() so the fuzz harness can link the parser.
add_library(reliefdf_cli STATIC command_line.cpp bake_command.cpp bake_options.cpp bake_job.cpp file_identity.cpp bake_manifest.cpp info_command.cpp compare_command.cpp compare_plot.cpp render_command.cpp
  image_output.cpp volume_input.cpp progress_bar.cpp)
target_include_directories(reliefdf_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(reliefdf_cli PUBLIC reliefdf_eval reliefdf_bake reliefdf_image reliefdf_volume_io
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb OpenImageIO::OpenImageIO OpenEXR::OpenEXR)
target_compile_definitions(reliefdf_cli PRIVATE RELIEFDF_VERSION="${PROJECT_VERSION}")

add_executable(reliefdf main.cpp)
target_link_libraries(reliefdf PRIVATE reliefdf_cli)
install(TARGETS reliefdf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# compare --gpu: the GLSL tracer, where reliefdf_gl is built (runtime/gl).
if(TARGET reliefdf_gl)
  target_link_libraries(reliefdf_cli PUBLIC reliefdf_gl)
  target_compile_definitions(reliefdf_cli PRIVATE RELIEFDF_HAVE_GL=1)
endif()
