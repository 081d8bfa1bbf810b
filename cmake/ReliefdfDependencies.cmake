# Finds the Debian 12 packages reliefdf builds against and papers over two packaging faults.

# Before OpenVDB: FindOpenVDB defines a partial TBB::tbb of its own when TBB is not found yet.
find_package(TBB REQUIRED CONFIG)
find_package(Threads REQUIRED)

# libopenvdb-dev 10.0.1 ships only FindOpenVDB.cmake, in a directory CMake does not search.
find_path(RELIEFDF_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATHS /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/aarch64-linux-gnu/cmake/OpenVDB
        /usr/local/lib/cmake/OpenVDB /usr/lib/cmake/OpenVDB
  NO_DEFAULT_PATH)
if(RELIEFDF_OPENVDB_MODULE_DIR)
  list(APPEND CMAKE_MODULE_PATH "${RELIEFDF_OPENVDB_MODULE_DIR}")
endif()
find_package(OpenVDB REQUIRED)   # needs Boost.Iostreams (libboost-iostreams-dev)

find_package(OpenEXR REQUIRED CONFIG)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of the .vdb integrity trailer
find_package(Imath REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)  # the JSON of the .ktx2 metadata (reliefdf_volume_io) and the CLI

# The rest is for the baker, the CLI, the tests and the benchmarks.
if(RELIEFDF_RUNTIME_ONLY)
  return()
endif()

# libopenimageio-dev 2.4.7 exports /usr/include/opencv4 as an include directory of its target;
# CMake refuses imported targets with missing include paths, so drop the ones that do not exist.
find_package(OpenImageIO REQUIRED CONFIG)
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    set(kept "")
    foreach(d IN LISTS dirs)
      if(EXISTS "${d}")
        list(APPEND kept "${d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${kept}")
  endif()
endforeach()

find_package(CGAL REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)

# Debian's python3-openvdb installs pyopenvdb for the system interpreter only (a pyenv python3 on PATH
# does not see it), hence an absolute path rather than find_package(Python3). Tests and the fuzz seed
# corpora use it.
set(RELIEFDF_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python interpreter that can import pyopenvdb")
