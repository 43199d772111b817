// jamkit::solvers weighted nonlinear least squares (trust region), backend: GSL multifit_nlinear.
//
// Minimises chi2(p) = sum_i weight_i r_i(p)^2 over parameters p, optionally inside box bounds.
// Hides GSL entirely (only solvers/src/least_squares_gsl.cpp includes GSL headers); knows nothing
// of particles. Residuals are unweighted (model - data); weights are 1/sigma_i^2.
//
//   solvers::LeastSquaresProblem prob{n_points, 2, residuals_fn, jacobian_fn, weights, bounds};
//   auto rep = solvers::solve_least_squares(prob, std::vector<double>{1.0, 0.5}, {});
//   if (rep.converged) use(rep.parameters, rep.standard_errors, rep.chi2_reduced);
//
// Bounds. GSL has no box constraints, so a bounded parameter p is reparametrised by an
// unconstrained q the trust region works on:
//   lower and upper finite: p = lo + (hi - lo) / (1 + exp(-q))     (logistic)
//   lower only:             p = lo + exp(q)
//   upper only:             p = hi - exp(q)
//   neither:                p = q
// The user's callbacks always see and return the physical p (the Jacobian is dr/dp); the chain
// rule dr/dq = dr/dp * dp/dq is applied here. A parameter that ends within 1e-8 (relative to the
// interval) of a bound is flagged in Report::at_bound: there the optimum is on the boundary and
// its standard error is not meaningful (NaN).
//
// Covariance. Computed in the physical parameters from the Jacobian at the solution:
// C = (J^T W J)^{-1}, NOT scaled by the reduced chi2 (the weights are taken as absolute
// 1/variance, as for Poisson-weighted histograms). Multiply by chi2_reduced yourself if the
// weights are only relative. J^T W J is inverted by an SVD of the column-scaled J; singular
// directions below rank_tolerance are dropped (pseudo-inverse) and every parameter with a
// component along a dropped direction gets a NaN standard error (it is not determined by the
// data, e.g. two parameters that only enter as a product).
#pragma once

#include "jamkit/core/constants.hpp"
#include "jamkit/core/termination.hpp"

#include <cstddef>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace jamkit::solvers {

using core::kNaN;

struct ParameterBound {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

struct LeastSquaresProblem {
  std::size_t n_residuals = 0;
  std::size_t n_parameters = 0;
  // r(p): writes n_residuals unweighted residuals; returns false if p cannot be evaluated.
  std::function<bool(std::span<const double> p, std::span<double> r)> residuals;
  // Optional analytic Jacobian dr_i/dp_j, row-major n_residuals x n_parameters; returns false if
  // it cannot be evaluated. Empty: forward finite differences (GSL's, in q) during the iteration,
  // central differences in p for the covariance.
  std::function<bool(std::span<const double> p, std::span<double> jac)> jacobian;
  std::vector<double> weights;         // 1/sigma_i^2, all > 0; empty: all 1
  std::vector<ParameterBound> bounds;  // per parameter; empty: unbounded
};

enum class TrustRegionStep {
  levenberg_marquardt,  // robust default
  levenberg_marquardt_accel,  // geodesic acceleration: fewer iterations on curved valleys
  dogleg,
  double_dogleg,
  subspace_2d,
};

struct LeastSquaresOptions {
  int max_iterations = 200;  // trust-region iterations; each costs one Jacobian evaluation
  double xtol = 1e-10;  // stop when the relative step |dq_i| <= xtol (|q_i| + xtol); smaller: more iterations
  double gtol = 1e-12;  // stop when the scaled gradient <= gtol; smaller: more iterations
  double rank_tolerance = 1e-11;  // relative singular value below which a direction is undetermined
  TrustRegionStep step = TrustRegionStep::levenberg_marquardt;
  void validate() const;  // throws core::InputError naming the field and its value (bad input: exit 2)
};

// How the fit ended: the project's one termination enum (core/termination.hpp), here
// not_run, small_step, small_gradient (converged), max_iterations, no_progress,
// evaluation_failed, invalid_problem, backend_error; to_string gives the JSON names.
using Termination = core::Termination;
using core::to_string;

struct LeastSquaresReport {
  std::vector<double> parameters;       // physical p at the end (the best point reached)
  std::vector<double> covariance;       // n x n row-major, (J^T W J)^+ (see header comment)
  std::vector<double> standard_errors;  // sqrt(diag C); NaN where undetermined or at a bound
  std::vector<char> at_bound;           // per parameter: ended on a bound
  double chi2 = kNaN;          // sum w_i r_i^2 at the end
  double chi2_initial = kNaN;  // at the start
  double chi2_reduced = kNaN;  // chi2 / dof (NaN if dof = 0)
  long dof = -1;                      // n_residuals - n_parameters
  int iterations = -1;
  int residual_evaluations = -1;      // counts the callback calls, incl. finite differences
  int jacobian_evaluations = -1;      // analytic Jacobian calls
  int covariance_rank = -1;           // numerical rank of the column-scaled J
  bool analytic_jacobian = false;     // what was used
  bool converged = false;             // small_step or small_gradient
  Termination termination = Termination::not_run;
  std::string message;                // backend detail (GSL's status text) when not converged
  double seconds = -1.0;              // wall time of the solve incl. covariance
};

LeastSquaresReport solve_least_squares(const LeastSquaresProblem& problem,
                                       std::span<const double> initial,
                                       const LeastSquaresOptions& options);

}  // namespace jamkit::solvers
