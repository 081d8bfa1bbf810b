# Fuzz targets: one LLVMFuzzerTestOneInput per input surface reliefdf exposes.
#  - fuzz_<target> (with -DRELIEFDF_FUZZ=ON and clang): libFuzzer binaries; scripts/fuzz.sh runs them.
#  - fuzz_regression_<target> (any build with tests): replays tests/fuzz/corpus/<target>/, the inputs
#    that once broke reliefdf, and tests/fuzz/seeds/<target>/, the committed seeds the fuzz gate mutates
#    (made by make_seeds.py), in the normal suite (release and sanitizer builds).
set(RELIEFDF_FUZZ_TARGETS read_vdb read_exr read_ktx2 height_map command_line)
set(RELIEFDF_FUZZ_MUTATIONS 20000 CACHE STRING "Inputs per target in the fuzz gate (ctest -L fuzz)")

function(reliefdf_fuzz_target name source)
  set(libraries ${ARGN})
  set(definitions "")
  if(name STREQUAL "read_vdb")
    set(definitions RELIEFDF_FUZZ_EXTENSION=".vdb")
  elseif(name STREQUAL "read_exr")
    set(definitions RELIEFDF_FUZZ_EXTENSION=".exr")
  elseif(name STREQUAL "read_ktx2")
    set(definitions RELIEFDF_FUZZ_EXTENSION=".ktx2")
  endif()
  if(RELIEFDF_BUILD_TESTS)
    add_executable(fuzz_regression_${name} ${source} regression_main.cpp)
    target_link_libraries(fuzz_regression_${name} PRIVATE ${libraries})
    target_compile_definitions(fuzz_regression_${name} PRIVATE ${definitions})
    foreach(set corpus seeds)
      set(test fuzz.${set}.${name})
      if(set STREQUAL "corpus")
        set(test fuzz.regression.${name})
      endif()
      add_test(NAME ${test} COMMAND fuzz_regression_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${set}/${name})
      # Under ASan an allocation past 1 GiB aborts the replay, as -malloc_limit_mb does in scripts/fuzz.sh.
      set_tests_properties(${test} PROPERTIES LABELS unit ENVIRONMENT
        "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:max_allocation_size_mb=1024:allocator_may_return_null=0")
    endforeach()
    # The fuzz gate: RELIEFDF_FUZZ_MUTATIONS fixed mutations (seed_mutator.h) of the seeds and the
    # corpus, with seed 1: the same inputs on every machine, unlike a libFuzzer run (scripts/fuzz.sh).
    add_test(NAME fuzz.mutations.${name}
      COMMAND fuzz_regression_${name} --mutate ${RELIEFDF_FUZZ_MUTATIONS} --seed 1
              ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz.mutations.${name} PROPERTIES LABELS fuzz TIMEOUT 1200 ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:max_allocation_size_mb=1024:allocator_may_return_null=0")
  endif()
  if(RELIEFDF_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_link_libraries(fuzz_${name} PRIVATE ${libraries})
    target_compile_definitions(fuzz_${name} PRIVATE ${definitions})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_targets fuzz_${name})
  endif()
endfunction()

if(RELIEFDF_FUZZ)
  add_custom_target(fuzz_targets)
endif()

reliefdf_fuzz_target(read_vdb fuzz_read_volume.cpp reliefdf_volume_io)
reliefdf_fuzz_target(read_exr fuzz_read_volume.cpp reliefdf_volume_io)
reliefdf_fuzz_target(read_ktx2 fuzz_read_volume.cpp reliefdf_volume_io)
reliefdf_fuzz_target(height_map fuzz_height_map.cpp reliefdf_image)
reliefdf_fuzz_target(command_line fuzz_command_line.cpp reliefdf_cli)
