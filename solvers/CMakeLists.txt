# jamkit::solvers — pure numerics behind small interfaces; each backend's .cpp is the only file
# that includes its library's headers. One source per line so parallel additions merge cleanly.
add_library(jamkit_solvers
  src/least_squares_gsl.cpp
  src/sparse_matrix.cpp
  src/rank.cpp
  src/qr_spqr.cpp
  src/qr_dense.cpp
  src/optimize_ipopt.cpp
  src/min_norm.cpp
  src/min_norm_cholmod.cpp
  src/min_norm_dense.cpp
  src/linear_program.cpp
  src/lp_factor_supernodal.cpp
  src/lp_factor_cholmod.cpp
  src/lp_factor_dense.cpp
  src/lp_parallel.cpp
)
add_library(jamkit::solvers ALIAS jamkit_solvers)
target_include_directories(jamkit_solvers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_solvers
  PUBLIC jamkit::core
  PRIVATE GSL::gsl OpenMP::OpenMP_CXX jamkit_suitesparse LAPACK::LAPACK BLAS::BLAS PkgConfig::IPOPT Eigen3::Eigen ${CMAKE_DL_LIBS} jamkit_warnings)
