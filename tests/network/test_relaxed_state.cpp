// The rigidity and indeterminacy of a state relaxed by jamkit's own engine (issue 6): its forces
// satisfy A f ~ 0 to the relaxation tolerance.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "helpers.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"

using namespace jamkit;

TEST_CASE("a relaxed jamkit state satisfies A f = 0 to its relaxation tolerance", "[cli][rigidity]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), run = dir.file("run.h5");
  test::write_text(scene, "[system]\nn_particles = 100\nseed = 3\n[protocol]\ntol = 1e-8\n"
                          "first_mean_overlap = 1e-3\ntarget_mean_overlap = 2e-3\nstates_per_decade = 2\n");
  const auto g = test::run_jamkit("-q generate " + scene + " -o " + run);
  INFO(g.output);
  REQUIRE(g.exit_code == 0);
  core::RunReader reader(run);
  REQUIRE(reader.n_states() >= 1);
  const core::StoredState s = reader.read_state(reader.n_states() - 1);
  const auto r = network::analyze_rigidity(s.packing, {});
  REQUIRE(r.frictional.computed);
  // Each non-rattler row (Fx, Fy, tau/r) of A f is a net force bounded by the recorded residual
  // times <fn>, so |A f| <= sqrt(3 N') res <fn>, while |f| >= sqrt(Nc) <fn> (rms >= mean):
  // |A f| / |f| <= sqrt(3 N' / Nc) res. A factor 2 covers the contacts to rattlers left out of A.
  const double res = std::max(s.info.max_residual, s.info.max_torque_residual);
  REQUIRE(res <= 1e-8);
  const double bound = 2.0 * std::sqrt(3.0 * static_cast<double>(r.n_nonrattlers) /
                                       static_cast<double>(r.n_contacts)) * res;
  CHECK(r.frictional.residual <= bound);
  CHECK(r.frictional.residual > 0.0);
  // Rank and counting agree on the degree of indeterminacy of the frictional matrix:
  // unknowns - rank = 2 Nc - rank.
  CHECK(r.frictional.indeterminacy == 2 * r.n_contacts - r.frictional.rank);

  // Its forces are admissible (issue 6): balance and stress are met to the relaxation tolerance
  // and no contact is outside the Coulomb cone, so the distance to the admissible set is about
  // the equality part (1e-8 here; an independent numpy projection of such a state gives the
  // same), far below feasibility_tol = 1e-6, although some contacts are sliding (on the cone).
  // The interior-point QP alone said 3e-5 on this state: pushed inside the cone by its barrier.
  network::IndeterminacyOptions io;
  io.contacts = 1;
  const auto ind = network::analyze_indeterminacy(s.packing, io);
  CHECK(ind.n_failed == 0);
  CHECK_FALSE(ind.admissible_set_empty);
  CHECK(ind.observed_feasible);
  CHECK(ind.distance_method == "projection");
  CHECK(ind.distance_status == "not_run");
  CHECK(ind.observed_distance < 1e-7);
  CHECK(ind.observed_distance >= ind.observed_distance_equality * (1.0 - 1e-9));  // same x, rounding
  CHECK(ind.observed_distance_equality > 0.0);
  std::int64_t sliding = 0;
  const double mu = s.packing.friction;
  for (const auto& c : s.packing.contacts)
    if (c.fn > 0.0 && std::abs(c.ft) > 0.999 * mu * c.fn) ++sliding;
  CHECK(sliding > 0);  // the case the interior-point QP got wrong is present

  // The reformulated LP (boundary stress rows, cone variables; interior point over CHOLMOD) and
  // the original one (Ipopt) give the same ranges on a real packing, to the solvers' tolerance.
  network::IndeterminacyOptions lo;
  lo.contacts = 3;
  lo.distance = false;
  const auto fresh = network::analyze_indeterminacy(s.packing, lo);
  lo.stress_rows = network::StressRows::dense;
  lo.coulomb_as_bounds = false;
  lo.range_solver = network::RangeSolver::ipopt;  // the original form: Ipopt (ranges above: LpSolver)
  const auto original = network::analyze_indeterminacy(s.packing, lo);
  REQUIRE(fresh.ranges.size() == 3);
  REQUIRE(original.ranges.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(fresh.ranges[k].contact == original.ranges[k].contact);
    CHECK(fresh.ranges[k].fn_min == Approx(original.ranges[k].fn_min).margin(1e-5 * fresh.mean_fn));
    CHECK(fresh.ranges[k].fn_max == Approx(original.ranges[k].fn_max).margin(1e-5 * fresh.mean_fn));
  }

  // The same forces judged with a smaller mu: the contacts with |ft| > mu' fn are outside the
  // cone while balance still holds. The distance to the admissible set is at least the distance
  // to the half-space of the worst violated Coulomb row, (|ft| - mu' fn) / sqrt(1 + mu'^2).
  network::NetworkOptions smaller;
  smaller.friction = 0.9 * mu;
  io.distance = true;
  const auto bad = network::analyze_indeterminacy(s.packing, io, smaller);
  double worst = 0.0, norm_sq = 0.0;
  for (const auto& c : s.packing.contacts)
    if (c.fn > 0.0) worst = std::max(worst, std::abs(c.ft) - smaller.friction * c.fn);
  for (const auto& c : s.packing.contacts)
    if (c.fn > 0.0) norm_sq += c.fn * c.fn + c.ft * c.ft;  // an upper bound on |f| over A's columns
  const double lower = worst / std::sqrt(1.0 + smaller.friction * smaller.friction) / std::sqrt(norm_sq);
  REQUIRE(lower > 1e-4);
  CHECK_FALSE(bad.observed_feasible);
  CHECK_FALSE(bad.admissible_set_empty);
  CHECK(bad.observed_distance >= lower);
  CHECK(bad.observed_distance_equality < 1e-7);  // balance and stress are still met
}
