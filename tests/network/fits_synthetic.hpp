// Synthetic force samples for the fit tests and bench/bench_fits.cpp: seeded draws from known
// densities, independent of network/src/fits.cpp (own generator, own quadrature).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <vector>

namespace jamkit::testing {

// splitmix64 mapped to (0, 1) by the top 53 bits (+ half an ulp so 0 is never drawn).
struct TestRng {
  std::uint64_t s;
  double uniform() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;
  }
  double normal() {  // Box-Muller
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
};

// Composite Simpson on [a, c] with n (even) panels.
inline double simpson(const std::function<double(double)>& f, double a, double c, int n) {
  const double h = (c - a) / n;
  double s = f(a) + f(c);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}

// Draws n samples of an unnormalised density g on [0, upper] by inverting its tabulated CDF
// (trapezoid on 200001 nodes, linear inverse interpolation).
inline std::vector<double> sample_inverse_cdf(const std::function<double(double)>& g, double upper, std::size_t n,
                                              std::uint64_t seed) {
  const int m = 200000;
  std::vector<double> x(m + 1), cdf(m + 1, 0.0);
  for (int i = 0; i <= m; ++i) x[i] = upper * i / m;
  for (int i = 1; i <= m; ++i) cdf[i] = cdf[i - 1] + 0.5 * (g(x[i - 1]) + g(x[i])) * (x[i] - x[i - 1]);
  for (auto& c : cdf) c /= cdf[m];
  TestRng rng{seed};
  std::vector<double> out(n);
  for (auto& v : out) {
    const double u = rng.uniform();
    const auto it = std::lower_bound(cdf.begin(), cdf.end(), u);
    const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - cdf.begin()));
    const double t = (u - cdf[i - 1]) / std::max(cdf[i] - cdf[i - 1], 1e-300);
    v = x[i - 1] + t * (x[i] - x[i - 1]);
  }
  return out;
}

inline void normalise_to_unit_mean(std::vector<double>& v) {
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  for (auto& x : v) x /= mean;
}

// The paper's form f^nu exp(-|(f - b)/w|^delta), unnormalised.
inline double paper_form(double nu, double b, double w, double delta, double f) {
  return std::pow(f, nu) * std::exp(-std::pow(std::abs((f - b) / w), delta));
}

struct FnTruth {
  double nu, b, w, delta, N;
};

// Given nu, w, delta: the b that gives unit mean (bisection) and the N that normalises.
inline FnTruth unit_mean_truth(double nu, double w, double delta) {
  auto moment = [&](double b, int k, int panels) {
    return simpson([&](double f) { return (k ? f : 1.0) * paper_form(nu, b, w, delta, f); }, 0.0, 30.0, panels);
  };
  double lo = -3.0, hi = 3.0;  // b to ~1e-7 (the kink of |f - b|^delta limits Simpson to ~h^2.7)
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (moment(mid, 1, 6000) / moment(mid, 0, 6000) > 1.0 ? hi : lo) = mid;
  }
  const double b = 0.5 * (lo + hi);
  return {nu, b, w, delta, moment(b, 0, 200000)};
}

}  // namespace jamkit::testing
