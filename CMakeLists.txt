cmake_minimum_required(VERSION 3.20)
project(reliefdf VERSION 0.1.0 DESCRIPTION "Distance volumes for per-pixel displacement mapping" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RELIEFDF_BUILD_TESTS "Build the test suite" ON)
option(RELIEFDF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(RELIEFDF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ReliefdfDependencies)

add_subdirectory(runtime)
add_subdirectory(bake)
add_subdirectory(cli)
add_subdirectory(data)
add_subdirectory(bench)

if(RELIEFDF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
