add_library(jamkit_network
  src/analysis.cpp
  src/rattlers.cpp
  src/force_network.cpp
  src/histogram.cpp
  src/fits.cpp
  src/rigidity.cpp
  src/stress.cpp
  src/clusters.cpp
  src/scaling.cpp
  src/indeterminacy.cpp
)
add_library(jamkit::network ALIAS jamkit_network)
target_include_directories(jamkit_network PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_network PUBLIC jamkit::core jamkit::solvers PRIVATE fmt::fmt OpenMP::OpenMP_CXX jamkit_warnings)
