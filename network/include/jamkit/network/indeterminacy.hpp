// jamkit::network indeterminacy — the extent of force indeterminacy: for sampled contacts k, the
// smallest and largest fn_k over all admissible force states (docs/rigidity.md, "LP"):
//
//   A f = 0 (balance),  fn >= 0,  -mu fn <= ft <= mu fn (Coulomb, linear),
//   sigma(f) = sigma(observed)  (xx, yy and the symmetric xy: 3 equalities)
//
// Without the stress constraint the admissible set is a cone (the force scale of a periodic
// packing is free) and max fn_k would be unbounded. Each bound is an LP solved with Ipopt.
//
//   network::IndeterminacyOptions opt;  opt.contacts = 100;  opt.seed = 7;
//   network::IndeterminacyReport r = network::analyze_indeterminacy(network::build_force_network(packing, {}), opt);
//   // r.ranges[q].relative_min / relative_max, r.mean_relative_width_weak, r.observed_feasible
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/force_network.hpp"
#include "jamkit/solvers/linear_program.hpp"
#include "jamkit/solvers/optimize.hpp"

namespace jamkit::network {

// How the three stress equalities are written (the same constraint set either way).
enum class StressRows {
  // sum over contacts crossing the periodic boundary of f_c,a s_c,b (s_c the image shift, a
  // multiple of the box lengths): the stress rows minus a combination of balance rows, exact
  // on {A f = 0}. O(sqrt N) entries per row: Ipopt's linear algebra stays sparse.
  boundary,
  // sum over all contacts of f_c,a d_c,b: one entry per unknown (the definition, for checks).
  dense,
};
const char* to_string(StressRows s);

// Which solver computes the ranges (both solve the same LPs; docs/rigidity.md compares them).
enum class RangeSolver {
  // solvers::LpSolver: Mehrotra predictor-corrector on the normal equations E D E^T over
  // CHOLMOD, the symbolic analysis done once for all the LPs of a state. Needs the standard
  // form (frictionless, or frictional in cone variables).
  ipm,
  // solvers::optimize (Ipopt, MUMPS): the general NLP solver, monotone barrier.
  ipopt,
};
const char* to_string(RangeSolver s);
RangeSolver parse_range_solver(const std::string& name);  // throws core::InputError

struct IndeterminacyOptions {
  std::int64_t contacts = 100;  // contacts sampled (-1: all); each costs two LPs
  std::uint64_t seed = 1;       // sample of contacts (splitmix64, reproducible everywhere)
  // Non-empty: exactly these contacts (indices into packing.contacts, any order, no repeats)
  // instead of a sample; `contacts` and `seed` are then unused. A listed contact that is not an
  // active one of the network (a rattler's, or without force) is refused naming its index.
  std::vector<std::int64_t> contact_list;
  // Relative distance ||f - f*|| / ||f|| below which the observed state counts as feasible
  // (f* its nearest admissible state); a relaxed state at tol 1e-8 sits near 1e-9..1e-8.
  double feasibility_tol = 1e-6;
  StressRows stress_rows = StressRows::boundary;
  // Ranges in cone variables u = mu fn - ft, v = mu fn + ft >= 0 (the same LP with the Coulomb
  // rows as bounds, docs/rigidity.md); false: unknowns (fn, ft) with 2 Coulomb rows per contact.
  bool coulomb_as_bounds = true;
  bool distance = true;         // the distance of the observed state (projection, QP if needed)
  RangeSolver range_solver = RangeSolver::ipm;
  int threads = 0;              // ipm: contacts solved in parallel (0: OpenMP's default); ipopt: 1
  // LpSolver (range_solver = ipm): tol bounds the relative primal and dual residuals and the
  // duality gap, in units of <fn> (the unknowns are f / <fn>).
  // 1e-6: the ranges to ~1e-6 relative (Ipopt at its 1e-7 was 6e-6 off, measured against CLP);
  // 1e-8 is out of reach at N = 14,200 (the normal equations lose the last digits).
  solvers::LpOptions lp{.tol = 1e-6};
  // Ipopt: tol is the accuracy of each bound (units of <fn>): 1e-6 is plenty for widths.
  // Warm starts are off: measured on lattices, a warm-started LP took 2-10x the iterations of a
  // cold one started from the observed state. No MUMPS scaling, no least-squares multipliers:
  // each cost 2-4 s per LP at N = 14,200 for the same iterations (docs/benchmarks.md).
  // Mehrotra and the adaptive barrier update are off: at N = 14,200 they made single MUMPS
  // factorizations take minutes (the min LP), against 0.3 s per iteration with the monotone update.
  solvers::OptimizeOptions optimizer{.tol = 1e-7, .constraint_tol = 1e-8, .warm_start = false,
                                     .mumps_scaling = false, .least_squares_multipliers = false};
  void validate() const;        // throws core::InputError naming the field
};

struct ContactRange {
  std::int64_t contact = -1;    // index into packing.contacts
  std::int64_t i = -1, j = -1;
  double fn_observed = core::kNaN;
  double fn_min = core::kNaN, fn_max = core::kNaN;  // [kn rbar]
  double relative_min = core::kNaN, relative_max = core::kNaN;  // / fn_observed
  double relative_width = core::kNaN;                           // (max - min) / fn_observed
  bool weak = false;            // fn_observed <= <fn>
  std::string status_min, status_max;  // OptimizeStatus names
  std::int64_t iterations_min = -1, iterations_max = -1;
  double seconds = core::kNaN;  // both LPs
};

// Sample statistics of one kind of width over a group of sampled contacts.
struct WidthStatistics {
  std::int64_t n = 0;
  double mean = core::kNaN;
  double standard_error = core::kNaN;  // s / sqrt(n), s with n - 1; NaN below 2
  double median = core::kNaN;
};

struct IndeterminacyReport {
  std::int64_t n_particles = -1, n_nonrattlers = -1, n_contacts = -1;
  std::int64_t n_variables = -1, n_inequalities = -1;
  std::int64_t n_equalities = -1;          // independent equality rows handed to Ipopt
  std::int64_t n_dropped_equalities = -1;  // dependent rows left out (>= 2: the translations)
  double friction = core::kNaN, mean_fn = core::kNaN;
  std::string friction_source;             // ForceNetwork::friction_source
  std::string rattler_rule;
  // Observed stress sigma_ab = (1/V) sum_c f_c,a d_c,b (f_c the force on j, d_c = x_j - x_i).
  double stress_xx = core::kNaN, stress_yy = core::kNaN, stress_xy = core::kNaN, stress_yx = core::kNaN;
  // The observed state: balance residual ||A f|| / ||f||, worst Coulomb excess max(|ft| - mu fn)
  // / <fn>, distance to the admissible set ||f - f*|| / ||f|| and whether it is within tolerance.
  double observed_residual = core::kNaN;
  double observed_coulomb_excess = core::kNaN;
  // Distance to the nearest admissible state found (an upper bound on the true distance; exact
  // when the projection added no inequality) and to {balance, stress} alone (a lower bound, the
  // minimum-norm correction over CHOLMOD). docs/rigidity.md, "Feasibility of the observed state".
  double observed_distance = core::kNaN;
  double observed_distance_equality = core::kNaN;
  std::string distance_method;  // "projection" (active-set projection) or "qp" (Ipopt); "" none
  std::int64_t projection_rounds = -1;  // minimum-norm solves of the projection
  std::int64_t projection_added = -1;   // inequalities it turned into equalities
  double projection_s = core::kNaN;
  std::string distance_status;  // OptimizeStatus of the QP ("not_run": the projection decided;
                                // "infeasible": the admissible set is empty)
  bool observed_feasible = false;
  bool admissible_set_empty = false;
  // Sample and its results.
  std::uint64_t seed = 0;
  std::int64_t n_requested = -1, n_sampled = -1, n_failed = -1;
  std::vector<ContactRange> ranges;  // in canonical contact order
  std::int64_t n_weak = -1, n_strong = -1;
  double mean_relative_width_weak = core::kNaN, mean_relative_width_strong = core::kNaN;
  double mean_relative_width = core::kNaN;
  // The same means with their standard errors and medians, and the widths in units of <fn>.
  // The relative width of a weak contact has a heavy tail (fn -> 0 in its denominator: up to
  // ~1e4 on the N = 1000 default state), so its sample mean is not robust; the median is, and
  // so is the width in units of <fn>, (max - min) / <fn>, bounded by the stress constraint.
  // Index 0 weak, 1 strong, 2 all.
  std::array<WidthStatistics, 3> relative_width_stats{}, width_stats{};
  // What accuracy cost.
  std::string range_solver;      // "ipm" or "ipopt"
  std::string lp_factor;         // ipm: the normal equations' factorization (solvers::LpBackend)
  double optimizer_tol = core::kNaN;  // the tolerance of the solver used for the ranges
  double analyse_s = core::kNaN;      // ipm: the symbolic analysis of E D E^T (once per thread)
  int threads = 1;                    // threads that solved the ranges
  bool warm_start = false;
  double build_s = core::kNaN, distance_s = core::kNaN, ranges_s = core::kNaN;
  double mean_range_s = core::kNaN, total_s = core::kNaN;
  std::int64_t total_iterations = -1;
};

// progress(done, total) is called after each sampled contact. The network (mu, which must be
// known, and its rattlers) is the ForceNetwork's.
IndeterminacyReport analyze_indeterminacy(const ForceNetwork& net, const IndeterminacyOptions& opt,
                                          const std::function<void(std::size_t, std::size_t)>& progress = {});
// The same on the network of `p` under `network` (build_force_network).
IndeterminacyReport analyze_indeterminacy(const core::Packing& p, const IndeterminacyOptions& opt,
                                          const NetworkOptions& network = {},
                                          const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace jamkit::network
