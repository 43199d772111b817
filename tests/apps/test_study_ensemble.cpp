// Ensembles over seeds (apps/study_ensemble.hpp, docs/study.md) against hand computations on
// made-up analyses: matching on the grid with missing and shifted points, mean/sem/n, failed fits
// excluded, and P(f~n) averaged against pooled.
#include <catch2/catch.hpp>

#include <cmath>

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
