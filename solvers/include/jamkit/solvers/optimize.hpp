// jamkit::solvers optimisation — linear and smooth nonlinear programs with bounds and linear
// constraints, solved by Ipopt's interior-point method (backend: solvers/src/optimize_ipopt.cpp).
//
//   minimise   c.x + 1/2 sum_i q_i x_i^2 + g(x)
//   subject to lower <= x <= upper,   constraint_lower <= G x <= constraint_upper
//
// An equality row has constraint_lower == constraint_upper; +-infinity means no bound. With no
// g the Hessian is the constant diag(q) and Ipopt is told so (an LP or a diagonal QP); with g
// the Hessian is approximated by L-BFGS. Ipopt prints nothing unless `verbose`.
//
//   solvers::Program p;  p.n_variables = 2;  p.linear = {1, 1};
//   p.lower = {0, 0};    p.constraints = G;  p.constraint_lower = p.constraint_upper = {1};
//   solvers::OptimizeReport r = solvers::optimize(p, {});
//   if (r.status == solvers::OptimizeStatus::optimal) use(r.x);
#pragma once

#include "jamkit/core/termination.hpp"

#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Program {
  std::size_t n_variables = 0;
  std::vector<double> lower, upper;        // size n, or empty for free variables
  SparseMatrix constraints;                // G, m x n (m = 0: bounds only)
  std::vector<double> constraint_lower, constraint_upper;  // size m
  std::vector<double> linear;              // c, size n or empty
  std::vector<double> quadratic_diagonal;  // q, size n or empty (q_i >= 0 for a convex QP)
  // Optional smooth nonlinear term g(x) and its gradient (both set, or neither).
  std::function<double(std::span<const double>)> objective;
  std::function<void(std::span<const double>, std::span<double>)> gradient;
};

// A previous solution to start from (the x and multipliers of an OptimizeReport).
struct WarmStart {
  std::vector<double> x, bound_lower_multipliers, bound_upper_multipliers, constraint_multipliers;
};

struct OptimizeOptions {
  double tol = 1e-8;             // Ipopt `tol` (scaled KKT error); 100x looser saves ~30% iterations
  double constraint_tol = 1e-8;  // Ipopt `constr_viol_tol`: max |G x - bounds| accepted
  int max_iterations = 3000;     // Ipopt `max_iter`
  double max_seconds = 1e6;      // Ipopt `max_cpu_time`
  bool verbose = false;          // Ipopt's own iteration log (print_level 5) instead of silence
  // Start from WarmStart's x and multipliers (Ipopt warm_start_init_point): fewer iterations
  // when the new program is close to the old one; ignored without a WarmStart.
  bool warm_start = true;
  // Mehrotra's predictor-corrector (Ipopt mehrotra_algorithm): for LPs and convex QPs only
  // (ignored with a nonlinear objective); usually far fewer iterations on LPs.
  bool mehrotra = false;
  // MUMPS's MC64 permutation and scaling of the KKT matrix (Ipopt mumps_permuting_scaling and
  // mumps_scaling, both automatic) before each analysis; false: none. Measured on the N = 14,200
  // indeterminacy LP: 4 s of every solve's start (docs/benchmarks.md), the same iterations.
  bool mumps_scaling = true;
  // Ipopt's least-squares estimate of the initial constraint multipliers (one more KKT analysis
  // and factorization); false: start from zero multipliers (Ipopt constr_mult_init_max = 0).
  bool least_squares_multipliers = true;
  void validate() const;  // throws core::InputError naming the field
};

// How an optimization ended: the project's one termination enum (core/termination.hpp), here
// optimal, acceptable (converged to Ipopt's acceptable level only), infeasible, unbounded,
// max_iterations, max_time, too_few_degrees_of_freedom (more equalities than variables),
// invalid_problem (sizes inconsistent, NaN in the data, bounds crossed), failed (any other
// Ipopt failure), not_run; to_string gives the JSON names.
using OptimizeStatus = core::Termination;
using core::to_string;

struct OptimizeReport {
  OptimizeStatus status = OptimizeStatus::not_run;
  std::string library_status;            // Ipopt's own return code name
  std::int64_t iterations = -1;
  double objective = kNaN;
  double constraint_violation = kNaN;  // max over rows of the distance of G x to its bounds
  double bound_violation = kNaN;       // max over variables of the distance to its bounds
  double seconds = kNaN;
  std::vector<double> x, bound_lower_multipliers, bound_upper_multipliers, constraint_multipliers;
  WarmStart warm_start() const { return {x, bound_lower_multipliers, bound_upper_multipliers, constraint_multipliers}; }
};

OptimizeReport optimize(const Program& p, const OptimizeOptions& opt, const WarmStart* start = nullptr);

}  // namespace jamkit::solvers
