// Ensembles over seeds (jamkit study, docs/study.md): states of several runs of one scene matched
// on the protocol's <xi_n> grid, every scalar observable of their analyses as mean, standard
// error and count, and P(f~n) averaged over realisations against pooled.
//
//   std::vector<apps::SeedStates> seeds = {{1, states_of_seed_1}, {2, states_of_seed_2}};
//   apps::EnsembleGrid grid{1e-5, 4};
//   nlohmann::ordered_json matched = apps::ensemble_states(seeds, grid);   // [{grid_index, ...}, ...]
//   std::string csv = apps::ensemble_csv("linear", matched);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace jamkit::apps {

// The protocol's grid of stored states: <xi_n>_k = first_mean_overlap * 10^(k / states_per_decade).
struct EnsembleGrid {
  double first_mean_overlap = 0.0;
  int states_per_decade = 0;
  // Position of <xi_n> on the grid in units of the grid spacing (k + offset).
  double position(double mean_overlap) const;
  double at(std::int64_t k) const;
};

// One run's analysed states (`jamkit analyze RUN --all --json`'s "states").
struct SeedStates {
  std::uint64_t seed = 0;
  std::vector<nlohmann::ordered_json> states;
};

// States of different seeds that sit at one grid point. A state is matched to the nearest grid
// index k = round(position(<xi_n>)) (<xi_n>: the generating run's `state_mean_overlap`, else the
// analysis's `mean_overlap`); a seed with two states at one k keeps the nearer and counts the
// other as dropped; a seed with none at k is absent there (n counts the seeds present).
struct MatchedState {
  std::int64_t grid_index = 0;
  std::vector<std::size_t> seed_index;   // into the SeedStates list
  std::vector<std::size_t> state_index;  // into that seed's states
  double max_abs_offset = 0.0;           // largest |position - k| among the members
};
struct Matching {
  std::vector<MatchedState> states;  // in increasing grid index
  std::int64_t dropped = 0;          // states not used (a nearer state of the same seed at their k)
  std::int64_t unplaced = 0;         // states without a finite positive <xi_n>
};
Matching match_states(const std::vector<SeedStates>& seeds, const EnsembleGrid& grid);

// Mean, standard error (sample standard deviation / sqrt(n), n - 1 in the variance) and count of
// the finite values; sem is NaN for n < 2, mean NaN for n = 0.
struct MeanSem {
  double mean;
  double sem;
  std::int64_t n;
};
MeanSem mean_sem(const std::vector<double>& values);

// Every numeric scalar of the state objects, flattened as in the CSV (`fit_fn.delta`), except
// identity keys (`state`), timings (`seconds`, `*_s`) and the values of a fit that failed: an object holding
// "converged": false or a non-empty "at_bound" list contributes nothing (its `excluded` count says
// how many seeds it lost). Result: one object per matched state: grid_index,
// grid_mean_overlap, n_seeds, seeds, max_abs_offset, then key -> {mean, sem, n}.
nlohmann::ordered_json ensemble_states(const std::vector<SeedStates>& seeds, const EnsembleGrid& grid);

// CSV of one scene's ensemble_states: columns scene, grid_index, grid_mean_overlap, n_seeds, then
// <key>.mean, <key>.sem, <key>.n for every observable (union over states, first-seen order).
std::string ensemble_csv(const std::string& scene, const nlohmann::ordered_json& states, bool header);

// Jamming scaling over a scene's seeds (docs/study.md, "Jamming scaling over the ensemble"), from
// each run's own `scaling` (`jamkit analyze --all`, docs/analysis.md; null when the analysis has
// none) and the scene's ensemble_states:
//   seeds:        per seed its n_states, phi_J, phi_J_error and the four fits' {fitted,
//                 exponent, exponent_error} (skipped_because when not fitted);
//   over_seeds:   phi_J, pressure.exponent, delta_z.exponent, pressure_vs_overlap.exponent,
//                 delta_z_vs_overlap.exponent as {mean, sem, n, excluded_seeds}: a seed whose fit
//                 of that quantity is `fitted: false` (phi_J and pressure: the 3-parameter fit;
//                 delta_z: its fit at that phi_J; the others: their own) or has no value is left
//                 out and named in excluded_seeds;
//   ensemble_fit: the mean p and mean delta_z of the matched states every seed (with states) is
//                 present at, against the mean <xi_n> (`mean_overlap`) there, fitted as the run's
//                 own pressure_vs_overlap and delta_z_vs_overlap are (network::fit_power_law): the
//                 points {grid_index, mean_overlap, pressure, delta_z} ({mean, sem, n}) and the fits.
nlohmann::ordered_json ensemble_scaling(const std::vector<SeedStates>& seeds,
                                        const std::vector<nlohmann::ordered_json>& run_scaling,
                                        const nlohmann::ordered_json& states);

// CSV of the scaling of every scene (DIR/ensemble_scaling.csv): columns scene, row, seed, n, then
// phi_J, phi_J_error and <fit>.exponent, <fit>.exponent_error of pressure, delta_z,
// pressure_vs_overlap, delta_z_vs_overlap. Rows: `seed` (one per seed, n = its states), `mean`,
// `sem`, `n` (over seeds; the errors columns empty) and `ensemble_fit` (n = points; only the two
// vs_overlap fits). Empty cells are NaN.
std::string ensemble_scaling_csv(const std::string& scene, const nlohmann::ordered_json& scaling, bool header);

// P(f~n) of one matched state from the normal forces (fn > 0) of each seed's state, on common
// edges (linear [0, largest f~n of all seeds], logarithmic [log_min, largest]):
//   averaged: each seed's fn normalised by its own <fn>, its density, then mean and standard error
//             over seeds bin by bin;
//   pooled:   every seed's fn in one sample normalised by the pooled <fn>, one density.
// Near jamming <fn> differs between realisations and pooling then distorts P(f) (docs/study.md).
nlohmann::ordered_json fn_distribution(const std::vector<std::vector<double>>& fn_per_seed, int lin_bins,
                                       int log_bins, double log_min);

}  // namespace jamkit::apps
