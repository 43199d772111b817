// jamkit::network distribution fits: P(f~n) and P(f~t) of docs/fits.md, paper Eqs. (1), (2).
//
//   P(f~n) = (1/N) f~n^nu exp(-|(f~n - b)/w|^delta)     five parameters nu, b, w, delta, N
//   P(f~t) = (1/N) exp(-(f~t/w - b)^2)                   b free; w(b), N(b) from int P = 1 and
//                                                         int f P = 1 (derivation: docs/fits.md)
//
// Input: the normalized forces f~n = fn/<fn> over contacts with fn > 0, and f~t = |ft|/<|ft|>
// (empty when frictionless). The histogram is built here (bins an option), the density is fitted
// by weighted nonlinear least squares (solvers::solve_least_squares) with weights 1/variance of
// each bin's density, the fits with delta fixed to 1 and 2 are done for model comparison, and a
// seeded bootstrap over contacts gives uncertainties that do not rest on the binning.
//
//   network::FitOptions opt;                       // 0 bins: automatic; 100 resamples
//   auto fn = network::fit_normal_forces(fn_normalized, opt);
//   auto ft = network::fit_tangential_forces(ft_normalized, opt);   // ft.applicable == false if empty
//   if (fn.free.converged) use(fn.free.value.delta, fn.free.error.delta, fn.preferred);
//
// Numerical outcomes (not converged, too few data, identical forces) are report fields, never
// exceptions; undefined numbers are NaN (JSON null). Details in docs/fits.md.
#pragma once

#include "jamkit/core/packing.hpp"  // core::kNaN
#include "jamkit/network/histogram.hpp"

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace jamkit::network {


// How bins without counts enter the weighted fit (their Poisson variance is 0).
enum class EmptyBins {
  one_count,  // kept, with the variance of one count: the fit is told "about 0, give or take 1"
  drop,       // left out of the fit (biases the tail upwards: the absence of data is ignored)
};

// Which variance of a bin's count the weights use (both are estimates of the Poisson variance).
enum class BinVariance {
  observed,  // var = n_i (the paper's "reciprocal variance"); biases delta up when many bins
             // hold few counts (Neyman's chi2), see docs/benchmarks.md
  mighell,   // Mighell (1999, ApJ 518, 380): data n_i + min(n_i, 1), var = n_i + 1; nearly
             // unbiased for low counts, and empty bins need no special rule
};

// "observed" or "mighell": the name of the CLI's --fit-weights and of the JSON key fit_weights.
inline const char* to_string(BinVariance v) { return v == BinVariance::observed ? "observed" : "mighell"; }

struct FitOptions {
  int bins = 0;             // histogram bins on [0, range_max]; 0: automatic n^(1/3) in [8, 100]
  double range_max = 0.0;   // upper histogram edge; 0: the largest sample. Larger: empty tail bins
  EmptyBins empty_bins = EmptyBins::one_count;  // observed variance only (mighell keeps them)
  BinVariance variance = BinVariance::mighell;  // unbiased at any bin count (docs/benchmarks.md)
  int max_iterations = 200; // per trust-region solve; the multi-start runs up to ~20 solves
  int bootstrap_resamples = 100;  // resamples over contacts; 0: no bootstrap. Cost ~ linear
  std::uint64_t seed = 1;   // bootstrap generator (splitmix64)
  bool special_cases = true;  // also fit delta = 1 and delta = 2 (model comparison)
  void validate() const;      // throws core::InputError naming the field (file "fit options")
};

// Parameters of P(f~n); also used for their standard errors.
struct FnParameters {
  double nu = core::kNaN;
  double b = core::kNaN;
  double w = core::kNaN;
  double delta = core::kNaN;
  double N = core::kNaN;
};

// Evaluates the fitted form at f >= 0 (0 outside the support of f^nu at f = 0 when nu > 0).
double fn_density(const FnParameters& p, double f);

// The unit-normalisation/unit-mean constraints of P(f~t) (docs/fits.md):
//   N = (w sqrt(pi)/2) erfc(-b),   w = erfc(-b) / (b erfc(-b) + exp(-b^2)/sqrt(pi)).
struct FtShape {
  double w = core::kNaN;
  double N = core::kNaN;
};
FtShape ft_constraints(double b);
double ft_density(double b, double f);

// Bounds of the fit (documented in docs/fits.md); b of P(f~t) in [kFtBMin, kFtBMax].
inline constexpr double kFtBMin = -6.0;
inline constexpr double kFtBMax = 10.0;

// The histogram of samples on [0, upper] with `bins` equal bins (samples > upper are overflow),
// as make_histogram: what a fit is fitted to.
Histogram density_histogram(std::span<const double> samples, int bins, double upper);

// One weighted least-squares fit of P(f~n) (free delta or delta fixed).
struct FnFit {
  FnParameters value;
  FnParameters error;       // standard errors sqrt(diag C) * sqrt(max(1, chi2_red)); NaN if
                            // undetermined, fixed, or the parameter ended on a bound
  bool delta_fixed = false;
  double chi2 = core::kNaN;
  double chi2_red = core::kNaN;
  long dof = -1;
  double aic = core::kNaN;     // chi2 + 2 k (k free parameters)
  double delta_chi2 = core::kNaN;  // special cases: chi2 - chi2(free fit); > 0: free fit better
  double delta_aic = core::kNaN;   // special cases: aic - aic(free fit); > 0: free fit preferred
  double norm_error = core::kNaN;  // |int_0^inf P - 1|   (tanh-sinh quadrature of the fitted P)
  double mean_error = core::kNaN;  // |int_0^inf f P - 1|
  bool converged = false;
  std::string termination = "not_run";  // solver termination, or insufficient_data / invalid_samples
  int iterations = -1;      // of the chosen start
  int starts = -1;          // starting points tried
  int covariance_rank = -1;
  std::vector<std::string> at_bound;  // names of parameters that ended on a bound
};

struct Bootstrap {
  int resamples = 0;        // asked for
  int converged = -1;       // resamples whose fit converged (the statistics use only those)
  FnParameters error;       // standard deviation over converged resamples (P(f~n))
  double b_error = core::kNaN; // standard deviation of b (P(f~t))
  double seconds = -1.0;
};

struct FnFitReport {
  FnFit free;               // delta free
  FnFit exponential;        // delta = 1
  FnFit gaussian;           // delta = 2
  std::string preferred = "none";  // lowest AIC among the converged: "free", "exponential", "gaussian"
  Histogram histogram;      // what was fitted
  int bins_used = -1;
  Bootstrap bootstrap;
  double fit_seconds = -1.0;  // the three fits incl. multi-start
};

FnFitReport fit_normal_forces(std::span<const double> fn_normalized, const FitOptions& options);

struct FtFitReport {
  bool applicable = false;  // false: no tangential forces (frictionless, or all |ft| = 0)
  double b = core::kNaN;
  double w = core::kNaN;       // from the constraints at b
  double N = core::kNaN;
  double b_error = core::kNaN; // sqrt(C_bb) * sqrt(max(1, chi2_red))
  double chi2 = core::kNaN;
  double chi2_red = core::kNaN;
  long dof = -1;
  bool converged = false;
  std::string termination = "not_run";
  int iterations = -1;
  Histogram histogram;
  int bins_used = -1;
  Bootstrap bootstrap;
  double fit_seconds = -1.0;
};

FtFitReport fit_tangential_forces(std::span<const double> ft_normalized, const FitOptions& options);

}  // namespace jamkit::network
