# reliefdf_bake: height map -> distance volumes (the height maps are decoded by reliefdf_image, image/).
# bake_volume() lives here too: its exact Donnelly method needs the CGAL path (reliefdf_reference).
# bake_file() (a file in, a file out, incremental) is built on bake_volume() and the volume writer.
add_library(reliefdf_bake
  src/horizon_bake.cpp
  src/donnelly_distance.cpp
  src/refined_distance.cpp
  src/refined_unsafe.cpp
  src/relaxed_cone_map.cpp
  src/bake_volume.cpp
  src/bake_file.cpp
  src/sha256.cpp)
target_include_directories(reliefdf_bake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# reliefdf_image: bake_file.h names the image readers (image_readers.h) and bake_file() loads the height map.
target_link_libraries(reliefdf_bake PUBLIC reliefdf_runtime reliefdf_image
  PRIVATE reliefdf_reference reliefdf_volume_io TBB::tbb OpenSSL::Crypto nlohmann_json::nlohmann_json)
target_compile_definitions(reliefdf_bake PRIVATE RELIEFDF_VERSION="${PROJECT_VERSION}")

# Installed for the CLI only (its headers are not part of the installed package).
install(TARGETS reliefdf_bake LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
