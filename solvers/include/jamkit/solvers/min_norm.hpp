// jamkit::solvers minimum-norm correction — the smallest dx (Euclidean norm) with E dx = r.
//
// dx = E^T y with (E E^T) y = r: the normal equations of the second kind. What callers use it
// for: the nearest point of an affine set {x : E x = b} to a given x0 (dx for r = b - E x0),
// e.g. the equality part of a force state's distance to its admissible set.
//
// Two backends run the same interface (and the same tests):
//   * cholmod — sparse Cholesky of E E^T + delta I by CHOLMOD (it factors E E^T from E itself,
//               never forming the product), solvers/src/min_norm_cholmod.cpp;
//   * dense   — Eigen's complete orthogonal decomposition of a dense copy of E (the reference on
//               small systems), solvers/src/min_norm_dense.cpp.
// Dependent rows make E E^T singular. The cholmod backend then solves by iterated Tikhonov
// regularization, y_{k+1} = y_k + (E E^T + delta I)^{-1} (r - E E^T y_k), y_0 = 0: each step
// shrinks the error along an eigenvector of E E^T with eigenvalue lambda by delta / (lambda +
// delta), and E^T annihilates the directions with lambda = 0, so dx converges to the
// minimum-norm solution in a few steps for consistent r. An inconsistent r (no dx solves it)
// shows as a residual ||E dx - r|| that does not go to zero: the caller decides.
//
//   solvers::MinNormReport c = solvers::solve_min_norm(e, r, {});
//   // c.x = dx, c.residual_norm = ||E dx - r||, c.termination == "ok"
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers {

enum class MinNormBackend { cholmod, dense };
const char* to_string(MinNormBackend b);

struct MinNormOptions {
  MinNormBackend backend = MinNormBackend::cholmod;  // dense costs O(m n min(m, n)): small only
  // delta / max_i (E E^T)_ii of the cholmod backend: large enough that the factorization of a
  // singular E E^T stays stable (pivots >= delta >> eps ||E E^T||), small enough that a few
  // refinement steps reach the minimum-norm solution.
  double regularization = 1e-10;
  int max_refinements = 20;          // iterated-Tikhonov steps (cholmod); each is one solve
  double tolerance = 1e-15;          // stop refining once ||E dx - r|| <= tolerance ||r||
  void validate() const;             // throws core::InputError naming the field
};

struct MinNormReport {
  std::string backend;               // "cholmod" / "dense"
  std::vector<double> x;             // dx, size cols
  double residual_norm = kNaN;       // ||E dx - r||
  double rhs_norm = kNaN;            // ||r||
  double regularization_used = kNaN; // absolute delta (cholmod), 0 (dense)
  std::int64_t refinements = -1;     // solves after the first (cholmod), 0 (dense)
  double factorize_s = kNaN, solve_s = kNaN, seconds = kNaN;
  std::string termination;           // "ok" or "failed: ..."
};

MinNormReport solve_min_norm(const SparseMatrix& e, std::span<const double> r, const MinNormOptions& opt);

// The backends themselves (solve_min_norm dispatches on opt.backend).
MinNormReport min_norm_cholmod(const SparseMatrix& e, std::span<const double> r, const MinNormOptions& opt);
MinNormReport min_norm_dense(const SparseMatrix& e, std::span<const double> r, const MinNormOptions& opt);

}  // namespace jamkit::solvers
