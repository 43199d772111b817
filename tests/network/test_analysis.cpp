// Known answers for network::analyze with the arithmetic written out, and its invariances.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "jamkit/core/error.hpp"
#include "jamkit/network/analysis.hpp"
#include "network/packings.hpp"

using namespace jamkit;

namespace {

network::AnalysisReport run(const core::Packing& p, double mu, int rattler_min = 0) {
  network::NetworkOptions n;
  n.friction = mu;
  n.rattler_min_contacts = rattler_min;
  return network::analyze(p, network::AnalysisOptions{}, n);
}

core::Packing disks(std::vector<double> x, std::vector<double> y, double box = 100.0) {
  core::Packing p;
  p.box = {box, box};
  p.x = std::move(x);
  p.y = std::move(y);
  p.radius.assign(p.x.size(), 1.0);
  p.angle.assign(p.x.size(), 0.0);
  return p;
}

}  // namespace

TEST_CASE("square lattice patch has z = 4 and no triangles", "[unit][known-answer]") {
  const auto p = test::square_lattice(6);  // 36 disks, 36 * 4 / 2 = 72 contacts
  REQUIRE(p.contacts.size() == 72);
  const auto r = run(p, 0.0);  // frictionless: rattler rule 3 keeps every disk (4 contacts)
  CHECK(r.n_particles == 36);
  CHECK(r.n_rattlers == 0);
  CHECK(r.n_contacts == 72);
  CHECK(r.z == Approx(2.0 * 72 / 36));  // = 4
  CHECK(r.z_iso == 4.0);
  CHECK(r.delta_z == Approx(0.0).margin(1e-15));
  CHECK(r.triangles == 0);
  CHECK(r.max_overlap_mismatch < 1e-12);  // contacts across the periodic boundary included
}

TEST_CASE("triangular lattice patch has z = 6 and 2N triangles", "[unit][known-answer]") {
  const auto p = test::triangular_lattice(4, 6);  // 24 disks
  REQUIRE(p.contacts.size() == 24 * 6 / 2);
  const auto r = run(p, 0.5);
  CHECK(r.n_rattlers == 0);
  CHECK(r.z == Approx(6.0));
  // Each disk is a corner of 6 triangles, each triangle has 3 corners: 6N / 3 = 2N.
  CHECK(r.triangles == 2 * 24);
  // All forces equal (fn = 1, ft = 0): f~n == 1 for all, so every contact is weak.
  CHECK(r.n_weak == 72);
  CHECK(r.n_strong == 0);
  CHECK(r.z_weak == Approx(6.0));
  CHECK(r.z_strong == 0.0);
  CHECK(r.fn_sigma == 0.0);
  CHECK(std::isnan(r.fn_skewness));
  CHECK(std::isnan(r.fn_excess_kurtosis));
  CHECK(std::isnan(r.ft_sigma));  // <|ft|> = 0: f~t undefined
  CHECK(std::isnan(r.rf_strong));  // no strong contact
  CHECK(r.rf_weak == 0.0);
  CHECK(std::isnan(r.pearson_weak));  // constant fn and eta
  CHECK(r.hist_ft_lin.empty());
  // z_iso = 3 + N_m / N' with no mobilized contact.
  CHECK(r.n_mobilized == 0);
  CHECK(r.z_iso == 3.0);
  CHECK(r.delta_z == Approx(3.0));
}

TEST_CASE("three-disk chain: cascading rattlers and the moments of two forces", "[unit][known-answer]") {
  auto p = disks({10, 12, 14}, {10, 10, 10});
  p.contacts = {{.i = 0, .j = 1, .fn = 1.0, .ft = 0.0}, {.i = 1, .j = 2, .fn = 3.0, .ft = 0.0}};
  auto r = run(p, 0.5);
  // Frictional rule (fewer than 2): the ends go in round 1, the middle disk in round 2.
  CHECK(r.rattler_min_contacts == 2);
  CHECK(r.n_rattlers == 3);
  CHECK(r.rattler_cascade_rounds == 2);
  CHECK(r.n_contacts == 0);
  CHECK(std::isnan(r.z));
  CHECK(std::isnan(r.z_iso));
  CHECK(std::isnan(r.delta_z));
  // The force statistics cover every contact with fn > 0: fn = {1, 3}, <fn> = 2,
  // f~n = {0.5, 1.5}: sigma = 0.5, skewness 0, excess kurtosis 1 - 3 = -2.
  CHECK(r.mean_fn == Approx(2.0));
  CHECK(r.fn_sigma == Approx(0.5));
  CHECK(r.fn_skewness == Approx(0.0).margin(1e-14));
  CHECK(r.fn_excess_kurtosis == Approx(-2.0));
  CHECK(r.n_weak == 1);
  CHECK(r.n_strong == 1);
  // With a rule of fewer than 1 contact nobody is a rattler: z = 2 * 2 / 3.
  r = run(p, 0.5, 1);
  CHECK(r.n_rattlers == 0);
  CHECK(r.z == Approx(4.0 / 3.0));
  CHECK(r.triangles == 0);
}

TEST_CASE("frictional triangle with one fully mobilized contact", "[unit][known-answer]") {
  auto p = disks({10, 12, 11}, {10, 10, 10 + std::sqrt(3.0)});
  // mu = 0.5. eta = |ft| / (mu fn): (0,1): 0.5 / 0.5 = 1 (at the Coulomb limit),
  // (0,2): 0.2 / 1 = 0.2, (1,2): 0.3 / 1.5 = 0.2.
  p.contacts = {{.i = 0, .j = 1, .fn = 1.0, .ft = 0.5},
                {.i = 0, .j = 2, .fn = 2.0, .ft = 0.2},
                {.i = 1, .j = 2, .fn = 3.0, .ft = -0.3}};
  const auto r = run(p, 0.5);
  CHECK(r.n_rattlers == 0);  // each disk has 2 contacts
  CHECK(r.z == Approx(2.0));
  CHECK(r.triangles == 1);
  CHECK(r.n_mobilized == 1);
  CHECK(r.z_iso == Approx(3.0 + 1.0 / 3.0));
  CHECK(r.delta_z == Approx(2.0 - 10.0 / 3.0));
  // <fn> = 2: weak f~n <= 1 are (0,1) (0.5) and (0,2) (exactly 1); strong is (1,2).
  CHECK(r.n_weak == 2);
  CHECK(r.n_strong == 1);
  CHECK(r.z_weak == Approx(2.0 * 2 / 3));
  CHECK(r.z_strong == Approx(2.0 * 1 / 3));
  CHECK(r.rf_weak == Approx(0.5));
  CHECK(r.rf_strong == 0.0);
  CHECK(r.pearson_weak == Approx(-1.0));  // fn {1, 2} against eta {1, 0.2}
  CHECK(std::isnan(r.pearson_strong));    // one contact
  CHECK(r.mean_eta == Approx(1.4 / 3.0));
  // <|ft|> = 1/3, f~t = {1.5, 0.6, 0.9}, deviations {0.5, -0.4, -0.1}:
  // m2 = 0.42/3 = 0.14, m3 = 0.06/3 = 0.02, m4 = 0.0882/3 = 0.0294.
  CHECK(r.mean_ft == Approx(1.0 / 3.0));
  CHECK(r.ft_sigma == Approx(std::sqrt(0.14)));
  CHECK(r.ft_skewness == Approx(0.02 / std::pow(0.14, 1.5)));
  CHECK(r.ft_excess_kurtosis == Approx(0.0294 / (0.14 * 0.14) - 3.0));  // = -1.5
  // Scatter: one (f~n, eta) pair per contact.
  CHECK(r.scatter_fn_normalized == std::vector<double>{0.5, 1.0, 1.5});
  REQUIRE(r.scatter_eta.size() == 3);
  CHECK(r.scatter_eta[0] == Approx(1.0));
  // eta = 1 exactly lands in the last eta bin, not in the overflow.
  CHECK(r.hist_eta_lin.overflow == 0);
  CHECK(r.hist_eta_lin.counts.back() == 1.0);
  CHECK(r.hist_eta_weak.n_samples == 2);
  CHECK(r.hist_eta_strong.n_samples == 1);
  // A stricter threshold: eta = 1 is not above 1.
  network::NetworkOptions o;
  o.friction = 0.5;
  o.mobilized_threshold = 1.0;
  CHECK(network::analyze(p, {}, o).n_mobilized == 0);
}

TEST_CASE("rattler cascade leaves the rigid core and its triangles", "[unit][known-answer]") {
  // Chain 0-1-2 hanging from disk 3 of the triangle 3-4-5, plus an isolated disk 6.
  auto p = disks({10, 12, 14, 16, 18, 17, 40}, {10, 10, 10, 10, 10, 11.7, 40});
  for (auto [i, j] : {std::pair{0, 1}, {1, 2}, {2, 3}, {3, 4}, {3, 5}, {4, 5}})
    p.contacts.push_back({.i = i, .j = j, .fn = 1.0});
  auto r = run(p, 0.5);
  CHECK(r.n_rattlers == 4);  // 6 at once, then 0, 1, 2 one by one
  CHECK(r.rattler_cascade_rounds == 3);
  CHECK(r.n_contacts == 3);
  CHECK(r.z == Approx(2.0));  // 2 * 3 / 3
  CHECK(r.triangles == 1);
  CHECK(r.n_force_contacts == 6);  // statistics include the chain's contacts
  CHECK(r.z_all == Approx(2.0 * 6 / 7));
  // Frictionless rule (fewer than 3): the triangle goes too, and with it its 3-cycle.
  r = run(p, 0.0);
  CHECK(r.n_rattlers == 7);
  CHECK(r.triangles == 0);
  CHECK(std::isnan(r.z));
  CHECK(r.z_iso == 4.0);
}

TEST_CASE("moments of a hand-computed force list", "[unit][known-answer]") {
  // fn = {1, 2, 3, 6}: <fn> = 3, f~n - 1 = {-2/3, -1/3, 0, 1}.
  // m2 = (4/9 + 1/9 + 0 + 1) / 4 = 7/18; m3 = (-8/27 - 1/27 + 1) / 4 = 1/6;
  // m4 = (16/81 + 1/81 + 1) / 4 = 49/162, so gamma2 = (49/162) / (49/324) - 3 = -1.
  const auto m = network::normalized_moments({1.0, 2.0, 3.0, 6.0});
  CHECK(m.mean == Approx(3.0));
  CHECK(m.sigma == Approx(std::sqrt(7.0 / 18.0)));
  CHECK(m.skewness == Approx((1.0 / 6.0) / std::pow(7.0 / 18.0, 1.5)));
  CHECK(m.excess_kurtosis == Approx(-1.0));
  // Scale-free: forces in other units give the same normalised moments.
  const auto m2 = network::normalized_moments({1e-7, 2e-7, 3e-7, 6e-7});
  CHECK(m2.sigma == Approx(m.sigma));
  CHECK(m2.excess_kurtosis == Approx(-1.0));
  // Undefined cases.
  CHECK(std::isnan(network::normalized_moments({}).sigma));
  const auto one = network::normalized_moments({0.3});
  CHECK(one.sigma == 0.0);
  CHECK(std::isnan(one.skewness));
  const auto same = network::normalized_moments(std::vector<double>(1000, 0.1));
  CHECK(same.sigma == 0.0);
  CHECK(std::isnan(same.excess_kurtosis));
  CHECK(network::pearson({1, 2, 3}, {2, 4, 6}) == Approx(1.0));
  // deviations {-1, 0, 1} and {1, -1, 0}: sum of products -1, sums of squares 2 and 2.
  CHECK(network::pearson({1, 2, 3}, {3, 1, 2}) == Approx(-1.0 / std::sqrt(2.0 * 2.0)));
  CHECK(std::isnan(network::pearson({1, 1, 1}, {1, 2, 3})));
}

TEST_CASE("friction zero: mobilization is not applicable", "[unit][known-answer]") {
  auto p = test::triangular_lattice(4, 4);
  for (std::size_t k = 0; k < p.contacts.size(); ++k) p.contacts[k].fn = 1.0 + 0.1 * static_cast<double>(k % 5);
  const auto r = run(p, 0.0);
  CHECK(!r.frictional);
  CHECK(r.n_mobilized == -1);
  CHECK(r.z_iso == 4.0);
  CHECK(r.delta_z == Approx(2.0));
  CHECK(std::isnan(r.rf_weak));
  CHECK(std::isnan(r.rf_strong));
  CHECK(std::isnan(r.pearson_weak));
  CHECK(std::isnan(r.mean_eta));
  CHECK(r.hist_eta_lin.empty());
  CHECK(r.scatter_eta.empty());
  CHECK(!r.hist_fn_lin.empty());
  CHECK(r.rattler_min_contacts == 3);
}

TEST_CASE("no contacts and a single contact", "[unit][known-answer]") {
  auto p = disks({10, 20, 30}, {10, 10, 10});
  auto r = run(p, 0.5);
  CHECK(r.n_contacts == 0);
  CHECK(r.n_force_contacts == 0);
  CHECK(r.n_rattlers == 3);
  CHECK(std::isnan(r.z));
  CHECK(r.z_all == 0.0);
  CHECK(std::isnan(r.mean_fn));
  CHECK(std::isnan(r.fn_sigma));
  CHECK(std::isnan(r.mean_overlap));
  CHECK(r.triangles == 0);
  CHECK(r.hist_fn_lin.empty());
  p.contacts = {{.i = 0, .j = 1, .fn = 0.2, .ft = 0.1, .overlap = 0.01}};
  r = run(p, 0.5);
  CHECK(r.n_force_contacts == 1);
  CHECK(r.mean_fn == Approx(0.2));
  CHECK(r.fn_sigma == 0.0);
  CHECK(std::isnan(r.fn_skewness));
  CHECK(r.rf_weak == 1.0);  // eta = 0.1 / (0.5 * 0.2) = 1: the one (weak) contact is mobilized
  CHECK(r.mean_overlap == Approx(0.01));
  CHECK(r.hist_fn_lin.counts.back() == 1.0);  // f~n = 1 = the upper edge
}

TEST_CASE("unknown or invalid friction and bad options are input errors", "[unit]") {
  auto p = test::square_lattice(3);
  network::NetworkOptions n;
  CHECK_THROWS_AS(network::analyze(p, {}, n), core::InputError);  // mu unknown
  p.friction = 0.4;
  CHECK(network::analyze(p, {}, n).friction == 0.4);
  CHECK(network::analyze(p, {}, n).friction_source == "packing");
  n.friction = 0.0;  // the option overrides the packing's mu
  CHECK(network::analyze(p, {}, n).friction == 0.0);
  CHECK(network::analyze(p, {}, n).friction_source == "options");
  n.friction = -1.0;
  CHECK_THROWS_WITH(n.validate(), Catch::Contains("friction"));
  n = {};
  n.mobilized_threshold = 1.5;
  CHECK_THROWS_WITH(n.validate(), Catch::Contains("mobilized_threshold"));
  network::AnalysisOptions o;
  o.log_min = 0.0;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  o = {};
  o.lin_bins = 0;
  CHECK_THROWS_AS(o.validate(), core::InputError);
}

TEST_CASE("histograms: counts and densities by hand", "[unit][known-answer]") {
  // [0, 1] in 2 bins: 0.1 in [0, 0.5); 0.5, 0.5, 0.9 and 1.0 (closed last bin) in [0.5, 1].
  auto h = network::make_histogram({0.1, 0.5, 0.5, 0.9, 1.0, 1.5, -0.2}, 0.0, 1.0, 2, false);
  CHECK(h.counts == std::vector<double>{1.0, 4.0});
  CHECK(h.underflow == 1);
  CHECK(h.overflow == 1);
  CHECK(h.n_samples == 7);
  CHECK(h.centers() == std::vector<double>{0.25, 0.75});
  CHECK(h.density()[0] == Approx(1.0 / (7 * 0.5)));
  CHECK(h.density_error()[1] == Approx(2.0 / (7 * 0.5)));  // sqrt(4) / (n w)
  // Logarithmic: [1e-3, 1] in 3 bins of one decade; geometric centres.
  h = network::make_histogram({3e-3, 2e-2, 5e-2, 0.5, 1e-4}, 1e-3, 1.0, 3, true);
  CHECK(h.counts == std::vector<double>{1.0, 2.0, 1.0});
  CHECK(h.underflow == 1);
  CHECK(h.edges[1] == Approx(1e-2));
  CHECK(h.centers()[0] == Approx(std::sqrt(1e-3 * 1e-2)));
  // NaN lands in no bin and is neither under- nor overflow (it still counts as offered).
  h = network::make_histogram({0.2, std::nan(""), 0.7}, 0.0, 1.0, 2, false);
  CHECK(h.counts == std::vector<double>{1.0, 1.0});
  CHECK(h.underflow == 0);
  CHECK(h.overflow == 0);
  CHECK(h.n_samples == 3);
  // A density integrates to the fraction of samples in range.
  const auto p = test::disordered_packing(8, 8, 0.5, 3);
  const auto r = run(p, 0.5);
  for (const auto* hist : {&r.hist_fn_lin, &r.hist_ft_lin, &r.hist_eta_lin}) {
    double integral = 0.0;
    const auto d = hist->density();
    for (std::size_t k = 0; k < d.size(); ++k) integral += d[k] * (hist->edges[k + 1] - hist->edges[k]);
    CHECK(integral == Approx(1.0));  // linear ranges span every sample
  }
  double in_range = 0.0;
  for (double c : r.hist_fn_log.counts) in_range += c;
  CHECK(in_range + static_cast<double>(r.hist_fn_log.underflow) == static_cast<double>(r.n_force_contacts));
}

TEST_CASE("triangle count matches a brute-force count", "[unit][property]") {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const std::size_t n = 40;
    std::vector<std::vector<char>> adj(n, std::vector<char>(n, 0));
    std::vector<std::int32_t> ei, ej;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (rng() % 5 == 0) {
          adj[a][b] = adj[b][a] = 1;
          // Either orientation, and some edges twice: the count must not care.
          if (rng() % 2) ei.push_back(static_cast<std::int32_t>(a)), ej.push_back(static_cast<std::int32_t>(b));
          else ei.push_back(static_cast<std::int32_t>(b)), ej.push_back(static_cast<std::int32_t>(a));
          if (rng() % 10 == 0) ei.push_back(static_cast<std::int32_t>(a)), ej.push_back(static_cast<std::int32_t>(b));
        }
    std::int64_t brute = 0;
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        for (std::size_t c = b + 1; c < n; ++c) brute += adj[a][b] && adj[b][c] && adj[a][c];
    CHECK(network::count_triangles(n, ei, ej) == brute);
  }
}

namespace {
void check_same(const network::AnalysisReport& a, const network::AnalysisReport& b) {
  CHECK(a.n_rattlers == b.n_rattlers);
  CHECK(a.n_contacts == b.n_contacts);
  CHECK(a.n_mobilized == b.n_mobilized);
  CHECK(a.triangles == b.triangles);
  CHECK(a.n_weak == b.n_weak);
  CHECK(a.z == Approx(b.z).epsilon(1e-12));
  CHECK(a.z_iso == Approx(b.z_iso).epsilon(1e-12));
  for (auto [u, v] : {std::pair{a.mean_fn, b.mean_fn}, {a.fn_sigma, b.fn_sigma}, {a.fn_skewness, b.fn_skewness},
                      {a.fn_excess_kurtosis, b.fn_excess_kurtosis}, {a.ft_sigma, b.ft_sigma},
                      {a.ft_skewness, b.ft_skewness}, {a.ft_excess_kurtosis, b.ft_excess_kurtosis},
                      {a.rf_weak, b.rf_weak}, {a.rf_strong, b.rf_strong}, {a.pearson_weak, b.pearson_weak},
                      {a.pearson_strong, b.pearson_strong}, {a.mean_overlap, b.mean_overlap},
                      {a.z_weak, b.z_weak}})
    CHECK(u == Approx(v).epsilon(1e-10));
  CHECK(a.max_overlap_mismatch == Approx(b.max_overlap_mismatch).margin(1e-12));
  CHECK(a.hist_fn_lin.counts == b.hist_fn_lin.counts);
  CHECK(a.hist_eta_lin.counts == b.hist_eta_lin.counts);
}
}  // namespace

TEST_CASE("invariant under relabelling translation and periodic image shift", "[unit][property]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto p = test::disordered_packing(10, 10, 0.5, seed);
    const auto ref = run(p, 0.5);
    REQUIRE(ref.n_rattlers > 0);
    REQUIRE(ref.n_mobilized > 0);
    REQUIRE(ref.triangles > 0);
    // Relabel: a seeded permutation of particles, contacts re-canonicalised (i < j, sorted).
    {
      std::vector<std::int32_t> perm(p.size());
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), std::mt19937_64(seed + 100));
      core::Packing q = p;
      for (std::size_t k = 0; k < p.size(); ++k) {
        const auto t = static_cast<std::size_t>(perm[k]);
        q.x[t] = p.x[k], q.y[t] = p.y[k], q.radius[t] = p.radius[k];
      }
      for (auto& c : q.contacts) c.i = perm[static_cast<std::size_t>(c.i)], c.j = perm[static_cast<std::size_t>(c.j)];
      q.canonicalize_contacts();
      check_same(ref, run(q, 0.5));
    }
    // Translate everything (wrapping into the box): contacts now cross the boundary elsewhere.
    {
      core::Packing q = p;
      for (std::size_t k = 0; k < p.size(); ++k) {
        q.x[k] = core::Box::wrap(p.x[k] + 7.3, p.box.lx);
        q.y[k] = core::Box::wrap(p.y[k] - 2.9, p.box.ly);
      }
      check_same(ref, run(q, 0.5));
    }
    // Near jamming forces are tiny: every criterion is relative, so scaling all forces by
    // 1e-9 changes nothing but <fn> and <|ft|>.
    {
      core::Packing q = p;
      for (auto& c : q.contacts) c.fn *= 1e-9, c.ft *= 1e-9;
      const auto s = run(q, 0.5);
      CHECK(s.mean_fn == Approx(1e-9 * ref.mean_fn));
      network::AnalysisReport t = s;
      t.mean_fn = ref.mean_fn, t.mean_ft = ref.mean_ft;
      check_same(ref, t);
    }
    // Shift some disks by whole box lengths (an image of themselves).
    {
      core::Packing q = p;
      for (std::size_t k = 0; k < p.size(); k += 3) q.x[k] += p.box.lx, q.y[k] -= 2.0 * p.box.ly;
      check_same(ref, run(q, 0.5));
    }
  }
}
