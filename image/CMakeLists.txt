# reliefdf_image: the checked decoding of height maps and colour textures through OpenImageIO
# (height_map_loader.h, color_image_loader.h, image_readers.h in include/reliefdf/image/).
add_library(reliefdf_image
  src/height_map_loader.cpp
  src/png_file_check.cpp
  src/image_input.cpp
  src/image_signature.cpp
  src/color_image_loader.cpp)
target_include_directories(reliefdf_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Fuzz builds keep stderr around OpenImageIO calls, where a finding's report is printed (image_input.cpp).
if(RELIEFDF_FUZZ)
  target_compile_definitions(reliefdf_image PRIVATE RELIEFDF_FUZZ)
endif()
# reliefdf_volume_io for the checks of io/internal/reliefdf/io/exr_file_check.h (reliefdf_io_internal):
# EXR height maps are checked before OpenImageIO opens them.
target_link_libraries(reliefdf_image PUBLIC reliefdf_runtime PRIVATE reliefdf_volume_io reliefdf_io_internal OpenImageIO::OpenImageIO)

# Installed for the CLI only (its headers are not part of the installed package).
install(TARGETS reliefdf_image LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
