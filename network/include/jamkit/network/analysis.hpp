// jamkit::network::analyze — the contact-network observables of one packing (definitions
// as implemented: docs/analysis.md).
//
// Hides: the contact graph (CSR adjacency over non-rattlers), rattler removal, triangle
// counting, the moments, the histograms. The input is a plain core::Packing, whichever engine
// made it; nothing here reads files.
//
//   const network::ForceNetwork net = network::build_force_network(packing, {});  // mu: p.friction
//   network::AnalysisOptions opt;              // docs/analysis.md defaults
//   opt.validate();                            // throws core::InputError naming the field
//   network::AnalysisReport r = network::analyze(net, opt);
//   if (!std::isnan(r.fn_skewness)) use(r.z, r.delta_z, r.hist_fn_lin.density());
//
// Undefined values (moments of identical forces, mobilization when mu = 0, z without
// non-rattlers) are NaN; counts that are not applicable are -1. Writers turn both into null.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/fits.hpp"
#include "jamkit/network/force_network.hpp"
#include "jamkit/network/histogram.hpp"
#include "jamkit/network/rattlers.hpp"
#include "jamkit/network/stress.hpp"

namespace jamkit::network {

// What the analysis computes from a network; the network itself (mu, rattler rule, mobilization
// threshold) is defined by NetworkOptions (force_network.hpp).
struct AnalysisOptions {
  // Histograms. Linear bins of f~n and f~t span [0, largest value]; logarithmic bins span
  // [log_min, largest value] (values below log_min are counted as underflow). eta: [0, 1].
  int lin_bins = 50;         // more bins: finer P(f), larger Poisson errors per bin
  int log_bins = 40;
  double log_min = 1e-4;     // lowest log edge of f~n and f~t
  int eta_bins = 50;
  // Keep the per-contact (f~n, eta) scatter data (one double pair per contact).
  bool scatter = true;
  // Fit P(f~n) and P(f~t) (docs/fits.md). Costs ~0.02 s per state plus the bootstrap
  // (fit.bootstrap_resamples, ~0.5 ms per resample at 28,000 contacts).
  bool fits = true;
  FitOptions fit;

  // Throws core::InputError (file "analysis options", the field, its value, the rule).
  void validate() const;
};

struct AnalysisReport {
  // What was used.
  double friction = core::kNaN;               // mu
  std::string friction_source;                // where mu came from (ForceNetwork::friction_source)
  bool frictional = false;                    // mu > 0
  std::string rattler_rule;                   // RattlerOptions::rule()
  int rattler_min_contacts = -1;
  double mobilized_threshold = core::kNaN;

  // Graph.
  std::int64_t n_particles = -1;              // N
  std::int64_t n_rattlers = -1;
  std::int64_t n_nonrattlers = -1;            // N'
  int rattler_cascade_rounds = -1;
  std::int64_t n_contacts = -1;               // Nc: fn > 0 between non-rattlers
  std::int64_t n_force_contacts = -1;         // all contacts with fn > 0 (the force sample)
  double z = core::kNaN;                      // 2 Nc / N' (NaN when N' = 0)
  double z_all = core::kNaN;                  // 2 (force sample) / N, rattlers included
  std::int64_t n_mobilized = -1;              // N_m among the Nc (-1: frictionless)
  double z_iso = core::kNaN;                  // 3 + N_m / N' frictional, 4 frictionless
  double delta_z = core::kNaN;                // z - z_iso
  std::int64_t triangles = -1;                // 3-cycles among the Nc contacts
  std::int64_t n_weak = -1, n_strong = -1;    // force sample with f~n <= 1, > 1
  double z_weak = core::kNaN;                 // 2 (weak among Nc) / N'; z_weak + z_strong = z
  double z_strong = core::kNaN;

  // Geometry.
  double mean_overlap = core::kNaN;           // <xi_n> over the force sample  [rbar]
  double packing_fraction = core::kNaN;
  double max_overlap_mismatch = core::kNaN;   // max |xi stored - (r_i + r_j - |d_ij|)|, min. image

  // Stress tensor, pressure, fabric (stress.hpp; docs/analysis.md, "Stress and fabric").
  StressFabric stress;

  // Forces (population moments over the force sample; f~n = fn/<fn>, f~t = |ft|/<|ft|>).
  double mean_fn = core::kNaN;                // <fn>    [kn rbar]
  double mean_ft = core::kNaN;                // <|ft|>  [kn rbar]
  double fn_sigma = core::kNaN, fn_skewness = core::kNaN, fn_excess_kurtosis = core::kNaN;
  double ft_sigma = core::kNaN, ft_skewness = core::kNaN, ft_excess_kurtosis = core::kNaN;
  double mean_eta = core::kNaN;               // <eta> (NaN when frictionless)
  std::int64_t n_eta_above_one = -1;          // eta > 1 + 1e-6: a Coulomb violation in the input
  double rf_weak = core::kNaN, rf_strong = core::kNaN;
  double pearson_weak = core::kNaN, pearson_strong = core::kNaN;

  // Distributions (empty when undefined: f~t when <|ft|> = 0, eta when frictionless).
  Histogram hist_fn_lin, hist_fn_log, hist_ft_lin, hist_ft_log;
  Histogram hist_eta_lin, hist_eta_weak, hist_eta_strong;
  std::vector<double> scatter_fn_normalized, scatter_eta;  // one entry per force-sample contact

  // Fits of P(f~n) and P(f~t) (when AnalysisOptions::fits); fit_ft.applicable is false
  // without tangential forces.
  bool fitted = false;
  BinVariance fit_variance = BinVariance::mighell;  // the weights the fits used
  FnFitReport fit_fn;
  FtFitReport fit_ft;

  // Seconds per phase.
  double graph_s = core::kNaN, stats_s = core::kNaN, hist_s = core::kNaN, fit_s = core::kNaN,
         total_s = core::kNaN;
};

// The analysis of a network (its mu, rattlers, Nc, z, z_iso, N_m are the network's). Throws
// core::InputError when its mu is unknown or `opt` is invalid.
AnalysisReport analyze(const ForceNetwork& net, const AnalysisOptions& opt);
// The same on the network of `p` under `network` (build_force_network).
AnalysisReport analyze(const core::Packing& p, const AnalysisOptions& opt, const NetworkOptions& network = {});

// Population moments of a sample normalised by its mean: sigma, skewness gamma1 = m3/m2^1.5,
// excess kurtosis gamma2 = m4/m2^2 - 3 of x_k / <x>. sigma = 0 and the shape moments NaN when
// the sample is constant to rounding; all NaN when empty or <x> = 0.
struct NormalizedMoments {
  double mean = core::kNaN;  // <x> of the raw sample
  double sigma = core::kNaN;
  double skewness = core::kNaN;
  double excess_kurtosis = core::kNaN;
};
NormalizedMoments normalized_moments(const std::vector<double>& x);

// Pearson correlation of two equal-length samples; NaN for fewer than 2 or zero variance.
double pearson(const std::vector<double>& a, const std::vector<double>& b);

// Number of 3-cycles of the undirected graph with edges (i[k], j[k]) on n vertices
// (duplicate edges are counted once; no self-loops). O(sum over edges of degree): sorted adjacency
// of the edges oriented low -> high, each triangle u < v < w counted once at its edge (u, v).
std::int64_t count_triangles(std::size_t n, const std::vector<std::int32_t>& i,
                             const std::vector<std::int32_t>& j);

}  // namespace jamkit::network
