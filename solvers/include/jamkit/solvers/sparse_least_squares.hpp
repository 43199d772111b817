// jamkit::solvers sparse least squares — x minimising ||A x - b|| over SuiteSparse SPQR.
//
// For a rank-deficient A any minimiser gives the same A x (the projection of b onto the range of
// A), which is what callers use it for: the distance of a vector to a null space, the part of a
// force state that balances. Backend: solvers/src/qr_spqr.cpp (the same factorization as rank).
//
//   auto r = solvers::solve_sparse_least_squares(a, b, {});
//   // r.x, r.residual_norm = ||A x - b||, r.rank
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers {

struct LeastSquaresOptions {
  double tolerance = -1.0;  // SPQR rank threshold as in RankOptions::tolerance (negative: default)
};

struct LeastSquaresReport {
  std::vector<double> x;                  // a minimiser (basic solution when rank-deficient)
  double residual_norm = kNaN;      // ||A x - b||
  std::int64_t rank = -1;
  double tolerance_used = kNaN;
  double seconds = kNaN;
  std::string termination;                // "ok" or "failed: ..."
};

LeastSquaresReport solve_sparse_least_squares(const SparseMatrix& a, std::span<const double> b,
                                              const LeastSquaresOptions& opt);

}  // namespace jamkit::solvers
