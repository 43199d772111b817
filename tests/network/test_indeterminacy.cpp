// Extent of force indeterminacy: admissible ranges of fn on packings with known answers.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "jamkit/core/error.hpp"
#include "jamkit/network/indeterminacy.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;

TEST_CASE("forces of a periodic ring are unique once the stress is fixed", "[unit][known-answer]") {
  // The ring's only self-stress is a uniform fn (test_rigidity): with sigma_xx fixed every
  // contact has min = max = its observed fn — the frictionless isostatic case.
  const auto p = test::periodic_ring(4, 0.01, 0.0);
  network::IndeterminacyOptions o;
  o.range_solver = GENERATE(network::RangeSolver::ipm, network::RangeSolver::ipopt);
  o.contacts = -1;
  network::NetworkOptions two;
  two.rattler_min_contacts = 2;
  const auto r = network::analyze_indeterminacy(p, o, two);
  REQUIRE(r.n_sampled == 4);
  CHECK(r.n_failed == 0);
  CHECK(r.observed_feasible);
  CHECK(r.observed_distance < 1e-6);
  CHECK(r.stress_xx == Approx(4 * (2.0 - 0.01) * 0.01 / p.box.area()));  // sum |d| fn / V
  CHECK(r.stress_yy == Approx(0.0).margin(1e-15));
  for (const auto& c : r.ranges) {
    CHECK(c.relative_min == Approx(1.0).epsilon(1e-5));
    CHECK(c.relative_max == Approx(1.0).epsilon(1e-5));
  }
}

TEST_CASE("triangular lattice ranges bracket the observed forces", "[unit][property]") {
  // Highly indeterminate (110 self-stresses for 36 disks): every observed fn lies inside its
  // range, ranges are wide, and contacts related by a lattice translation have equal ranges.
  const auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  network::IndeterminacyOptions o;
  o.range_solver = GENERATE(network::RangeSolver::ipm, network::RangeSolver::ipopt);
  o.contacts = -1;
  const auto r = network::analyze_indeterminacy(p, o);
  REQUIRE(r.n_sampled == 48);
  CHECK(r.n_failed == 0);
  CHECK(r.observed_feasible);
  CHECK(r.observed_residual < 1e-14);
  std::map<long, std::pair<double, double>> by_direction;  // branch direction -> (min, max)
  for (const auto& c : r.ranges) {
    CHECK(c.relative_min <= 1.0 + 1e-6);
    CHECK(c.relative_max >= 1.0 - 1e-6);
    CHECK(c.relative_width > 0.1);
    const auto& ct = p.contacts[static_cast<std::size_t>(c.contact)];
    const long dir = std::lround(std::atan2(ct.branch_y, ct.branch_x) * 100);
    if (!by_direction.count(dir)) by_direction[dir] = {c.fn_min, c.fn_max};
    CHECK(c.fn_min == Approx(by_direction[dir].first).margin(1e-6 * r.mean_fn));
    CHECK(c.fn_max == Approx(by_direction[dir].second).margin(1e-6 * r.mean_fn));
  }
  CHECK(r.n_weak + r.n_strong == 48);
  // Sample statistics, recomputed here from the ranges: mean and standard error from one pass of
  // sums, the median by sorting; relative to fn and in units of <fn>.
  for (int kind = 0; kind < 2; ++kind) {
    for (std::size_t group = 0; group < 3; ++group) {  // 0 weak, 1 strong, 2 all
      std::vector<double> w;
      for (const auto& c : r.ranges)
        if (group == 2 || c.weak == (group == 0))
          w.push_back(kind == 0 ? c.relative_width : (c.fn_max - c.fn_min) / r.mean_fn);
      const auto& got = (kind == 0 ? r.relative_width_stats : r.width_stats)[group];
      REQUIRE(got.n == static_cast<std::int64_t>(w.size()));
      if (w.size() < 2) {
        CHECK(std::isnan(got.standard_error));
        continue;
      }
      const double n = static_cast<double>(w.size());
      double sum = 0.0, sum2 = 0.0;
      for (double v : w) sum += v, sum2 += v * v;
      const double mean = sum / n, se = std::sqrt(std::max(sum2 - n * mean * mean, 0.0) / (n - 1.0) / n);
      std::sort(w.begin(), w.end());
      const double median = w.size() % 2 ? w[w.size() / 2] : 0.5 * (w[w.size() / 2 - 1] + w[w.size() / 2]);
      CHECK(got.mean == Approx(mean).epsilon(1e-12));
      CHECK(got.standard_error == Approx(se).epsilon(1e-6).margin(1e-9 * mean));
      CHECK(got.median == Approx(median).epsilon(1e-12));
    }
  }
  CHECK(r.mean_relative_width == r.relative_width_stats[2].mean);
}

TEST_CASE("friction widens the admissible ranges", "[unit][property]") {
  // Frictionless states (ft = 0) are admissible frictional states, so each frictional range
  // contains the frictionless one.
  const auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  network::IndeterminacyOptions o;
  o.contacts = 6;
  o.seed = 11;
  const auto fr = network::analyze_indeterminacy(p, o);
  network::NetworkOptions frictionless;
  frictionless.friction = 0.0;
  frictionless.rattler_min_contacts = 3;
  const auto fl = network::analyze_indeterminacy(p, o, frictionless);
  REQUIRE(fr.ranges.size() == fl.ranges.size());
  for (std::size_t k = 0; k < fr.ranges.size(); ++k) {
    CHECK(fr.ranges[k].contact == fl.ranges[k].contact);  // same seed, same sample
    CHECK(fr.ranges[k].fn_min <= fl.ranges[k].fn_min + 1e-6 * fr.mean_fn);
    CHECK(fr.ranges[k].fn_max >= fl.ranges[k].fn_max - 1e-6 * fr.mean_fn);
  }
}

TEST_CASE("an unbalanced observed state is reported infeasible with its distance", "[unit][known-answer]") {
  // Lattice with one contact's fn doubled: A f != 0, the admissible set is not empty, and the
  // observed state lies at a positive distance from it.
  auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  p.contacts[5].fn *= 2.0;
  network::IndeterminacyOptions o;
  o.contacts = 3;
  const auto r = network::analyze_indeterminacy(p, o);
  CHECK_FALSE(r.observed_feasible);
  CHECK_FALSE(r.admissible_set_empty);
  CHECK(r.observed_residual > 1e-3);
  CHECK(r.observed_distance > 1e-3);
  // Both parts: the balance-and-stress part alone is a lower bound on the distance.
  CHECK(r.observed_distance_equality > 1e-3);
  CHECK(r.observed_distance >= r.observed_distance_equality * (1.0 - 1e-12));
  CHECK(r.n_failed == 0);
}

TEST_CASE("an empty admissible set is reported, not crashed on", "[unit][known-answer]") {
  // A frictional ring whose contacts carry ft = 0.3 fn: balance forces ft = 0 in every
  // admissible state, so none has the observed (nonzero) symmetric shear stress.
  auto p = test::periodic_ring(3, 0.01, 0.5);
  for (auto& c : p.contacts) c.ft = 0.3 * c.fn;
  network::IndeterminacyOptions o;
  o.range_solver = GENERATE(network::RangeSolver::ipm, network::RangeSolver::ipopt);
  o.contacts = -1;
  network::NetworkOptions two;
  two.rattler_min_contacts = 2;
  const auto r = network::analyze_indeterminacy(p, o, two);
  CHECK(r.admissible_set_empty);
  CHECK(r.distance_status == "infeasible");
  CHECK_FALSE(r.observed_feasible);
  CHECK(r.n_failed == 3);
  // Without the distance QP the LPs themselves say infeasible.
  o.distance = false;
  const auto r2 = network::analyze_indeterminacy(p, o, two);
  for (const auto& c : r2.ranges) CHECK(c.status_min == "infeasible");
}

TEST_CASE("indeterminacy of rattlers only solves nothing", "[unit]") {
  const core::Packing p = test::touching_pair(0.1, 0.0);
  const auto r = network::analyze_indeterminacy(p, {});
  CHECK(r.n_contacts == 0);
  CHECK(r.n_sampled == 0);
  CHECK(r.ranges.empty());
}

TEST_CASE("the contact sample is seeded and canonical", "[unit]") {
  const auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  network::IndeterminacyOptions o;
  o.range_solver = GENERATE(network::RangeSolver::ipm, network::RangeSolver::ipopt);
  o.contacts = 4;
  o.seed = 5;
  o.distance = false;
  const auto a = network::analyze_indeterminacy(p, o);
  const auto b = network::analyze_indeterminacy(p, o);
  REQUIRE(a.ranges.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) CHECK(a.ranges[k].contact == b.ranges[k].contact);
  for (std::size_t k = 1; k < 4; ++k) CHECK(a.ranges[k - 1].contact < a.ranges[k].contact);
}

TEST_CASE("unknown friction is a user error", "[unit]") {
  auto p = test::triangular_lattice(4, 4, 1e-3);
  p.friction = core::kNaN;
  CHECK_THROWS_AS(network::analyze_indeterminacy(p, {}), core::InputError);
}

TEST_CASE("boundary stress rows and cone variables give the ranges of the original LP", "[unit][property]") {
  // Same LP, different representation: (stress over all contacts, Coulomb rows) against
  // (stress over the boundary-crossing contacts, Coulomb as bounds on u = mu fn - ft and
  // v = mu fn + ft). The optima agree to the solver's tolerance; a perturbed lattice makes
  // the contacts differ.
  const auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  network::IndeterminacyOptions o;
  o.contacts = 8;
  o.seed = 3;
  o.distance = false;
  const auto fresh = network::analyze_indeterminacy(p, o);
  o.stress_rows = network::StressRows::dense;
  o.coulomb_as_bounds = false;
  o.range_solver = network::RangeSolver::ipopt;  // the original form is not in standard form
  const auto original = network::analyze_indeterminacy(p, o);
  o.stress_rows = network::StressRows::boundary;
  const auto boundary_only = network::analyze_indeterminacy(p, o);
  REQUIRE(fresh.ranges.size() == 8);
  REQUIRE(original.ranges.size() == 8);
  CHECK(fresh.n_failed == 0);
  CHECK(original.n_failed == 0);
  CHECK(fresh.n_equalities == original.n_equalities);  // same row space
  for (std::size_t k = 0; k < 8; ++k) {
    CHECK(fresh.ranges[k].contact == original.ranges[k].contact);
    CHECK(fresh.ranges[k].fn_min == Approx(original.ranges[k].fn_min).margin(1e-5 * fresh.mean_fn));
    CHECK(fresh.ranges[k].fn_max == Approx(original.ranges[k].fn_max).margin(1e-5 * fresh.mean_fn));
    CHECK(boundary_only.ranges[k].fn_max == Approx(original.ranges[k].fn_max).margin(1e-5 * fresh.mean_fn));
  }
}

TEST_CASE("the interior-point ranges equal Ipopt's and do not depend on the thread count", "[unit][property]") {
  // Two independent LP solvers on the same LPs (LpSolver over CHOLMOD, Ipopt over MUMPS) agree
  // to their tolerances; LpSolver's ranges are bit-identical with 1 and 2 threads (each LP is
  // solved cold by one thread, whichever).
  const auto p = test::triangular_lattice(4, 4, 1e-3, 0.5);
  network::IndeterminacyOptions o;
  o.contacts = 10;
  o.seed = 5;
  o.distance = false;
  o.threads = 1;
  const auto one = network::analyze_indeterminacy(p, o);
  o.threads = 2;
  const auto two = network::analyze_indeterminacy(p, o);
  o.range_solver = network::RangeSolver::ipopt;
  const auto ipopt = network::analyze_indeterminacy(p, o);
  REQUIRE(one.ranges.size() == 10);
  CHECK(one.n_failed == 0);
  CHECK(ipopt.n_failed == 0);
  CHECK(one.range_solver == "ipm");
  CHECK(two.threads == 2);
  for (std::size_t k = 0; k < 10; ++k) {
    CHECK(one.ranges[k].fn_min == two.ranges[k].fn_min);
    CHECK(one.ranges[k].fn_max == two.ranges[k].fn_max);
    CHECK(one.ranges[k].fn_min == Approx(ipopt.ranges[k].fn_min).margin(1e-5 * one.mean_fn));
    CHECK(one.ranges[k].fn_max == Approx(ipopt.ranges[k].fn_max).margin(1e-5 * one.mean_fn));
  }
}

TEST_CASE("the interior-point solver needs the standard form", "[unit]") {
  network::IndeterminacyOptions o;
  o.coulomb_as_bounds = false;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  o.range_solver = network::RangeSolver::ipopt;
  CHECK_NOTHROW(o.validate());
  o.threads = -1;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  CHECK_THROWS_AS(network::parse_range_solver("simplex"), core::InputError);
}
