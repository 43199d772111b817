// Distribution fits of docs/fits.md; the model, weights, bounds and starting values are
// explained in docs/fits.md.
#include "jamkit/network/fits.hpp"
#include "jamkit/core/random.hpp"
#include "jamkit/core/timer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>

#include "jamkit/core/error.hpp"
#include "jamkit/network/analysis.hpp"
#include "jamkit/solvers/least_squares.hpp"

namespace jamkit::network {

namespace {

using core::Clock;
using core::seconds_since;

// The bootstrap draws indices with core::SplitMix64's unbiased bounded draw (Lemire), so the
// resamples are the same bytes everywhere.
using core::SplitMix64;

// 3-point Gauss-Legendre on [-1, 1]: the model is compared with the bin AVERAGE of the density,
// so the curvature of P inside a bin does not bias b and w (exact for cubics), and the nodes
// avoid f = 0, where f^nu is singular for nu < 0.
constexpr std::array<double, 3> kGLx = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr std::array<double, 3> kGLw = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};

// Tanh-sinh (double-exponential) quadrature on [a, c] (Takahasi & Mori 1974): converges
// exponentially also for integrable endpoint singularities (f^nu with nu > -1) and for the kink
// of |f - b|^delta when b is an endpoint. Distances to the endpoints are computed directly, not
// as x - a, so points next to a singular endpoint keep full precision.
template <class F>
double tanh_sinh(F&& f, double a, double c) {
  if (!(c > a)) return 0.0;
  const double half = 0.5 * (c - a);
  constexpr double pi2 = 0.5 * std::numbers::pi;
  constexpr double tmax = 6.0;
  auto level_sum = [&](double h, bool odd_only) {
    double s = 0.0;
    for (int k = odd_only ? 1 : 0; k * h <= tmax; k += odd_only ? 2 : 1) {
      const double t = k * h;
      const double u = pi2 * std::sinh(t);
      const double e = std::exp(-2.0 * u);  // 1 / (1 + e^{2u}) = e / (1 + e)
      const double d = (c - a) * e / (1.0 + e);  // distance of the node to the nearer endpoint
      const double ch = std::cosh(u);
      const double wt = half * pi2 * std::cosh(t) / (ch * ch);
      if (!(d > 0.0) || !(wt > 0.0)) break;
      const double fl = f(a + d), fr = (k == 0) ? 0.0 : f(c - d);
      const double term = wt * (fl + fr);
      if (std::isfinite(term)) s += term;
    }
    return s;
  };
  double h = 1.0;
  double sum = level_sum(h, false);
  double est = h * sum;
  for (int level = 1; level <= 10; ++level) {
    h *= 0.5;
    sum += level_sum(h, true);
    const double next = h * sum;
    if (std::abs(next - est) <= 1e-14 * std::abs(next) + 1e-300) return next;
    est = next;
  }
  return est;
}

// log of the unnormalised fn form g(f) = f^nu exp(-|(f - b)/w|^delta).
double log_g(double nu, double b, double w, double delta, double f) {
  if (f <= 0.0) return nu > 0.0 ? -INFINITY : (nu == 0.0 ? -std::pow(std::abs(b / w), delta) : INFINITY);
  return nu * std::log(f) - std::pow(std::abs((f - b) / w), delta);
}

// Upper limit beyond which the fn form is below e^-50 of its maximum (a grid estimate).
double fn_upper_limit(double nu, double b, double w, double delta) {
  double upper = std::max(b, 0.0) + w * std::pow(50.0, 1.0 / delta) + 1e-12;
  for (int it = 0; it < 60; ++it) {
    double peak = -INFINITY;
    for (int i = 1; i <= 400; ++i) peak = std::max(peak, log_g(nu, b, w, delta, upper * i / 400.0));
    if (log_g(nu, b, w, delta, upper) <= peak - 50.0) return upper;
    upper *= 2.0;
  }
  return upper;
}

// int_0^inf f^k g(f) df for k = 0, 1 (split at b, where |f - b|^delta has its kink).
double fn_moment_unnormalised(double nu, double b, double w, double delta, int k) {
  const double upper = fn_upper_limit(nu, b, w, delta);
  auto integrand = [&](double f) { return (k == 1 ? f : 1.0) * std::exp(log_g(nu, b, w, delta, f)); };
  if (b > 0.0 && b < upper) return tanh_sinh(integrand, 0.0, b) + tanh_sinh(integrand, b, upper);
  return tanh_sinh(integrand, 0.0, upper);
}

int automatic_bins(std::size_t n) {
  // Half the Rice rule: at the paper's ~28,000 contacts more bins only add bias (docs/benchmarks.md).
  return std::clamp(static_cast<int>(std::ceil(std::cbrt(static_cast<double>(n)))), 8, 100);
}

// The bins that enter a fit, their density, and weights 1/variance (docs/fits.md, Weights).
struct FitData {
  std::vector<double> lo, width, density, weight;
  std::size_t nonempty = 0;
};

FitData fit_data(const Histogram& h, const FitOptions& o) {
  FitData d;
  const double n = static_cast<double>(h.n_samples);
  for (std::size_t i = 0; i + 1 < h.edges.size(); ++i) {
    const double width = h.edges[i + 1] - h.edges[i];
    const double c = h.counts[i];
    double data_counts = c, var_counts = c;
    if (o.variance == BinVariance::mighell) {
      data_counts = c + std::min(c, 1.0);
      var_counts = c + 1.0;
    } else {
      if (c == 0.0 && o.empty_bins == EmptyBins::drop) continue;
      var_counts = std::max(c, 1.0);  // Poisson variance; one count for an empty bin
    }
    const double sigma = std::sqrt(var_counts) / (n * width);
    d.lo.push_back(h.edges[i]);
    d.width.push_back(width);
    d.density.push_back(data_counts / (n * width));
    d.weight.push_back(1.0 / (sigma * sigma));
    if (c > 0.0) ++d.nonempty;
  }
  return d;
}

// ---------------------------------------------------------------------------------------------
// P(f~n)

constexpr int kNu = 0, kB = 1, kW = 2, kDelta = 3, kN = 4;
const std::array<const char*, 5> kFnNames = {"nu", "b", "w", "delta", "N"};

// Bounds (docs/fits.md): nu > -1 keeps P integrable at 0; b, w cover f~n in [0, ~10];
// delta from far slower than exponential to far faster than Gaussian; N > 0.
const std::array<solvers::ParameterBound, 5> kFnBounds = {{
    {-0.95, 30.0}, {-5.0, 5.0}, {1e-3, 50.0}, {0.25, 8.0}, {0.0, INFINITY}}};

FnParameters from_array(const std::array<double, 5>& a) { return {a[0], a[1], a[2], a[3], a[4]}; }

// A fit problem of the fn form; with fixed delta the parameter vector is (nu, b, w, N).
struct FnProblem {
  const FitData* data;
  std::optional<double> fixed_delta;
  std::size_t n_params() const { return fixed_delta ? 4 : 5; }
  std::array<double, 5> full(std::span<const double> p) const {
    if (!fixed_delta) return {p[0], p[1], p[2], p[3], p[4]};
    return {p[0], p[1], p[2], *fixed_delta, p[3]};
  }
  // P and dP/d(nu, b, w, delta, N) at f (docs/fits.md gives the derivatives).
  static void eval(const std::array<double, 5>& q, double f, double& P, std::array<double, 5>* dP) {
    const double z = (f - q[kB]) / q[kW];
    const double az = std::abs(z);
    const double azd = std::pow(az, q[kDelta]);
    P = std::exp(q[kNu] * std::log(f) - azd - std::log(q[kN]));
    if (dP == nullptr) return;
    (*dP)[kNu] = P * std::log(f);
    (*dP)[kB] = az > 0.0 ? P * q[kDelta] * (azd / az) * (z > 0 ? 1.0 : -1.0) / q[kW] : 0.0;
    (*dP)[kW] = P * q[kDelta] * azd / q[kW];
    (*dP)[kDelta] = az > 0.0 ? -P * azd * std::log(az) : 0.0;
    (*dP)[kN] = -P / q[kN];
  }
  bool residuals(std::span<const double> p, std::span<double> r) const {
    const auto q = full(p);
    for (std::size_t i = 0; i < r.size(); ++i) {
      double avg = 0.0;
      for (int k = 0; k < 3; ++k) {
        double P;
        eval(q, data->lo[i] + 0.5 * data->width[i] * (1.0 + kGLx[k]), P, nullptr);
        avg += kGLw[k] * P;
      }
      r[i] = avg - data->density[i];
    }
    return true;
  }
  bool jacobian(std::span<const double> p, std::span<double> J) const {
    const auto q = full(p);
    const std::size_t np = n_params();
    for (std::size_t i = 0; i < data->lo.size(); ++i) {
      std::array<double, 5> acc{};
      for (int k = 0; k < 3; ++k) {
        double P;
        std::array<double, 5> dP;
        eval(q, data->lo[i] + 0.5 * data->width[i] * (1.0 + kGLx[k]), P, &dP);
        for (int j = 0; j < 5; ++j) acc[j] += kGLw[k] * dP[j];
      }
      if (fixed_delta) {
        J[i * np + 0] = acc[kNu];
        J[i * np + 1] = acc[kB];
        J[i * np + 2] = acc[kW];
        J[i * np + 3] = acc[kN];
      } else {
        for (std::size_t j = 0; j < 5; ++j) J[i * np + j] = acc[j];
      }
    }
    return true;
  }
};

struct Solve {
  solvers::LeastSquaresReport rep;
  std::array<double, 5> value{};
};

Solve solve_fn(const FitData& data, std::optional<double> fixed_delta, const std::array<double, 5>& start,
               int max_iterations) {
  FnProblem fp{&data, fixed_delta};
  solvers::LeastSquaresProblem prob;
  prob.n_residuals = data.lo.size();
  prob.n_parameters = fp.n_params();
  prob.residuals = [&fp](std::span<const double> p, std::span<double> r) { return fp.residuals(p, r); };
  prob.jacobian = [&fp](std::span<const double> p, std::span<double> J) { return fp.jacobian(p, J); };
  prob.weights = data.weight;
  std::vector<double> x0;
  for (int j = 0; j < 5; ++j) {
    if (fixed_delta && j == kDelta) continue;
    prob.bounds.push_back(kFnBounds[j]);
    x0.push_back(start[j]);
  }
  solvers::LeastSquaresOptions lso;
  lso.max_iterations = max_iterations;
  Solve s;
  s.rep = solvers::solve_least_squares(prob, x0, lso);
  s.value = fp.full(s.rep.parameters);
  return s;
}

bool better(const Solve& a, const Solve& b) {  // converged first, then lower chi2
  if (a.rep.converged != b.rep.converged) return a.rep.converged;
  const double ca = std::isfinite(a.rep.chi2) ? a.rep.chi2 : INFINITY;
  const double cb = std::isfinite(b.rep.chi2) ? b.rep.chi2 : INFINITY;
  return ca < cb;
}

// Starting values from the sample (docs/fits.md): b at the histogram mode, w from the standard
// deviation as for a generalized normal of exponent delta, N from the quadrature of the form.
std::array<double, 5> moment_start(const Histogram& h, double sigma, double nu, double delta) {
  const std::vector<double> density = h.density();
  std::size_t best = 0;
  double best_d = -1.0;
  for (std::size_t i = 0; i < density.size(); ++i) {
    const double lo = i > 0 ? density[i - 1] : density[i];
    const double hi = i + 1 < density.size() ? density[i + 1] : density[i];
    const double smooth = (lo + 2.0 * density[i] + hi) / 4.0;
    if (smooth > best_d) best_d = smooth, best = i;
  }
  const double mode = 0.5 * (h.edges[best] + h.edges[best + 1]);
  const double w = std::clamp(sigma * std::sqrt(std::tgamma(1.0 / delta) / std::tgamma(3.0 / delta)), 0.01, 10.0);
  const double b = std::clamp(mode, -4.0, 4.0);
  const double N = fn_moment_unnormalised(nu, b, w, delta, 0);
  return {nu, b, w, delta, std::isfinite(N) && N > 0.0 ? N : 1.0};
}

FnFit to_fit(const Solve& s, bool delta_fixed, int starts, long k_free) {
  FnFit f;
  f.delta_fixed = delta_fixed;
  f.value = from_array(s.value);
  f.chi2 = s.rep.chi2;
  f.chi2_red = s.rep.chi2_reduced;
  f.dof = s.rep.dof;
  f.aic = std::isfinite(f.chi2) ? f.chi2 + 2.0 * static_cast<double>(k_free) : core::kNaN;
  f.converged = s.rep.converged;
  f.termination = solvers::to_string(s.rep.termination);
  f.iterations = s.rep.iterations;
  f.starts = starts;
  f.covariance_rank = s.rep.covariance_rank;
  const double inflate = std::sqrt(std::max(1.0, std::isfinite(f.chi2_red) ? f.chi2_red : 1.0));
  std::array<double, 5> err;
  err.fill(core::kNaN);
  std::size_t jj = 0;
  for (int j = 0; j < 5; ++j) {
    if (delta_fixed && j == kDelta) continue;
    if (jj < s.rep.standard_errors.size()) err[j] = s.rep.standard_errors[jj] * inflate;
    if (jj < s.rep.at_bound.size() && s.rep.at_bound[jj]) f.at_bound.emplace_back(kFnNames[j]);
    ++jj;
  }
  f.error = from_array(err);
  if (std::isfinite(f.chi2)) {
    const auto& v = s.value;
    const double m0 = fn_moment_unnormalised(v[kNu], v[kB], v[kW], v[kDelta], 0) / v[kN];
    const double m1 = fn_moment_unnormalised(v[kNu], v[kB], v[kW], v[kDelta], 1) / v[kN];
    f.norm_error = std::abs(m0 - 1.0);
    f.mean_error = std::abs(m1 - 1.0);
  }
  return f;
}

FnFit failed_fit(const std::string& why, bool delta_fixed) {
  FnFit f;
  f.delta_fixed = delta_fixed;
  f.termination = why;
  return f;
}

// Sample checks shared by both fits: "" if usable, else the termination to report.
std::string check_samples(std::span<const double> s, std::size_t min_samples) {
  for (double x : s)
    if (!std::isfinite(x) || x < 0.0) return "invalid_samples";
  if (s.size() < min_samples) return "insufficient_data";
  const auto [mn, mx] = std::minmax_element(s.begin(), s.end());
  if (!(*mx - *mn > 1e-12 * std::max(1.0, std::abs(*mx)))) return "identical_samples";
  return "";
}

double population_sigma(std::span<const double> s) {
  const double n = static_cast<double>(s.size());
  const double mean = std::accumulate(s.begin(), s.end(), 0.0) / n;
  double v = 0.0;
  for (double x : s) v += (x - mean) * (x - mean);
  return std::sqrt(v / n);
}

std::vector<double> resample(std::span<const double> s, SplitMix64& rng) {
  std::vector<double> r(s.size());
  for (auto& x : r) x = s[static_cast<std::size_t>(rng.bounded(s.size()))];
  const double mean = std::accumulate(r.begin(), r.end(), 0.0) / static_cast<double>(r.size());
  if (mean > 0.0)
    for (auto& x : r) x /= mean;  // the estimator renormalises to unit mean: so does each resample
  return r;
}

template <class Get>
double sample_std(const std::vector<std::array<double, 5>>& v, Get get) {
  if (v.size() < 2) return core::kNaN;
  double m = 0.0;
  for (const auto& a : v) m += get(a);
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (const auto& a : v) s += (get(a) - m) * (get(a) - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// ---------------------------------------------------------------------------------------------
// P(f~t)

double ft_log_density(double b, double f) {
  const FtShape s = ft_constraints(b);
  const double u = f / s.w - b;
  return -u * u - std::log(s.N);
}

struct FtProblem {
  const FitData* data;
  bool residuals(std::span<const double> p, std::span<double> r) const {
    const FtShape s = ft_constraints(p[0]);
    if (!(s.w > 0.0) || !(s.N > 0.0)) return false;
    for (std::size_t i = 0; i < r.size(); ++i) {
      double avg = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double u = (data->lo[i] + 0.5 * data->width[i] * (1.0 + kGLx[k])) / s.w - p[0];
        avg += kGLw[k] * std::exp(-u * u) / s.N;
      }
      r[i] = avg - data->density[i];
    }
    return true;
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------

void FitOptions::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& rule) {
    throw core::InputError("fit options", 0, field, core::format_value(v), rule);
  };
  if (bins != 0 && (bins < 3 || bins > 100000)) bad("fits.bins", bins, "must be 0 (automatic) or in [3, 100000]");
  if (!(range_max >= 0.0) || !std::isfinite(range_max)) bad("fits.range_max", range_max, "must be >= 0 (0: automatic)");
  if (max_iterations < 1) bad("fits.max_iterations", max_iterations, "must be >= 1");
  if (bootstrap_resamples < 0 || bootstrap_resamples > 1000000)
    bad("fits.bootstrap_resamples", bootstrap_resamples, "must be in [0, 1000000]");
}

double fn_density(const FnParameters& p, double f) {
  if (f < 0.0) return 0.0;
  return std::exp(log_g(p.nu, p.b, p.w, p.delta, f) - std::log(p.N));
}

// Derivation in docs/fits.md: with u = f/w - b, int_0^inf exp(-u^2) df = w (sqrt(pi)/2) erfc(-b)
// and int_0^inf f exp(-u^2) df = w^2 [exp(-b^2)/2 + b (sqrt(pi)/2) erfc(-b)].
FtShape ft_constraints(double b) {
  const double E = std::erfc(-b);
  const double w = E / (b * E + std::exp(-b * b) / std::sqrt(std::numbers::pi));
  return {w, 0.5 * w * std::sqrt(std::numbers::pi) * E};
}

double ft_density(double b, double f) { return f < 0.0 ? 0.0 : std::exp(ft_log_density(b, f)); }

Histogram density_histogram(std::span<const double> samples, int bins, double upper) {
  // The binning is the analysis's (make_histogram), so a fitted histogram and the one reported
  // next to it count alike.
  return make_histogram(std::vector<double>(samples.begin(), samples.end()), 0.0, upper, bins, false);
}

FnFitReport fit_normal_forces(std::span<const double> fn_normalized, const FitOptions& options) {
  options.validate();
  const auto t0 = Clock::now();
  FnFitReport rep;
  rep.bootstrap.resamples = options.bootstrap_resamples;
  auto give_up = [&](const std::string& why) {
    rep.free = failed_fit(why, false);
    rep.exponential = failed_fit(why, true);
    rep.gaussian = failed_fit(why, true);
    rep.fit_seconds = seconds_since(t0);
    return rep;
  };
  if (const auto why = check_samples(fn_normalized, 10); !why.empty()) return give_up(why);
  const int bins = options.bins > 0 ? options.bins : automatic_bins(fn_normalized.size());
  const double upper = options.range_max > 0.0
                           ? options.range_max
                           : *std::max_element(fn_normalized.begin(), fn_normalized.end()) * (1.0 + 1e-12);
  rep.bins_used = bins;
  rep.histogram = density_histogram(fn_normalized, bins, upper);
  const FitData data = fit_data(rep.histogram, options);
  if (data.nonempty < 6 || data.lo.size() < 6) return give_up("insufficient_data");
  const double sigma = population_sigma(fn_normalized);

  // Special cases first: their solutions are extra starts of the free fit, so the free fit is
  // never worse than a nested special case merely because of where it started.
  auto best_of = [&](std::optional<double> fixed, const std::vector<std::array<double, 5>>& starts) {
    Solve best;
    best.rep.chi2 = INFINITY;
    bool first = true;
    for (const auto& s : starts) {
      Solve cand = solve_fn(data, fixed, s, options.max_iterations);
      if (first || better(cand, best)) best = std::move(cand);
      first = false;
    }
    return best;
  };
  const std::array<double, 3> nus = {0.0, 1.0, 2.0};
  std::vector<std::array<double, 5>> extra_starts;
  if (options.special_cases) {
    for (double delta : {1.0, 2.0}) {
      std::vector<std::array<double, 5>> starts;
      for (double nu : nus) starts.push_back(moment_start(rep.histogram, sigma, nu, delta));
      Solve s = best_of(delta, starts);
      extra_starts.push_back(s.value);
      (delta == 1.0 ? rep.exponential : rep.gaussian) = to_fit(s, true, static_cast<int>(starts.size()), 4);
    }
  } else {
    rep.exponential = failed_fit("not_run", true);
    rep.gaussian = failed_fit("not_run", true);
  }
  std::vector<std::array<double, 5>> starts;
  for (double delta : {1.0, 1.5, 2.0, 3.0})
    for (double nu : nus) starts.push_back(moment_start(rep.histogram, sigma, nu, delta));
  for (const auto& s : extra_starts)
    if (std::all_of(s.begin(), s.end(), [](double x) { return std::isfinite(x); })) starts.push_back(s);
  const Solve free = best_of(std::nullopt, starts);
  rep.free = to_fit(free, false, static_cast<int>(starts.size()), 5);

  // Model comparison: AIC = chi2 + 2k (Gaussian errors of known variance); lowest wins.
  double best_aic = rep.free.converged ? rep.free.aic : INFINITY;
  if (rep.free.converged) rep.preferred = "free";
  for (auto* special : {&rep.exponential, &rep.gaussian}) {
    if (!special->converged || !std::isfinite(special->aic)) continue;
    if (std::isfinite(rep.free.chi2)) {
      special->delta_chi2 = special->chi2 - rep.free.chi2;
      special->delta_aic = special->aic - rep.free.aic;
    }
    if (special->aic < best_aic) {
      best_aic = special->aic;
      rep.preferred = (special == &rep.exponential) ? "exponential" : "gaussian";
    }
  }
  rep.fit_seconds = seconds_since(t0);

  // Bootstrap over contacts: same bin edges, one start (the full-data solution).
  if (options.bootstrap_resamples > 0 && rep.free.converged) {
    const auto tb = Clock::now();
    SplitMix64 rng{options.seed};
    std::vector<std::array<double, 5>> values;
    for (int r = 0; r < options.bootstrap_resamples; ++r) {
      const auto res = resample(fn_normalized, rng);
      const Histogram h = density_histogram(res, bins, upper);
      const FitData d = fit_data(h, options);
      if (d.lo.size() < 6) continue;
      const Solve s = solve_fn(d, std::nullopt, free.value, options.max_iterations);
      if (s.rep.converged) values.push_back(s.value);
    }
    rep.bootstrap.converged = static_cast<int>(values.size());
    rep.bootstrap.error.nu = sample_std(values, [](const auto& a) { return a[kNu]; });
    rep.bootstrap.error.b = sample_std(values, [](const auto& a) { return a[kB]; });
    rep.bootstrap.error.w = sample_std(values, [](const auto& a) { return a[kW]; });
    rep.bootstrap.error.delta = sample_std(values, [](const auto& a) { return a[kDelta]; });
    rep.bootstrap.error.N = sample_std(values, [](const auto& a) { return a[kN]; });
    rep.bootstrap.seconds = seconds_since(tb);
  }
  return rep;
}

namespace {

struct FtSolve {
  solvers::LeastSquaresReport rep;
};

FtSolve solve_ft(const FitData& data, double start, int max_iterations) {
  FtProblem fp{&data};
  solvers::LeastSquaresProblem prob;
  prob.n_residuals = data.lo.size();
  prob.n_parameters = 1;
  prob.residuals = [&fp](std::span<const double> p, std::span<double> r) { return fp.residuals(p, r); };
  // One parameter: GSL's finite-difference Jacobian costs one extra residual call per iteration.
  prob.weights = data.weight;
  prob.bounds = {{kFtBMin, kFtBMax}};
  solvers::LeastSquaresOptions lso;
  lso.max_iterations = max_iterations;
  const std::array<double, 1> x0 = {start};
  return {solvers::solve_least_squares(prob, x0, lso)};
}

double ft_chi2(const FitData& data, double b) {
  FtProblem fp{&data};
  std::vector<double> r(data.lo.size());
  const std::array<double, 1> p = {b};
  if (!fp.residuals(p, r)) return INFINITY;
  double s = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) s += data.weight[i] * r[i] * r[i];
  return s;
}

}  // namespace

FtFitReport fit_tangential_forces(std::span<const double> ft_normalized, const FitOptions& options) {
  options.validate();
  const auto t0 = Clock::now();
  FtFitReport rep;
  rep.bootstrap.resamples = options.bootstrap_resamples;
  const bool any_force = std::any_of(ft_normalized.begin(), ft_normalized.end(), [](double x) { return x != 0.0; });
  if (ft_normalized.empty() || !any_force) {
    rep.termination = "not_applicable";
    rep.fit_seconds = seconds_since(t0);
    return rep;
  }
  rep.applicable = true;
  auto give_up = [&](const std::string& why) {
    rep.termination = why;
    rep.fit_seconds = seconds_since(t0);
    return rep;
  };
  if (const auto why = check_samples(ft_normalized, 10); !why.empty()) return give_up(why);
  const int bins = options.bins > 0 ? options.bins : automatic_bins(ft_normalized.size());
  const double upper = options.range_max > 0.0
                           ? options.range_max
                           : *std::max_element(ft_normalized.begin(), ft_normalized.end()) * (1.0 + 1e-12);
  rep.bins_used = bins;
  rep.histogram = density_histogram(ft_normalized, bins, upper);
  const FitData data = fit_data(rep.histogram, options);
  if (data.nonempty < 2 || data.lo.size() < 2) return give_up("insufficient_data");

  // Start: the best of a coarse grid over b (a one-dimensional problem: a grid is cheap and sure).
  double start = 0.0, best = INFINITY;
  for (double b = kFtBMin + 0.5; b < kFtBMax; b += 0.5)
    if (const double c = ft_chi2(data, b); c < best) best = c, start = b;
  const FtSolve s = solve_ft(data, start, options.max_iterations);
  rep.b = s.rep.parameters[0];
  const FtShape shape = ft_constraints(rep.b);
  rep.w = shape.w;
  rep.N = shape.N;
  rep.chi2 = s.rep.chi2;
  rep.chi2_red = s.rep.chi2_reduced;
  rep.dof = s.rep.dof;
  rep.converged = s.rep.converged;
  rep.termination = solvers::to_string(s.rep.termination);
  rep.iterations = s.rep.iterations;
  if (!s.rep.standard_errors.empty())
    rep.b_error = s.rep.standard_errors[0] *
                  std::sqrt(std::max(1.0, std::isfinite(rep.chi2_red) ? rep.chi2_red : 1.0));
  rep.fit_seconds = seconds_since(t0);

  if (options.bootstrap_resamples > 0 && rep.converged) {
    const auto tb = Clock::now();
    SplitMix64 rng{options.seed};
    std::vector<std::array<double, 5>> values;
    for (int r = 0; r < options.bootstrap_resamples; ++r) {
      const auto res = resample(ft_normalized, rng);
      const FitData d = fit_data(density_histogram(res, bins, upper), options);
      if (d.lo.size() < 2) continue;
      const FtSolve bs = solve_ft(d, rep.b, options.max_iterations);
      if (bs.rep.converged) values.push_back({bs.rep.parameters[0], 0, 0, 0, 0});
    }
    rep.bootstrap.converged = static_cast<int>(values.size());
    rep.bootstrap.b_error = sample_std(values, [](const auto& a) { return a[0]; });
    rep.bootstrap.seconds = seconds_since(tb);
  }
  return rep;
}

}  // namespace jamkit::network
