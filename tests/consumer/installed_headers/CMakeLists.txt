# Compiles every header the installed package holds on its own: one translation unit per header that
# includes only that header, against the installed tree (find_package(reliefdf); the source tree is on
# no include path). A public header that includes a header the package does not install, or that does
# not include what it uses, fails here. Driven by run_installed_headers.cmake (consumer.installed_headers).
cmake_minimum_required(VERSION 3.20)
project(reliefdf_installed_headers LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

find_package(reliefdf 0.1 REQUIRED CONFIG)

# The include directory of the installed targets (both name the same one).
get_target_property(include_dirs reliefdf::runtime INTERFACE_INCLUDE_DIRECTORIES)
list(GET include_dirs 0 include_dir)
file(GLOB_RECURSE headers RELATIVE ${include_dir} ${include_dir}/reliefdf/*)
if(NOT headers)
  message(FATAL_ERROR "no headers installed under ${include_dir}/reliefdf")
endif()

set(sources "")
foreach(header IN LISTS headers)
  string(MAKE_C_IDENTIFIER ${header} stem)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/tu/${stem}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include \"${header}\"\n")
  list(APPEND sources ${source})
endforeach()
list(LENGTH headers count)
message(STATUS "installed headers: ${count}")

add_library(installed_headers OBJECT ${sources})
target_link_libraries(installed_headers PRIVATE reliefdf::volume_io reliefdf::runtime)
target_compile_options(installed_headers PRIVATE -Wall -Wextra -Wpedantic -Werror)
