# Tests of the .vdb/.exr readers and writers; include()d from tests/CMakeLists.txt.
if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)


add_executable(test_volume_io ${CMAKE_CURRENT_LIST_DIR}/test_volume_io.cpp)
# OpenVDB and OpenEXR directly too: the tests craft malformed files with the plain libraries.
target_link_libraries(test_volume_io PRIVATE reliefdf_volume_io OpenVDB::openvdb OpenEXR::OpenEXR OpenSSL::Crypto reliefdf_test_support
  GTest::gtest_main)
target_compile_definitions(test_volume_io PRIVATE
  RELIEFDF_CHECK_VDB_SCRIPT="${CMAKE_CURRENT_LIST_DIR}/check_vdb.py"
  RELIEFDF_SYSTEM_PYTHON="${RELIEFDF_SYSTEM_PYTHON}")
gtest_discover_tests(test_volume_io DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The .ktx2 format against the float bake it is written from, and against ktx-parse, a KTX 2.0 reader
# not written here (scripts/node_deps.sh installs it into the build tree; Node.js from the system).
find_program(RELIEFDF_NODE node)
if(NOT RELIEFDF_NODE)
  set(RELIEFDF_NODE /usr/bin/node)  # absent: the test fails under RELIEFDF_REQUIRE_TOOLS, else skips
endif()
add_executable(test_ktx2 ${CMAKE_CURRENT_LIST_DIR}/test_ktx2.cpp)
target_link_libraries(test_ktx2 PRIVATE reliefdf_volume_io reliefdf_bake reliefdf_test_support nlohmann_json::nlohmann_json
  OpenEXR::OpenEXR GTest::gtest_main)
target_compile_definitions(test_ktx2 PRIVATE
  RELIEFDF_NODE="${RELIEFDF_NODE}"
  RELIEFDF_NODE_DIR="${CMAKE_BINARY_DIR}/node"
  RELIEFDF_CHECK_KTX2_SCRIPT="${CMAKE_CURRENT_LIST_DIR}/check_ktx2.mjs")
gtest_discover_tests(test_ktx2 DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
