// Jamming scaling (docs/analysis.md, "Jamming scaling"). The 3-parameter fit
// log p = log a + alpha log(phi - phi_J) is linear in (log a, alpha) for a fixed phi_J, so
// phi_J is found by minimizing the profile residual RSS(phi_J) (a scan over logarithmically
// spaced distances below the smallest phi, then golden-section refinement); the errors are those
// of the full Gauss-Newton covariance s^2 (J^T J)^-1 at the optimum, s^2 = RSS / (n - 3).
#include "jamkit/network/scaling.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace jamkit::network {

namespace {

struct Line {
  double a = core::kNaN, b = core::kNaN, rss = core::kNaN;  // y = a + b x
  double sb = core::kNaN, sa = core::kNaN;
};

Line regress(const std::vector<double>& x, const std::vector<double>& y) {
  Line l;
  const double n = static_cast<double>(x.size());
  if (x.size() < 2) return l;
  double mx = 0.0, my = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
  mx /= n, my /= n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) sxx += (x[k] - mx) * (x[k] - mx), sxy += (x[k] - mx) * (y[k] - my);
  if (!(sxx > 0.0)) return l;
  l.b = sxy / sxx;
  l.a = my - l.b * mx;
  double rss = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double r = y[k] - l.a - l.b * x[k];
    rss += r * r;
  }
  l.rss = rss;
  if (x.size() >= 3) {
    const double s2 = rss / (n - 2.0);
    l.sb = std::sqrt(s2 / sxx);
    l.sa = std::sqrt(s2 * (1.0 / n + mx * mx / sxx));
  }
  return l;
}

bool usable(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y) {
  PowerLawFit f;
  std::vector<double> lx, ly;
  for (std::size_t k = 0; k < std::min(x.size(), y.size()); ++k)
    if (usable(x[k]) && usable(y[k])) lx.push_back(std::log(x[k])), ly.push_back(std::log(y[k]));
  f.n = static_cast<std::int64_t>(lx.size());
  if (lx.size() < 2) {
    f.skipped_because = "fewer than 2 points with x > 0 and y > 0";
    return f;
  }
  const Line l = regress(lx, ly);
  if (!std::isfinite(l.b)) {
    f.skipped_because = "all x equal";
    return f;
  }
  f.fitted = true;
  f.exponent = l.b, f.exponent_error = l.sb;
  f.prefactor = std::exp(l.a), f.log_prefactor_error = l.sa;
  f.rms_log_residual = std::sqrt(l.rss / static_cast<double>(lx.size()));
  return f;
}

JammingScaling fit_jamming_scaling(const ScalingInput& in) {
  JammingScaling s;
  std::vector<double> phi, p;
  for (std::size_t k = 0; k < std::min(in.phi.size(), in.pressure.size()); ++k)
    if (std::isfinite(in.phi[k]) && usable(in.pressure[k])) phi.push_back(in.phi[k]), p.push_back(in.pressure[k]);
  s.n_states = static_cast<std::int64_t>(phi.size());
  s.pressure_vs_overlap = fit_power_law(in.mean_overlap, in.pressure);
  s.delta_z_vs_overlap = fit_power_law(in.mean_overlap, in.delta_z);
  if (phi.size() < 4) {
    s.pressure.skipped_because = s.delta_z.skipped_because = "phi_J needs 4 or more states with p > 0";
    return s;
  }
  const double pmin = *std::min_element(phi.begin(), phi.end());
  const double span = *std::max_element(phi.begin(), phi.end()) - pmin;
  if (!(span > 0.0)) {
    s.pressure.skipped_because = s.delta_z.skipped_because = "all states have the same phi";
    return s;
  }
  std::vector<double> ly(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) ly[k] = std::log(p[k]);
  // Profile RSS at phi_J = pmin - delta.
  const auto rss_at = [&](double log_delta) {
    const double pj = pmin - std::exp(log_delta);
    std::vector<double> lx(phi.size());
    for (std::size_t k = 0; k < phi.size(); ++k) lx[k] = std::log(phi[k] - pj);
    const Line l = regress(lx, ly);
    return std::isfinite(l.rss) ? l.rss : std::numeric_limits<double>::infinity();
  };
  const double lo = std::log(span * 1e-8), hi = std::log(span * 1e2);
  constexpr int kScan = 200;
  int best = 0;
  double best_rss = std::numeric_limits<double>::infinity();
  for (int q = 0; q <= kScan; ++q) {
    const double r = rss_at(lo + (hi - lo) * q / kScan);
    if (r < best_rss) best_rss = r, best = q;
  }
  double a = lo + (hi - lo) * std::max(0, best - 1) / kScan, b = lo + (hi - lo) * std::min(kScan, best + 1) / kScan;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a), fc = rss_at(c), fd = rss_at(d);
  for (int it = 0; it < 100 && b - a > 1e-10; ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - g * (b - a), fc = rss_at(c);
    else a = c, c = d, fc = fd, d = a + g * (b - a), fd = rss_at(d);
  }
  const double log_delta = 0.5 * (a + b);
  s.phi_j = pmin - std::exp(log_delta);
  std::vector<double> dphi(phi.size());
  for (std::size_t k = 0; k < phi.size(); ++k) dphi[k] = phi[k] - s.phi_j;
  s.pressure = fit_power_law(dphi, p);
  if (best == 0 || best == kScan) {  // optimum at an end of the scan: phi_J is not determined
    s.pressure.fitted = false;
    s.pressure.skipped_because = "the residual has no minimum in phi_J (phi_J at the end of the scanned range)";
  } else if (s.pressure.fitted && !(s.pressure.exponent > 0.0)) {  // no jamming: p must grow with phi
    s.pressure.fitted = false;
    s.pressure.skipped_because = "the pressure does not grow with phi (fitted exponent <= 0)";
  }
  // Errors of the 3-parameter fit: r_k = log p_k - log a - alpha log(phi_k - phi_J).
  const double n = static_cast<double>(phi.size());
  double jtj[3][3] = {};
  double rss = 0.0;
  for (std::size_t k = 0; k < phi.size(); ++k) {
    const double l = std::log(dphi[k]);
    const double r = ly[k] - std::log(s.pressure.prefactor) - s.pressure.exponent * l;
    rss += r * r;
    const double jk[3] = {-1.0, -l, s.pressure.exponent / dphi[k]};
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v) jtj[u][v] += jk[u] * jk[v];
  }
  // Inverse of the symmetric 3 x 3 matrix by cofactors.
  const auto& m = jtj;
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  const double s2 = rss / (n - 3.0);
  if (std::isfinite(det) && det > 0.0 && phi.size() >= 5) {
    const double i00 = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / det;
    const double i11 = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
    const double i22 = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
    s.pressure.log_prefactor_error = std::sqrt(s2 * i00);
    s.pressure.exponent_error = std::sqrt(s2 * i11);
    s.phi_j_error = std::sqrt(s2 * i22);
  } else {
    s.pressure.exponent_error = s.pressure.log_prefactor_error = core::kNaN;
  }
  // A minimum inside the scan that the data barely pin down: an error of phi_J beyond the
  // states' own phi range leaves phi_J, and with it both exponents against phi - phi_J, without
  // meaning (docs/analysis.md, "Jamming scaling").
  if (s.pressure.fitted && std::isfinite(s.phi_j_error) && s.phi_j_error > span) {
    s.pressure.fitted = false;
    s.pressure.skipped_because = fmt::format(
        "phi_J is not determined by the data (its error {:.3g} exceeds the states' phi range {:.3g})", s.phi_j_error, span);
  }
  std::vector<double> dphi_all(in.phi.size());
  for (std::size_t k = 0; k < in.phi.size(); ++k) dphi_all[k] = in.phi[k] - s.phi_j;
  if (s.pressure.fitted) s.delta_z = fit_power_law(dphi_all, in.delta_z);
  else s.delta_z.skipped_because = "no phi_J";
  return s;
}

}  // namespace jamkit::network
