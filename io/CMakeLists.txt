# reliefdf_volume_io (reliefdf::volume_io): .vdb (OpenVDB), .exr (OpenEXR) and .ktx2 (KTX 2.0) readers and writers.
# Public headers: include/reliefdf/io/ (volume_io.h, atomic_file.h), installed with the package.
# internal/reliefdf/io/ holds the file checks that reliefdf_image shares (exr_file_check.h,
# compression_limit.h): not installed, and given to other targets only through
# reliefdf_io_internal, which is not exported.
add_library(reliefdf_volume_io src/volume_io.cpp src/metadata_reader.cpp src/vdb_format.cpp src/vdb_trailer.cpp src/exr_format.cpp src/exr_file_check.cpp src/ktx2_container.cpp src/ktx2_format.cpp src/file_bytes.cpp src/atomic_file.cpp)
add_library(reliefdf::volume_io ALIAS reliefdf_volume_io)
target_link_libraries(reliefdf_volume_io PUBLIC reliefdf_runtime PRIVATE OpenVDB::openvdb OpenEXR::OpenEXR OpenEXR::OpenEXRCore OpenSSL::Crypto
  nlohmann_json::nlohmann_json)
# KTXwriter names the version that wrote a .ktx2.
target_compile_definitions(reliefdf_volume_io PRIVATE RELIEFDF_VERSION="${PROJECT_VERSION}")
target_include_directories(reliefdf_volume_io
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/internal)
set_target_properties(reliefdf_volume_io PROPERTIES EXPORT_NAME volume_io)

# The internal headers for the libraries of this tree that share the checks (their definitions are
# in reliefdf_volume_io, which such a library links too).
add_library(reliefdf_io_internal INTERFACE)
target_include_directories(reliefdf_io_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/internal)

install(TARGETS reliefdf_volume_io EXPORT reliefdfTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The public headers only: include/reliefdf/io/ (internal/ and src/ are not installed).
install(DIRECTORY include/reliefdf/io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/reliefdf)
