// jamkit::network::Histogram — the one histogram type of the project: the analysis's
// distributions (docs/analysis.md, Histograms) and the binned densities the fits are fitted to
// (docs/fits.md) are the same bins.
//
//   const network::Histogram h = network::make_histogram(values, 0.0, 5.0, 50, false);
//   std::vector<double> d = h.density(), e = h.density_error();
#pragma once

#include <cstdint>
#include <vector>

namespace jamkit::network {

// A histogram with edges (n + 1) and counts (n). Densities are counts / (n_samples * width),
// so that they integrate to the fraction of samples inside the range; errors are Poisson.
struct Histogram {
  std::vector<double> edges;
  std::vector<double> counts;
  std::int64_t n_samples = 0;  // all samples offered, including under- and overflow
  std::int64_t underflow = 0;
  std::int64_t overflow = 0;
  bool logarithmic = false;

  bool empty() const { return counts.empty(); }
  std::vector<double> centers() const;  // arithmetic (linear) or geometric (log) bin centres
  std::vector<double> density() const;
  std::vector<double> density_error() const;
};

// Histograms over fixed edges: [lo, hi] split into n bins, linear or logarithmic. Contract
// (asserted): n >= 1, hi > lo, and lo > 0 for logarithmic bins.
// The last bin includes hi.
Histogram make_histogram(const std::vector<double>& values, double lo, double hi, int n,
                         bool logarithmic);

}  // namespace jamkit::network
