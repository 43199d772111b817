#include "jamkit/network/analysis.hpp"
#include "jamkit/core/timer.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <limits>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"

namespace jamkit::network {

namespace {

using core::Clock;
using core::seconds_since;

// A sample whose relative spread is below this is constant up to rounding: its shape moments
// (skewness, kurtosis) and correlations are undefined rather than rounding noise.
constexpr double kConstantRelative = 1e-12;

// eta a little above 1 is rounding of a contact truncated at the Coulomb limit (|ft| = mu fn);
// beyond this it is a Coulomb violation in the input, which is counted and reported.
constexpr double kEtaSlack = 1e-6;

void require(bool ok, const char* field, const std::string& value, const char* rule) {
  if (!ok) throw core::InputError("analysis options", 0, field, value, rule);
}

}  // namespace

void AnalysisOptions::validate() const {
  for (auto [name, v] : {std::pair{"lin_bins", lin_bins}, std::pair{"log_bins", log_bins},
                         std::pair{"eta_bins", eta_bins}})
    require(v >= 1 && v <= 1000000, name, std::to_string(v), "must be in [1, 1000000]");
  require(log_min > 0.0 && log_min < 1.0, "log_min", core::format_value(log_min),
          "must be in (0, 1): the lowest logarithmic edge of a force normalised by its mean");
  if (fits) fit.validate();
}

NormalizedMoments normalized_moments(const std::vector<double>& x) {
  NormalizedMoments m;
  if (x.empty()) return m;
  const double n = static_cast<double>(x.size());
  double s = 0.0;
  for (double v : x) s += v;
  m.mean = s / n;
  if (!(m.mean != 0.0)) return m;
  // Two passes (mean, then central moments of x/<x>) for accuracy; fixed order, so the same
  // input gives the same bits.
  double m2 = 0.0, m3 = 0.0, m4 = 0.0;
  for (double v : x) {
    const double d = v / m.mean - 1.0;
    const double d2 = d * d;
    m2 += d2;
    m3 += d2 * d;
    m4 += d2 * d2;
  }
  m2 /= n, m3 /= n, m4 /= n;
  m.sigma = std::sqrt(m2);
  if (m.sigma <= kConstantRelative) {
    m.sigma = 0.0;  // identical forces: no spread, and no shape to speak of
    return m;
  }
  m.skewness = m3 / (m2 * m.sigma);
  m.excess_kurtosis = m4 / (m2 * m2) - 3.0;
  return m;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n < 2 || b.size() != n) return core::kNaN;
  double ma = 0.0, mb = 0.0, amax = 0.0, bmax = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    ma += a[k], mb += b[k];
    amax = std::max(amax, std::abs(a[k]));
    bmax = std::max(bmax, std::abs(b[k]));
  }
  ma /= static_cast<double>(n), mb /= static_cast<double>(n);
  double saa = 0.0, sbb = 0.0, sab = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double da = a[k] - ma, db = b[k] - mb;
    saa += da * da, sbb += db * db, sab += da * db;
  }
  const double sa = std::sqrt(saa / static_cast<double>(n));
  const double sb = std::sqrt(sbb / static_cast<double>(n));
  if (sa <= kConstantRelative * amax || sb <= kConstantRelative * bmax || sa == 0.0 || sb == 0.0)
    return core::kNaN;
  return std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
}

std::int64_t count_triangles(std::size_t n, const std::vector<std::int32_t>& i,
                             const std::vector<std::int32_t>& j) {
  // Orient each edge from its lower to its higher vertex: out-neighbours N+(u) > u, sorted.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t k = 0; k < i.size(); ++k)
    ++start[static_cast<std::size_t>(std::min(i[k], j[k])) + 1];
  for (std::size_t u = 0; u < n; ++u) start[u + 1] += start[u];
  std::vector<std::int32_t> adj(i.size());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < i.size(); ++k)
      adj[fill[static_cast<std::size_t>(std::min(i[k], j[k]))]++] = std::max(i[k], j[k]);
  }
  // Sort each list and drop duplicate edges (compacting in place).
  std::vector<std::size_t> end(n);
  for (std::size_t u = 0; u < n; ++u) {
    auto b = adj.begin() + static_cast<std::ptrdiff_t>(start[u]);
    auto e = adj.begin() + static_cast<std::ptrdiff_t>(start[u + 1]);
    std::sort(b, e);
    end[u] = static_cast<std::size_t>(std::unique(b, e) - adj.begin());
  }
  // Triangle u < v < w: w lies in N+(u) and in N+(v) (which holds only vertices > v), so each
  // is found exactly once, at its edge (u, v), by a merge of two sorted lists.
  std::int64_t count = 0;
  for (std::size_t u = 0; u < n; ++u) {
    for (std::size_t q = start[u]; q < end[u]; ++q) {
      const auto v = static_cast<std::size_t>(adj[q]);
      std::size_t a = q + 1, b = start[v];
      const std::size_t ae = end[u], be = end[v];
      while (a < ae && b < be) {
        if (adj[a] < adj[b]) ++a;
        else if (adj[b] < adj[a]) ++b;
        else ++count, ++a, ++b;
      }
    }
  }
  return count;
}

namespace {
// The histograms and scatter data of the force sample (f~n, |ft|, eta of all / weak / strong
// contacts); returns f~t (empty when <|ft|> = 0), which the fits use too.
std::vector<double> fill_histograms(AnalysisReport& r, const AnalysisOptions& opt, const std::vector<double>& fnn,
                                    const std::vector<double>& ft, const std::vector<double>& eta,
                                    const std::vector<double>& eta_w, const std::vector<double>& eta_s) {
  std::vector<double> ftn;  // f~t, filled when <|ft|> > 0
  const std::size_t ns = fnn.size();
  if (ns > 0) {
    const double fmax = *std::max_element(fnn.begin(), fnn.end());  // >= 1: the mean is 1
    r.hist_fn_lin = make_histogram(fnn, 0.0, fmax, opt.lin_bins, false);
    r.hist_fn_log = make_histogram(fnn, opt.log_min, fmax, opt.log_bins, true);
    if (r.mean_ft > 0.0) {
      ftn.resize(ns);
      for (std::size_t q = 0; q < ns; ++q) ftn[q] = ft[q] / r.mean_ft;
      const double tmax = *std::max_element(ftn.begin(), ftn.end());
      r.hist_ft_lin = make_histogram(ftn, 0.0, tmax, opt.lin_bins, false);
      r.hist_ft_log = make_histogram(ftn, opt.log_min, tmax, opt.log_bins, true);
    }
    if (r.frictional) {
      // Rounding at the Coulomb limit counts in the last bin; real violations as overflow.
      const auto clipped = [](std::vector<double> v) {
        for (double& e : v)
          if (e > 1.0 && e <= 1.0 + kEtaSlack) e = 1.0;
        return v;
      };
      r.hist_eta_lin = make_histogram(clipped(eta), 0.0, 1.0, opt.eta_bins, false);
      r.hist_eta_weak = make_histogram(clipped(eta_w), 0.0, 1.0, opt.eta_bins, false);
      r.hist_eta_strong = make_histogram(clipped(eta_s), 0.0, 1.0, opt.eta_bins, false);
      if (opt.scatter) {
        r.scatter_fn_normalized = fnn;
        r.scatter_eta = eta;
      }
    } else if (opt.scatter) {
      r.scatter_fn_normalized = fnn;
    }
  }
  return ftn;
}
}  // namespace

AnalysisReport analyze(const core::Packing& p, const AnalysisOptions& opt, const NetworkOptions& network) {
  return analyze(build_force_network(p, network), opt);
}

AnalysisReport analyze(const ForceNetwork& net, const AnalysisOptions& opt) {
  opt.validate();
  require_friction(net, "analysis");
  const auto t_start = Clock::now();
  const core::Packing& p = net.p();
  AnalysisReport r;

  // ---- what is used: the network's ----
  const double mu = net.friction;
  r.friction = mu;
  r.friction_source = net.friction_source;
  r.frictional = net.frictional;
  r.rattler_rule = net.rattler_rule;
  r.rattler_min_contacts = net.rattler_options.min_contacts;
  r.mobilized_threshold = net.mobilized_threshold;

  // ---- graph ----
  const auto t_graph = Clock::now();
  const std::size_t n = p.size();
  const RattlerReport& rat = net.rattlers;
  r.n_particles = net.n_particles;
  r.n_rattlers = net.n_rattlers;
  r.n_nonrattlers = net.n_nonrattlers;
  r.rattler_cascade_rounds = rat.cascade_rounds;
  r.n_contacts = net.n_contacts;
  const double n_prime = static_cast<double>(r.n_nonrattlers);
  r.z = net.z;
  {
    std::vector<std::int32_t> ei, ej;
    ei.reserve(static_cast<std::size_t>(r.n_contacts));
    ej.reserve(static_cast<std::size_t>(r.n_contacts));
    for (std::size_t k : net.contacts) ei.push_back(p.contacts[k].i), ej.push_back(p.contacts[k].j);
    r.triangles = count_triangles(n, ei, ej);
  }
  r.packing_fraction = p.packing_fraction();
  if (!p.contacts.empty()) {
    double worst = 0.0;
    for (const auto& c : p.contacts) {
      const core::Vec2 d = p.box.minimum_image(p.x[static_cast<std::size_t>(c.j)] - p.x[static_cast<std::size_t>(c.i)],
                                               p.y[static_cast<std::size_t>(c.j)] - p.y[static_cast<std::size_t>(c.i)]);
      const double xi = p.radius[static_cast<std::size_t>(c.i)] + p.radius[static_cast<std::size_t>(c.j)] -
                        std::hypot(d.x, d.y);
      worst = std::max(worst, std::abs(xi - c.overlap));
    }
    r.max_overlap_mismatch = worst;
  }
  r.stress = stress_fabric(net);
  r.graph_s = seconds_since(t_graph);

  // ---- force statistics over the force sample (fn > 0) ----
  const auto t_stats = Clock::now();
  std::vector<std::size_t> sample;
  sample.reserve(p.contacts.size());
  for (std::size_t k = 0; k < p.contacts.size(); ++k)
    if (p.contacts[k].fn > 0.0) sample.push_back(k);
  const std::size_t ns = sample.size();
  r.n_force_contacts = static_cast<std::int64_t>(ns);
  if (n > 0) r.z_all = 2.0 * static_cast<double>(ns) / static_cast<double>(n);
  std::vector<double> fn(ns), ft(ns), eta;
  double overlap_sum = 0.0;
  for (std::size_t q = 0; q < ns; ++q) {
    const auto& c = p.contacts[sample[q]];
    fn[q] = c.fn, ft[q] = std::abs(c.ft), overlap_sum += c.overlap;
  }
  if (ns > 0) r.mean_overlap = overlap_sum / static_cast<double>(ns);
  const NormalizedMoments mn = normalized_moments(fn), mt = normalized_moments(ft);
  r.mean_fn = mn.mean, r.fn_sigma = mn.sigma, r.fn_skewness = mn.skewness,
  r.fn_excess_kurtosis = mn.excess_kurtosis;
  r.mean_ft = mt.mean, r.ft_sigma = mt.sigma, r.ft_skewness = mt.skewness,
  r.ft_excess_kurtosis = mt.excess_kurtosis;

  // Mobilization eta = |ft| / (mu fn), defined only with friction.
  if (r.frictional) {
    eta.resize(ns);
    double s = 0.0;
    std::int64_t above = 0;
    for (std::size_t q = 0; q < ns; ++q) {
      eta[q] = mobilization(fn[q], ft[q], mu);
      s += eta[q];
      if (eta[q] > 1.0 + kEtaSlack) ++above;
    }
    r.n_eta_above_one = above;
    if (ns > 0) r.mean_eta = s / static_cast<double>(ns);
  }
  r.n_mobilized = net.n_mobilized;  // -1 when frictionless
  r.z_iso = net.z_iso;
  r.delta_z = net.delta_z;

  // Weak (f~n <= 1) and strong (f~n > 1) subnetworks.
  std::vector<double> fnn(ns);
  for (std::size_t q = 0; q < ns; ++q) fnn[q] = fn[q] / r.mean_fn;
  std::vector<double> fn_w, fn_s, eta_w, eta_s;
  std::int64_t weak_active = 0, strong_active = 0, mob_w = 0, mob_s = 0;
  for (std::size_t q = 0; q < ns; ++q) {
    const bool weak = fnn[q] <= 1.0;
    (weak ? fn_w : fn_s).push_back(fn[q]);
    if (rat.contact_active[sample[q]]) ++(weak ? weak_active : strong_active);
    if (r.frictional) {
      (weak ? eta_w : eta_s).push_back(eta[q]);
      if (net.mobilized[sample[q]]) ++(weak ? mob_w : mob_s);
    }
  }
  r.n_weak = static_cast<std::int64_t>(fn_w.size());
  r.n_strong = static_cast<std::int64_t>(fn_s.size());
  if (r.n_nonrattlers > 0) {
    r.z_weak = 2.0 * static_cast<double>(weak_active) / n_prime;
    r.z_strong = 2.0 * static_cast<double>(strong_active) / n_prime;
  }
  if (r.frictional) {
    if (r.n_weak > 0) r.rf_weak = static_cast<double>(mob_w) / static_cast<double>(r.n_weak);
    if (r.n_strong > 0) r.rf_strong = static_cast<double>(mob_s) / static_cast<double>(r.n_strong);
    r.pearson_weak = pearson(fn_w, eta_w);
    r.pearson_strong = pearson(fn_s, eta_s);
  }
  r.stats_s = seconds_since(t_stats);

  // ---- histograms ----
  const auto t_hist = Clock::now();
  const std::vector<double> ftn = fill_histograms(r, opt, fnn, ft, eta, eta_w, eta_s);
  r.hist_s = seconds_since(t_hist);

  // ---- fits of P(f~n) and P(f~t) ----
  if (opt.fits) {
    const auto t_fit = Clock::now();
    r.fit_fn = fit_normal_forces(fnn, opt.fit);
    r.fit_ft = fit_tangential_forces(ftn, opt.fit);
    r.fitted = true;
    r.fit_variance = opt.fit.variance;
    r.fit_s = seconds_since(t_fit);
  }
  r.total_s = seconds_since(t_start);
  return r;
}

}  // namespace jamkit::network
