# jamkit::solvers — pure numerics behind small interfaces; each backend's .cpp is the only file
# that includes its library's headers. One source per line so parallel additions merge cleanly.
add_library(jamkit_solvers
  src/least_squares_gsl.cpp
)
add_library(jamkit::solvers ALIAS jamkit_solvers)
target_include_directories(jamkit_solvers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_solvers
  PRIVATE GSL::gsl
  PRIVATE Eigen3::Eigen
  PRIVATE jamkit_warnings
)
