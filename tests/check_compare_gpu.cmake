# ctest driver (cli.compare_gpu): `reliefdf compare --gpu` reports the GLSL tracer's rows next to the
# CPU's, with no tunnelled ray and hits as exact as float allows; without an EGL vendor it fails
# with exit code 1 and one line.   -DCLI=reliefdf -DDATA=data -DWORK=dir
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${CLI} bake ${DATA}/studs.png -o ${WORK}/studs.vdb --variant both --resize 32x32 --slices 8
                        --cones 4 --cone-sectors 2 --directions 24 --quiet RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bake failed: ${err}")
endif()
execute_process(COMMAND ${CLI} compare ${WORK}/studs.vdb --rays 5000 --gpu --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compare --gpu failed (${rc}): ${err}")
endif()
string(JSON renderer GET "${out}" gpu_renderer)
message(STATUS "GL renderer: ${renderer}")
foreach(variant donnelly refined cones)
  foreach(row ${variant} gpu_${variant} gpu_hw_${variant})
    string(JSON tunneled GET "${out}" variants ${row} tunneled)
    string(JSON max_error GET "${out}" variants ${row} max_error)
    if(NOT tunneled EQUAL 0 OR max_error GREATER 1e-3)
      message(FATAL_ERROR "${row}: ${tunneled} tunnelled rays, max error ${max_error}")
    endif()
  endforeach()
  # The manual lookups take the CPU's steps (on >= 99 % of rays): the step percentiles agree.
  foreach(key p50_steps p90_steps)
    string(JSON cpu GET "${out}" variants ${variant} ${key})
    string(JSON gpu GET "${out}" variants gpu_${variant} ${key})
    if(NOT cpu EQUAL gpu)
      message(FATAL_ERROR "${variant}: ${key} ${cpu} on the CPU, ${gpu} with the manual GLSL lookups")
    endif()
  endforeach()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -E env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json
                        ${CLI} compare ${WORK}/studs.vdb --rays 100 --gpu
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(REGEX MATCHALL "\n" breaks "${err}")
list(LENGTH breaks lines)
if(NOT rc EQUAL 1 OR NOT lines EQUAL 1 OR NOT err MATCHES "^reliefdf: error: no OpenGL 4.3 context: ")
  message(FATAL_ERROR "without an EGL vendor: exit ${rc}, stderr '${err}'")
endif()
