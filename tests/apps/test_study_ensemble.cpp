// Ensembles over seeds (apps/study_ensemble.hpp, docs/study.md) against hand computations on
// made-up analyses: matching on the grid with missing and shifted points, mean/sem/n, failed fits
// excluded, P(f~n) averaged against pooled, and the jamming scaling over seeds.
#include <catch2/catch.hpp>

#include <cmath>

#include "analysis_output.hpp"
#include "helpers.hpp"
#include "study_ensemble.hpp"

using namespace jamkit;
using nlohmann::ordered_json;

namespace {

// A made-up analysed state at <xi_n> = first * 10^(pos / spd).
ordered_json state(std::int64_t k, double pos, double z, double delta, bool fit_ok = true) {
  const apps::EnsembleGrid g{1e-5, 4};
  ordered_json s;
  s["state"] = k;
  s["mean_overlap"] = g.first_mean_overlap * std::pow(10.0, pos / g.states_per_decade);
  s["z"] = z;
  s["friction"] = 0.5;
  s["termination"] = "converged";
  s["n_rattlers"] = nullptr;
  s["seconds"] = {{"total", 0.25 * k}};
  s["fit_fn"] = {{"delta", delta}, {"converged", fit_ok}, {"at_bound", ordered_json::array()},
                 {"errors", {{"delta", 0.1}}}};
  return s;
}

}  // namespace

TEST_CASE("grid matching: nearest grid point, missing and shifted states, duplicates", "[unit]") {
  const apps::EnsembleGrid grid{1e-5, 4};
  CHECK(grid.position(1e-5) == Approx(0.0).margin(1e-12));
  CHECK(grid.position(1e-4) == Approx(4.0));
  CHECK(grid.at(4) == Approx(1e-4));
  std::vector<apps::SeedStates> seeds(3);
  seeds[0] = {1, {state(0, 0.0, 3.1, 1.7), state(1, 1.0, 3.3, 1.8), state(2, 2.0, 3.5, 1.6)}};
  // seed 2: its first state landed 0.4 spacings above grid point 0 (a first state accepted off
  // the grid), and it lacks grid point 1.
  seeds[1] = {2, {state(0, 0.4, 3.2, 1.9), state(1, 2.1, 3.7, 1.75)}};
  // seed 3: two states round to grid point 2 (2.3 and 1.6): the nearer (2.3, |0.3| < |0.4|) is kept.
  seeds[2] = {3, {state(0, 1.6, 3.0, 1.5), state(1, 2.3, 3.9, 1.65), state(2, 3.0, 4.1, 1.7)}};
  const apps::Matching m = apps::match_states(seeds, grid);
  REQUIRE(m.states.size() == 4);
  CHECK(m.dropped == 1);
  CHECK(m.unplaced == 0);
  CHECK(m.states[0].grid_index == 0);
  CHECK(m.states[0].seed_index == std::vector<std::size_t>{0, 1});
  CHECK(m.states[0].max_abs_offset == Approx(0.4));
  CHECK(m.states[1].grid_index == 1);
  CHECK(m.states[1].seed_index == std::vector<std::size_t>{0});
  CHECK(m.states[2].grid_index == 2);
  CHECK(m.states[2].seed_index == std::vector<std::size_t>{0, 1, 2});
  CHECK(m.states[2].state_index == std::vector<std::size_t>{2, 1, 1});
  CHECK(m.states[2].max_abs_offset == Approx(0.3));
  CHECK(m.states[3].grid_index == 3);
  CHECK(m.states[3].seed_index == std::vector<std::size_t>{2});

  // Means, standard errors and counts at grid point 2: z = 3.5, 3.7, 3.9.
  const ordered_json e = apps::ensemble_states(seeds, grid);
  REQUIRE(e.size() == 4);
  const ordered_json& z2 = e[2]["observables"]["z"];
  CHECK(z2["mean"].get<double>() == Approx(3.7));
  // sample sd = sqrt(((-0.2)^2 + 0 + 0.2^2) / 2) = 0.2, sem = 0.2 / sqrt(3)
  CHECK(z2["sem"].get<double>() == Approx(0.2 / std::sqrt(3.0)));
  CHECK(z2["n"].get<std::int64_t>() == 3);
  CHECK(e[2]["n_seeds"].get<int>() == 3);
  CHECK(e[2]["seeds"] == ordered_json::array({1, 2, 3}));
  CHECK(e[2]["grid_mean_overlap"].get<double>() == Approx(1e-5 * std::pow(10.0, 0.5)));
  // One seed: a mean, no standard error.
  CHECK(e[1]["observables"]["z"]["mean"].get<double>() == Approx(3.3));
  CHECK(e[1]["observables"]["z"]["sem"].is_null());
  CHECK(e[1]["observables"]["z"]["n"].get<int>() == 1);
  // Nested numbers flattened as in the CSV; nulls counted as absent; identity keys, strings and
  // timings left out.
  CHECK(e[2]["observables"]["fit_fn.delta"]["mean"].get<double>() == Approx((1.6 + 1.75 + 1.65) / 3.0));
  CHECK(e[2]["observables"]["fit_fn.errors.delta"]["n"].get<int>() == 3);
  CHECK(e[2]["observables"]["n_rattlers"]["n"].get<int>() == 0);
  CHECK(e[2]["observables"]["n_rattlers"]["mean"].is_null());
  CHECK_FALSE(e[2]["observables"].contains("state"));
  CHECK_FALSE(e[2]["observables"].contains("termination"));
  CHECK_FALSE(e[2]["observables"].contains("seconds.total"));

  const std::string csv = apps::ensemble_csv("lin", e, true);
  CHECK(csv.rfind("scene,grid_index,grid_mean_overlap,n_seeds,mean_overlap.mean,mean_overlap.sem,mean_overlap.n,z.mean", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);
}

TEST_CASE("a failed or at-bound fit is left out of the ensemble and counted", "[unit]") {
  const apps::EnsembleGrid grid{1e-5, 4};
  std::vector<apps::SeedStates> seeds(3);
  seeds[0] = {1, {state(0, 0.0, 3.0, 1.6)}};
  seeds[1] = {2, {state(0, 0.1, 3.2, 5.1, false)}};  // not converged: delta = 5.1 must not count
  ordered_json at_bound = state(0, -0.1, 3.4, 1.0);
  at_bound["fit_fn"]["at_bound"] = ordered_json::array({"b"});
  seeds[2] = {3, {at_bound}};
  const ordered_json e = apps::ensemble_states(seeds, grid);
  REQUIRE(e.size() == 1);
  const ordered_json& d = e[0]["observables"]["fit_fn.delta"];
  CHECK(d["mean"].get<double>() == Approx(1.6));
  CHECK(d["n"].get<int>() == 1);
  CHECK(e[0]["excluded_fits"]["fit_fn"].get<int>() == 2);
  CHECK(e[0]["observables"]["z"]["n"].get<int>() == 3);  // the rest of the states still count
}

namespace {

// A made-up run with exact power laws: at grid point k, <xi_n> = grid.at(k) = c (phi - phi_J),
// p = a (phi - phi_J)^alpha, delta_z = b (phi - phi_J)^beta.
struct MadeUpRun {
  std::uint64_t seed;
  double phi_j, a, alpha, b, beta;
  std::int64_t first_k, last_k;
};
constexpr double kC = 0.05;  // <xi_n> / (phi - phi_J)

std::vector<ordered_json> made_up_states(const MadeUpRun& r, const apps::EnsembleGrid& g) {
  std::vector<ordered_json> out;
  for (std::int64_t k = r.first_k; k <= r.last_k; ++k) {
    const double xi = g.at(k), dphi = xi / kC;
    ordered_json s;
    s["state"] = k - r.first_k;
    s["state_mean_overlap"] = xi;
    s["mean_overlap"] = xi;
    s["packing_fraction"] = r.phi_j + dphi;
    s["pressure"] = r.a * std::pow(dphi, r.alpha);
    s["delta_z"] = r.b * std::pow(dphi, r.beta);
    out.push_back(std::move(s));
  }
  return out;
}

// Mean and standard error (n - 1 in the variance), written out for the hand values below.
std::pair<double, double> hand_mean_sem(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return {m, std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()))};
}

}  // namespace

TEST_CASE("jamming scaling over seeds: per-seed phi_J and exponents, their mean and sem, the ensemble fit",
          "[unit][known-answer]") {
  const apps::EnsembleGrid grid{1e-5, 4};
  // Seeds 1-3: 9 states each (grid points 0..8) with their own phi_J and exponents; seed 4 only 3
  // states (6..8): too few for phi_J (its pressure and delta_z fits are `fitted: false`), enough
  // for the fits against <xi_n>.
  const std::vector<MadeUpRun> runs = {{1, 0.8400, 0.30, 1.00, 1.2, 0.50, 0, 8},
                                       {2, 0.8420, 0.45, 1.10, 0.9, 0.60, 0, 8},
                                       {3, 0.8370, 0.38, 1.20, 1.5, 0.40, 0, 8},
                                       {4, 0.8410, 0.33, 1.05, 1.1, 0.55, 6, 8}};
  std::vector<apps::SeedStates> seeds;
  std::vector<ordered_json> scaling;
  for (const auto& r : runs) {
    seeds.push_back({r.seed, made_up_states(r, grid)});
    scaling.push_back(apps::scaling_json(seeds.back().states));  // the run's own fit, as analyze --all
  }
  const ordered_json states = apps::ensemble_states(seeds, grid);
  const ordered_json e = apps::ensemble_scaling(seeds, scaling, states);

  // Per seed: the run's own fit, which recovers the made-up phi_J and exponents.
  REQUIRE(e["seeds"].size() == 4);
  for (std::size_t q = 0; q < 3; ++q) {
    const ordered_json& s = e["seeds"][q];
    CHECK(s["seed"] == runs[q].seed);
    CHECK(s["n_states"] == 9);
    CHECK(s["phi_J"].get<double>() == Approx(runs[q].phi_j).epsilon(1e-9));
    CHECK(s["phi_J"] == scaling[q]["phi_J"]);
    CHECK(s["pressure"]["fitted"] == true);
    CHECK(s["pressure"]["exponent"].get<double>() == Approx(runs[q].alpha).epsilon(1e-5));
    CHECK(s["delta_z"]["exponent"].get<double>() == Approx(runs[q].beta).epsilon(1e-5));
    CHECK(s["pressure_vs_overlap"]["exponent"].get<double>() == Approx(runs[q].alpha).epsilon(1e-9));
    CHECK(s["delta_z_vs_overlap"]["exponent"].get<double>() == Approx(runs[q].beta).epsilon(1e-9));
  }
  const ordered_json& s4 = e["seeds"][3];
  CHECK(s4["pressure"]["fitted"] == false);
  CHECK(s4["phi_J"].is_null());
  CHECK(s4["pressure"]["skipped_because"].get<std::string>().find("4 or more states") != std::string::npos);
  CHECK(s4["delta_z"]["fitted"] == false);
  CHECK(s4["pressure_vs_overlap"]["fitted"] == true);

  // Over seeds, by hand: phi_J and the exponents against phi - phi_J of seeds 1-3 (seed 4
  // excluded and named), the exponents against <xi_n> of all four.
  const ordered_json& o = e["over_seeds"];
  const auto check = [&](const char* key, const std::vector<double>& v, double eps, const ordered_json& excluded) {
    INFO(key);
    const auto [m, sem] = hand_mean_sem(v);
    CHECK(o[key]["mean"].get<double>() == Approx(m).epsilon(eps));
    CHECK(o[key]["sem"].get<double>() == Approx(sem).epsilon(1e3 * eps));
    CHECK(o[key]["n"].get<std::size_t>() == v.size());
    CHECK(o[key]["excluded_seeds"] == excluded);
  };
  const ordered_json four = ordered_json::array({4}), none = ordered_json::array();
  check("phi_J", {0.8400, 0.8420, 0.8370}, 1e-9, four);
  // phi_J: mean 0.839667, sd 0.002517, sem 0.001453
  CHECK(o["phi_J"]["sem"].get<double>() == Approx(0.0025166 / std::sqrt(3.0)).epsilon(1e-4));
  check("pressure.exponent", {1.00, 1.10, 1.20}, 1e-5, four);
  CHECK(o["pressure.exponent"]["sem"].get<double>() == Approx(0.1 / std::sqrt(3.0)).epsilon(1e-3));
  check("delta_z.exponent", {0.50, 0.60, 0.40}, 1e-5, four);
  check("pressure_vs_overlap.exponent", {1.00, 1.10, 1.20, 1.05}, 1e-9, none);
  check("delta_z_vs_overlap.exponent", {0.50, 0.60, 0.40, 0.55}, 1e-9, none);

  // The ensemble fit: only grid points 6, 7, 8 hold every seed. There mean p and mean delta_z
  // against <xi_n>, a straight line in logs computed here by hand.
  const ordered_json& f = e["ensemble_fit"];
  CHECK(f["n_seeds"] == 4);
  REQUIRE(f["points"].size() == 3);
  std::vector<double> lx, lp, ld;
  for (std::int64_t k = 6; k <= 8; ++k) {
    const double xi = grid.at(k), dphi = xi / kC;
    double p = 0.0, d = 0.0;
    for (const auto& r : runs) p += r.a * std::pow(dphi, r.alpha) / 4.0, d += r.b * std::pow(dphi, r.beta) / 4.0;
    const ordered_json& pt = f["points"][static_cast<std::size_t>(k - 6)];
    CHECK(pt["grid_index"] == k);
    CHECK(pt["pressure"]["mean"].get<double>() == Approx(p).epsilon(1e-12));
    CHECK(pt["pressure"]["n"] == 4);
    CHECK(pt["mean_overlap"]["mean"].get<double>() == Approx(xi).epsilon(1e-12));
    lx.push_back(std::log(xi)), lp.push_back(std::log(p)), ld.push_back(std::log(d));
  }
  const auto slope = [&](const std::vector<double>& y) {
    const double mx = (lx[0] + lx[1] + lx[2]) / 3.0, my = (y[0] + y[1] + y[2]) / 3.0;
    double sxy = 0.0, sxx = 0.0;
    for (std::size_t q = 0; q < 3; ++q) sxy += (lx[q] - mx) * (y[q] - my), sxx += (lx[q] - mx) * (lx[q] - mx);
    return sxy / sxx;
  };
  CHECK(f["pressure_vs_overlap"]["fitted"] == true);
  CHECK(f["pressure_vs_overlap"]["n"] == 3);
  CHECK(f["pressure_vs_overlap"]["exponent"].get<double>() == Approx(slope(lp)).epsilon(1e-10));
  CHECK(f["delta_z_vs_overlap"]["exponent"].get<double>() == Approx(slope(ld)).epsilon(1e-10));
  // A mean of power laws is not one: the mean p bends between the seeds' exponents 1.0 and 1.2
  // (its residual is small, not zero).
  CHECK(f["pressure_vs_overlap"]["exponent"].get<double>() > 1.0);
  CHECK(f["pressure_vs_overlap"]["exponent"].get<double>() < 1.2);
  CHECK(f["pressure_vs_overlap"]["exponent_error"].get<double>() > 0.0);

  // The CSV: a row per seed, mean, sem, n, and the ensemble fit.
  const std::string csv = apps::ensemble_scaling_csv("lin", e, true);
  INFO(csv);
  CHECK(csv.rfind("scene,row,seed,n,phi_J,phi_J_error,pressure.exponent,pressure.exponent_error,", 0) == 0);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 1 + 4 + 3 + 1);
  CHECK(csv.find("\nlin,seed,4,3,NaN,NaN,NaN,NaN,NaN,NaN,1.0") != std::string::npos);
  CHECK(csv.find("\nlin,n,NaN,NaN,3,NaN,3,NaN,3,NaN,4,NaN,4,NaN\n") != std::string::npos);
  CHECK(csv.find("\nlin,ensemble_fit,NaN,3,") != std::string::npos);
}

TEST_CASE("jamming scaling over seeds: a run without a scaling object is excluded and named", "[unit]") {
  const apps::EnsembleGrid grid{1e-5, 4};
  std::vector<apps::SeedStates> seeds = {{7, made_up_states({7, 0.84, 0.3, 1.0, 1.0, 0.5, 0, 5}, grid)},
                                         {8, made_up_states({8, 0.85, 0.3, 1.0, 1.0, 0.5, 0, 5}, grid)}};
  const std::vector<ordered_json> scaling = {apps::scaling_json(seeds[0].states), ordered_json()};
  const ordered_json e = apps::ensemble_scaling(seeds, scaling, apps::ensemble_states(seeds, grid));
  CHECK(e["seeds"][1]["pressure"]["fitted"] == false);
  CHECK(e["seeds"][1]["pressure_vs_overlap"]["skipped_because"].get<std::string>().find("no scaling") !=
        std::string::npos);
  CHECK(e["over_seeds"]["phi_J"]["n"] == 1);
  CHECK(e["over_seeds"]["phi_J"]["mean"].get<double>() == Approx(0.84).epsilon(1e-9));
  CHECK(e["over_seeds"]["phi_J"]["sem"].is_null());  // one seed: no standard error
  CHECK(e["over_seeds"]["pressure_vs_overlap.exponent"]["excluded_seeds"] == ordered_json::array({8}));
  // The ensemble fit does not need the runs' fits: both seeds' states, 6 points.
  CHECK(e["ensemble_fit"]["points"].size() == 6);
  CHECK(e["ensemble_fit"]["pressure_vs_overlap"]["exponent"].get<double>() == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("mean_sem: hand values, non-finite values ignored", "[unit]") {
  const double nan = std::nan("");
  auto r = apps::mean_sem({1.0, 2.0, 3.0, 6.0, nan});
  CHECK(r.n == 4);
  CHECK(r.mean == Approx(3.0));
  // deviations -2, -1, 0, 3: sum of squares 14, variance 14/3, sem sqrt(14/3/4)
  CHECK(r.sem == Approx(std::sqrt(14.0 / 12.0)));
  r = apps::mean_sem({});
  CHECK(r.n == 0);
  CHECK(std::isnan(r.mean));
}

TEST_CASE("P(f~n) averaged over realisations against pooled", "[unit]") {
  // Two realisations with the same shape of P(f~n) (f = 1, 3 in units of their own mean 2) but
  // mean forces 1 and 10 times apart: averaged, both give the same f~n; pooled, the large one
  // dominates the mean and the small one collapses towards 0.
  const std::vector<std::vector<double>> fn = {{1.0, 3.0}, {10.0, 30.0, 0.0, -1.0}};  // fn <= 0 ignored
  const ordered_json d = apps::fn_distribution(fn, 4, 4, 1e-2);
  CHECK(d["n_seeds"].get<int>() == 2);
  CHECK(d["mean_fn"]["mean"].get<double>() == Approx(11.0));
  const ordered_json& lin = d["lin"];
  // Common edges: [0, largest f~n]; averaged f~n are 0.5, 1.5 in both; pooled mean is 11:
  // f~n = 1/11, 3/11, 10/11, 30/11 -> largest 30/11 = 2.727.
  const double hi = 30.0 / 11.0;
  REQUIRE(lin["edges"].size() == 5);
  CHECK(lin["edges"][4].get<double>() == Approx(hi));
  const double w = hi / 4.0;
  // averaged: 0.5 in bin 0 (w = 0.68), 1.5 in bin 2 ([1.36, 2.05)), density 1/(2 w) per seed.
  CHECK(lin["averaged"][0].get<double>() == Approx(0.5 / w));
  CHECK(lin["averaged"][1].get<double>() == Approx(0.0));
  CHECK(lin["averaged"][2].get<double>() == Approx(0.5 / w));
  CHECK(lin["averaged_sem"][0].get<double>() == Approx(0.0).margin(1e-12));
  // pooled: 1/11 and 3/11 in bin 0, 10/11 in bin 1, 30/11 in bin 3; density count / (4 w).
  CHECK(lin["pooled"][0].get<double>() == Approx(2.0 / (4.0 * w)));
  CHECK(lin["pooled"][1].get<double>() == Approx(1.0 / (4.0 * w)));
  CHECK(lin["pooled"][2].get<double>() == Approx(0.0));
  CHECK(lin["pooled"][3].get<double>() == Approx(1.0 / (4.0 * w)));
  CHECK(d.contains("log"));
}

TEST_CASE("report figures: a failed or at-bound fit is hollow and out of the autoscaled range", "[unit][report]") {
  test::TempDir dir;
  const std::string cmd = std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR + "/tests/python/check_failed_fits.py " +
                          JAMKIT_SOURCE_DIR + "/apps/report " + dir.file("fig");
  const auto r = test::run_command(cmd);
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("check_failed_fits: ok") != std::string::npos);
}
