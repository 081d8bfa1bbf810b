# docs/cli.md held to the command line (tests/check_cli_docs.py); include()d at the end of
# tests/CMakeLists.txt. Both run the built CLI, so they carry the cli label.
#  - docs.cli_flags: every flag of `reliefdf <command> --help` is documented, and every documented flag exists.
#  - docs.manifest_keys: the documented manifest keys are the keys `bake --manifest` accepts.
add_test(NAME docs.cli_flags
  COMMAND ${RELIEFDF_SYSTEM_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/check_cli_docs.py flags
          $<TARGET_FILE:reliefdf> ${PROJECT_SOURCE_DIR}/docs/cli.md)
add_test(NAME docs.manifest_keys
  COMMAND ${RELIEFDF_SYSTEM_PYTHON} ${CMAKE_CURRENT_LIST_DIR}/check_cli_docs.py manifest-keys
          $<TARGET_FILE:reliefdf> ${PROJECT_SOURCE_DIR}/docs/cli.md ${CMAKE_CURRENT_BINARY_DIR}/docs-manifest-keys)
set_tests_properties(docs.cli_flags PROPERTIES LABELS cli TIMEOUT 120)
set_tests_properties(docs.manifest_keys PROPERTIES LABELS cli TIMEOUT 600)
