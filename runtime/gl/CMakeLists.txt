# reliefdf_gl: the GLSL tracer run headless in a surfaceless EGL context (tests, `compare --gpu`,
# benchmarks). Optional: built when pkg-config finds EGL and libepoxy.
option(RELIEFDF_GL "Build reliefdf_gl (and compare/render --gpu, the GPU tests) where EGL and libepoxy are found" ON)
if(NOT RELIEFDF_GL)
  return()
endif()
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  # GLOBAL: the test of the fragment-shader example draws with GL itself.
  pkg_check_modules(RELIEFDF_EGL QUIET IMPORTED_TARGET GLOBAL egl epoxy)
endif()
if(NOT RELIEFDF_EGL_FOUND)
  message(STATUS "reliefdf: EGL or libepoxy not found (libegl-dev, libepoxy-dev): no reliefdf_gl, GPU tests skipped")
  return()
endif()

set(shader_dir ${PROJECT_SOURCE_DIR}/runtime/shaders)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DNAMESPACE=reliefdf::gl::shaders
          "-DINPUTS=kTraceLibrary=${shader_dir}/reliefdf_trace.glsl\;kTraceBatch=${shader_dir}/reliefdf_trace_batch.comp.glsl\;kParallaxExample=${shader_dir}/examples/relief_parallax.frag.glsl"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${shader_dir}/reliefdf_trace.glsl ${shader_dir}/reliefdf_trace_batch.comp.glsl ${shader_dir}/examples/relief_parallax.frag.glsl
          ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the GLSL tracer")

add_library(reliefdf_gl src/egl_context.cpp src/volume_textures.cpp src/gpu_tracer.cpp ${embedded})
add_library(reliefdf::gl ALIAS reliefdf_gl)
target_include_directories(reliefdf_gl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(reliefdf_gl PUBLIC reliefdf_runtime PRIVATE reliefdf_volume_io PkgConfig::RELIEFDF_EGL)
# Installed for the CLI that links it (compare/render --gpu); not exported to find_package(reliefdf).
install(TARGETS reliefdf_gl LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
