# jamkit::engine — the DEM engine: contact laws, neighbour lists, relaxers, the compression
# protocol (docs/engine.md).
add_library(jamkit_engine
  src/placement.cpp
  src/protocol.cpp
  src/relax.cpp
  src/simulation.cpp
  src/threads.cpp
)
add_library(jamkit::engine ALIAS jamkit_engine)
target_include_directories(jamkit_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_engine PUBLIC jamkit::core PRIVATE OpenMP::OpenMP_CXX jamkit_warnings)
