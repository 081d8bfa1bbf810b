# reliefdf_reference: the CGAL ground truth, the exact (verification) paths: distances to the
# triangulated surface (exact_distance.h) and first ray hits (exact_ray.h), headers in
# include/reliefdf/reference/. CGAL stays in this one target.
add_library(reliefdf_reference src/exact_distance.cpp src/exact_ray.cpp)
target_include_directories(reliefdf_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(reliefdf_reference PUBLIC reliefdf_runtime PRIVATE CGAL::CGAL TBB::tbb)

# Installed for the CLI only (its headers are not part of the installed package).
install(TARGETS reliefdf_reference LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
