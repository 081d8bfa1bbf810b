# The Python package's extension module, reliefdf._reliefdf (nanobind), built by scikit-build-core
# (pyproject.toml at the repository root) with RELIEFDF_PYTHON=ON. It binds the libraries; it does
# not bake, decode or trace by itself.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
# nanobind comes from PyPI (the build requirement in pyproject.toml); its CMake package sits in it.
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_reliefdf NB_STATIC
  src/module.cpp src/errors.cpp src/arguments.cpp src/numpy_arrays.cpp src/volume_binding.cpp src/bake_binding.cpp src/tracer_binding.cpp
  src/metrics_binding.cpp)
target_link_libraries(_reliefdf PRIVATE reliefdf_bake reliefdf_image reliefdf_volume_io reliefdf_runtime reliefdf_eval TBB::tbb)
target_compile_definitions(_reliefdf PRIVATE RELIEFDF_VERSION="${PROJECT_VERSION}")

if(RELIEFDF_PYTHON)
  # The stubs (reliefdf/_reliefdf.pyi) are made from the built module by nanobind's stubgen.
  nanobind_add_stub(_reliefdf_stub MODULE _reliefdf OUTPUT reliefdf/_reliefdf.pyi
    PYTHON_PATH $<TARGET_FILE_DIR:_reliefdf> DEPENDS _reliefdf)

  install(TARGETS _reliefdf LIBRARY DESTINATION reliefdf COMPONENT python)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/reliefdf/_reliefdf.pyi DESTINATION reliefdf COMPONENT python)
else()
  # RELIEFDF_PYTHON_MODULE: the package as it would be installed, in the build tree: the module beside
  # links to the sources' Python files, so that PYTHONPATH=<build>/python/package imports it.
  set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/package/reliefdf)
  file(MAKE_DIRECTORY ${package_dir})
  file(GLOB package_sources RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/reliefdf ${CMAKE_CURRENT_SOURCE_DIR}/reliefdf/*)
  foreach(source ${package_sources})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/reliefdf/${source} ${package_dir}/${source} SYMBOLIC)
  endforeach()
  set_target_properties(_reliefdf PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
endif()
