configure_file(include/jamkit/core/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/jamkit/version.hpp @ONLY)

add_library(jamkit_core
  src/error.cpp
  src/lammps_data.cpp
  src/lammps_dump.cpp
  src/packing.cpp
  src/run_store.cpp
  src/scene.cpp
  src/validate_packing.cpp
  src/study.cpp
  src/net_loads.cpp
)
add_library(jamkit::core ALIAS jamkit_core)
target_include_directories(jamkit_core PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(jamkit_core
  PUBLIC fmt::fmt
  PRIVATE jamkit_warnings jamkit_hdf5 PkgConfig::TOMLPP)
