cmake_minimum_required(VERSION 3.20)
project(reliefdf VERSION 0.1.0 DESCRIPTION "Distance volumes for per-pixel displacement mapping" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Included with add_subdirectory() by another project, reliefdf builds only what an engine links:
# the runtime (reliefdf::runtime) and the volume readers/writers (reliefdf::volume_io).
if(PROJECT_IS_TOP_LEVEL)
  set(reliefdf_full_default ON)
  set(reliefdf_runtime_only_default OFF)
else()
  set(reliefdf_full_default OFF)
  set(reliefdf_runtime_only_default ON)
endif()
option(RELIEFDF_RUNTIME_ONLY "Build only the runtime libraries (no baker, CLI, tests, benchmarks)" ${reliefdf_runtime_only_default})
option(RELIEFDF_BUILD_TESTS "Build the test suite" ${reliefdf_full_default})
option(RELIEFDF_BUILD_BENCHMARKS "Build the benchmarks (bench/)" ${reliefdf_full_default})
option(RELIEFDF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RELIEFDF_FUZZ "Build the libFuzzer targets (clang; implies RELIEFDF_SANITIZE; see scripts/fuzz.sh)" OFF)
# The Python package (python/, built by scikit-build-core from pyproject.toml): only the libraries
# the extension module links, and the module; no CLI, tests or benchmarks.
option(RELIEFDF_PYTHON "Build only the Python extension module and the libraries it links" OFF)
# The extension module inside a full build, against its shared libraries: the fast test tier tests the
# Python package from build/python/package/ without building a wheel (scripts/test_python.sh).
option(RELIEFDF_PYTHON_MODULE "Also build the Python extension module (needs nanobind on Python_EXECUTABLE)" OFF)
# Shared by default (FindOpenVDB would force it anyway); the installed package relies on it.
option(BUILD_SHARED_LIBS "Build shared libraries" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(RELIEFDF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RELIEFDF_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  set(RELIEFDF_SANITIZE ON CACHE BOOL "" FORCE)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer's guidance in all of reliefdf
endif()
if(RELIEFDF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_compile_options(-fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/cmake/sanitizer-ignorelist.txt)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
# The installed CLI finds the installed libraries next to it.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ReliefdfDependencies)

if(RELIEFDF_PYTHON)
  # The module links reliefdf's libraries statically (FindOpenVDB set BUILD_SHARED_LIBS above), so
  # that the package is one self-contained extension next to its Python files.
  set(BUILD_SHARED_LIBS OFF)
  add_subdirectory(runtime)
  add_subdirectory(io)
  add_subdirectory(image)
  add_subdirectory(reference)
  add_subdirectory(bake)
  add_subdirectory(eval)
  add_subdirectory(python)
  return()
endif()

add_subdirectory(runtime)
add_subdirectory(io)
add_subdirectory(runtime/shaders)
if(NOT RELIEFDF_RUNTIME_ONLY)
  add_subdirectory(image)
  add_subdirectory(reference)
  add_subdirectory(bake)
  add_subdirectory(runtime/gl)  # optional: only where EGL and libepoxy are found
  add_subdirectory(eval)        # after runtime/gl: compare --gpu's entries where reliefdf_gl is built
  add_subdirectory(cli)
  if(RELIEFDF_PYTHON_MODULE)
    add_subdirectory(python)
  endif()
  add_subdirectory(data)
  if(RELIEFDF_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
  if(RELIEFDF_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(RELIEFDF_BUILD_TESTS OR RELIEFDF_FUZZ)
    add_subdirectory(tests/fuzz)
  endif()
endif()

# find_package(reliefdf) after `cmake --install`: targets reliefdf::runtime and reliefdf::volume_io.
include(CMakePackageConfigHelpers)
set(RELIEFDF_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/reliefdf)
install(EXPORT reliefdfTargets NAMESPACE reliefdf:: DESTINATION ${RELIEFDF_CMAKE_DIR})
configure_package_config_file(cmake/reliefdfConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/reliefdfConfig.cmake
  INSTALL_DESTINATION ${RELIEFDF_CMAKE_DIR} PATH_VARS RELIEFDF_SHADER_INSTALL_DIR)
# From source, the shader directory is the GLSL in the tree (the HLSL/MSL are in the build tree).
if(NOT PROJECT_IS_TOP_LEVEL)
  set(RELIEFDF_SHADER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/runtime/shaders PARENT_SCOPE)
endif()
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/reliefdfConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/reliefdfConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/reliefdfConfigVersion.cmake
  DESTINATION ${RELIEFDF_CMAKE_DIR})
