# ctest driver of consumer.installed_headers: `cmake --install BUILD_DIR` into WORK_DIR/prefix, then
# builds tests/consumer/installed_headers against it, which compiles each installed header on its own.
# The prefix must hold the public headers (a few named below) under reliefdf/runtime/ and
# reliefdf/io/, and no internal header (io/internal/, io/src/, runtime/src/) nor any other directory.
cmake_policy(VERSION 3.20)  # IN_LIST
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_installed_headers.cmake needs -D${var}=...")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})

include(${CMAKE_CURRENT_LIST_DIR}/../run_command.cmake)

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
file(GLOB_RECURSE installed RELATIVE ${WORK_DIR}/prefix/include ${WORK_DIR}/prefix/include/*)
message(STATUS "installed headers:\n  ${installed}")
foreach(header reliefdf/runtime/volume.h reliefdf/runtime/relief_tracer.h reliefdf/runtime/texture/texture_filter.h
               reliefdf/io/volume_io.h reliefdf/io/atomic_file.h)
  if(NOT header IN_LIST installed)
    message(FATAL_ERROR "the public header ${header} is not installed")
  endif()
endforeach()
foreach(header IN LISTS installed)
  get_filename_component(name ${header} NAME)
  if(name MATCHES "^(exr_file_check|compression_limit|file_bytes|formats|metadata_reader|vdb_trailer|zero_padded_input|ray_lanes)\\.h$"
     OR NOT header MATCHES "^reliefdf/(runtime|io)/")
    message(FATAL_ERROR "${header} is installed, but it is not a public header of reliefdf::runtime or reliefdf::volume_io")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer/installed_headers -B ${WORK_DIR}/build -G Ninja
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
# -k 0: every header that does not compile on its own is reported, not just the first.
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build -- -k 0)
