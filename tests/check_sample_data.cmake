# ctest -R data.generated: the sample maps and colour textures in data/ are what their generator
# (data/make_samples.cpp, from data/sample_maps.h) makes: every pixel equal, by oiiotool --diff.
# cmake -DGENERATOR=<reliefdf_make_samples> -DOIIOTOOL=<oiiotool> -DDATA=<data dir> -DWORK=<scratch dir>
#       -P check_sample_data.cmake
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${GENERATOR} ${WORK} RESULT_VARIABLE code ERROR_VARIABLE err)
if(NOT code EQUAL 0)
  message(FATAL_ERROR "the generator failed (${code}): ${err}")
endif()
file(GLOB generated RELATIVE ${WORK} ${WORK}/*.png)
file(GLOB committed RELATIVE ${DATA} ${DATA}/*.png)
if(NOT generated STREQUAL committed)
  message(FATAL_ERROR "the generator writes [${generated}], data/ holds [${committed}]")
endif()
foreach(name IN LISTS generated)
  execute_process(COMMAND ${OIIOTOOL} ${WORK}/${name} ${DATA}/${name} --diff --fail 0 --failpercent 0
                  RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(SEND_ERROR "data/${name} differs from what the generator makes: ${out}${err}")
  endif()
endforeach()
