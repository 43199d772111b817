// Jamming scaling (docs/analysis.md, "Jamming scaling"): phi_J and exponents recovered from
// synthetic states with known laws, with and without noise.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "jamkit/network/scaling.hpp"

using namespace jamkit;

namespace {
// States at phi_J + dphi, dphi from 1e-4 to 3e-2 (log-spaced), p = a dphi^alpha, delta_z =
// b dphi^beta, <xi_n> = dphi / 2, each times exp(noise * N(0, 1)).
network::ScalingInput synthetic(double phi_j, double alpha, double beta, double noise, std::uint64_t seed, int n = 14) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  network::ScalingInput in;
  for (int k = 0; k < n; ++k) {
    const double dphi = 1e-4 * std::pow(300.0, k / (n - 1.0));
    in.phi.push_back(phi_j + dphi);
    in.pressure.push_back(0.3 * std::pow(dphi, alpha) * std::exp(noise * g(rng)));
    in.delta_z.push_back(3.2 * std::pow(dphi, beta) * std::exp(noise * g(rng)));
    in.mean_overlap.push_back(0.5 * dphi);
  }
  return in;
}
}  // namespace

TEST_CASE("jamming scaling: exact power laws give phi_J and the exponents", "[unit][known-answer]") {
  const auto s = network::fit_jamming_scaling(synthetic(0.8412, 1.0, 0.5, 0.0, 1));
  REQUIRE(s.pressure.fitted);
  CHECK(s.n_states == 14);
  CHECK(s.phi_j == Approx(0.8412).margin(1e-8));
  CHECK(s.pressure.exponent == Approx(1.0).margin(1e-5));
  CHECK(s.pressure.prefactor == Approx(0.3).epsilon(1e-4));
  REQUIRE(s.delta_z.fitted);
  CHECK(s.delta_z.exponent == Approx(0.5).margin(1e-5));
  CHECK(s.pressure_vs_overlap.exponent == Approx(1.0).margin(1e-9));
  CHECK(s.delta_z_vs_overlap.exponent == Approx(0.5).margin(1e-9));
  CHECK(s.delta_z_vs_overlap.prefactor == Approx(3.2 * std::sqrt(2.0)).epsilon(1e-9));
}

TEST_CASE("jamming scaling: noisy states give phi_J and exponents within their errors", "[property]") {
  // 3% scatter in p and delta_z; the Hertz law alpha = 1.5 as well.
  int within = 0, total = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed)
    for (double alpha : {1.0, 1.5}) {
      const auto s = network::fit_jamming_scaling(synthetic(0.8412, alpha, 0.5, 0.03, seed));
      REQUIRE(s.pressure.fitted);
      REQUIRE(std::isfinite(s.phi_j_error));
      REQUIRE(s.phi_j_error > 0.0);
      CHECK(std::abs(s.phi_j - 0.8412) < 1e-3);
      CHECK(std::abs(s.pressure.exponent - alpha) < 0.1);
      CHECK(std::abs(s.delta_z.exponent - 0.5) < 0.1);
      total += 2;
      within += std::abs(s.phi_j - 0.8412) < 2.0 * s.phi_j_error;
      within += std::abs(s.pressure.exponent - alpha) < 2.0 * s.pressure.exponent_error;
    }
  // Two standard errors cover ~95% of honest error bars: at least 80% here.
  CHECK(within >= 0.8 * total);
}

TEST_CASE("jamming scaling: too few states or no minimum leave the fits empty", "[unit]") {
  auto in = synthetic(0.84, 1.0, 0.5, 0.0, 1, 3);
  auto s = network::fit_jamming_scaling(in);
  CHECK_FALSE(s.pressure.fitted);
  CHECK(std::isnan(s.phi_j_error));
  CHECK(s.pressure_vs_overlap.fitted);  // two or more points are enough for a line
  // p falling with phi is no jamming (an exact power law with exponent -1 otherwise).
  in = synthetic(0.84, 1.0, 0.5, 0.0, 1);
  for (double& p : in.pressure) p = 1.0 / p;
  s = network::fit_jamming_scaling(in);
  CHECK_FALSE(s.pressure.fitted);
  CHECK_FALSE(s.delta_z.fitted);
  // A constant pressure fits every phi_J equally: the residual has no minimum.
  for (double& p : in.pressure) p = 0.01;
  s = network::fit_jamming_scaling(in);
  CHECK_FALSE(s.pressure.fitted);
}

TEST_CASE("jamming scaling: states that do not pin phi_J down are not fitted (error beyond the phi range)", "[unit]") {
  // A study's Hertz seed reported phi_J +- 0.18 and a pressure exponent 71 +- 744 as "fitted".
  // Here: 8 states 1e-3 ... 3.4e-3 above phi_J with the Hertz law p ~ dphi^1.5 and 20% scatter:
  // the residual has an interior minimum (phi_J 0.8384), but its error, 3.3e-3, exceeds the
  // phi range the states cover, 2.4e-3 (before: "fitted", exponent 3.3 +- 3.0).
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  network::ScalingInput in;
  for (int k = 0; k < 8; ++k) {
    const double dphi = 1e-3 * std::pow(2.0, k / 4.0);
    in.phi.push_back(0.84 + dphi);
    in.pressure.push_back(0.3 * std::pow(dphi, 1.5) * std::exp(0.2 * g(rng)));
    in.delta_z.push_back(3.2 * std::sqrt(dphi));
    in.mean_overlap.push_back(0.5 * dphi);
  }
  const auto s = network::fit_jamming_scaling(in);
  INFO("phi_J " << s.phi_j << " +- " << s.phi_j_error << ": " << s.pressure.skipped_because);
  CHECK_FALSE(s.pressure.fitted);
  CHECK(s.pressure.skipped_because.find("not determined") != std::string::npos);
  CHECK_FALSE(s.delta_z.fitted);
  // The fits against <xi_n> do not need phi_J.
  CHECK(s.pressure_vs_overlap.fitted);
}
