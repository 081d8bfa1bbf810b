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
