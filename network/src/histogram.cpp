// Fixed-edge histograms (docs/analysis.md, Histograms and scatter data).
#include "jamkit/network/histogram.hpp"

#include <cassert>
#include <cmath>

namespace jamkit::network {

std::vector<double> Histogram::centers() const {
  std::vector<double> c(counts.size());
  for (std::size_t k = 0; k < c.size(); ++k)
    c[k] = logarithmic ? std::sqrt(edges[k] * edges[k + 1]) : 0.5 * (edges[k] + edges[k + 1]);
  return c;
}

std::vector<double> Histogram::density() const {
  std::vector<double> d(counts.size(), 0.0);
  if (n_samples <= 0) return d;
  for (std::size_t k = 0; k < d.size(); ++k)
    d[k] = counts[k] / (static_cast<double>(n_samples) * (edges[k + 1] - edges[k]));
  return d;
}

std::vector<double> Histogram::density_error() const {
  std::vector<double> d(counts.size(), 0.0);
  if (n_samples <= 0) return d;
  for (std::size_t k = 0; k < d.size(); ++k)
    d[k] = std::sqrt(counts[k]) / (static_cast<double>(n_samples) * (edges[k + 1] - edges[k]));
  return d;
}

Histogram make_histogram(const std::vector<double>& values, double lo, double hi, int n,
                         bool logarithmic) {
  assert(n >= 1 && hi > lo && (!logarithmic || lo > 0.0));
  Histogram h;
  h.logarithmic = logarithmic;
  h.edges.resize(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    h.edges[static_cast<std::size_t>(k)] =
        logarithmic ? lo * std::pow(hi / lo, s) : lo + (hi - lo) * s;
  }
  h.edges.front() = lo;
  h.edges.back() = hi;
  h.counts.assign(static_cast<std::size_t>(n), 0.0);
  h.n_samples = static_cast<std::int64_t>(values.size());
  const std::size_t nb = h.counts.size();
  const double scale = logarithmic ? n / std::log(hi / lo) : n / (hi - lo);
  for (double v : values) {
    if (std::isnan(v)) continue;  // in no bin, and neither under- nor overflow (still in n_samples)
    if (v < lo) {
      ++h.underflow;
    } else if (v > hi) {
      ++h.overflow;
    } else {
      // Bin b holds [e_b, e_{b+1}); the last bin is closed so that the largest value counts.
      // The arithmetic guess is corrected against the stored edges, so a value on an edge
      // lands in the bin those edges say.
      const double g = (logarithmic ? std::log(v / lo) : v - lo) * scale;
      std::size_t b = g >= static_cast<double>(nb) ? nb - 1 : g > 0.0 ? static_cast<std::size_t>(g) : 0;
      while (b > 0 && v < h.edges[b]) --b;
      while (b + 1 < nb && v >= h.edges[b + 1]) ++b;
      h.counts[b] += 1.0;
    }
  }
  return h;
}

}  // namespace jamkit::network
