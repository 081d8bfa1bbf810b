# reliefdf_eval: the evaluation harness (static, not installed): the comparison of `reliefdf compare`
# (the rays and their exact hits, the method table of our variants and the baselines, the statistics
# of each method), and the image metrics of the benches and the Python package (PSNR, SSIM). Headers
# in include/reliefdf/eval/.
add_library(reliefdf_eval STATIC src/scene.cpp src/ray_set.cpp src/methods.cpp src/gpu_methods.cpp src/statistics.cpp
  src/budget_curve.cpp src/heatmap.cpp src/image_metrics.cpp)
target_include_directories(reliefdf_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(reliefdf_eval PUBLIC reliefdf_runtime PRIVATE reliefdf_reference reliefdf_bake TBB::tbb)
# The GLSL tracer's entries (compare --gpu), where reliefdf_gl is built (runtime/gl).
if(TARGET reliefdf_gl)
  target_link_libraries(reliefdf_eval PRIVATE reliefdf_gl)
  target_compile_definitions(reliefdf_eval PRIVATE RELIEFDF_HAVE_GL=1)
endif()
