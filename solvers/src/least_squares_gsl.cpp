// GSL backend of solvers::solve_least_squares (gsl_multifit_nlinear trust region).
// The only file of jamkit that includes GSL headers.
#include "jamkit/solvers/least_squares.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "jamkit/core/error.hpp"
#include "jamkit/solvers/sparse_matrix.hpp"  // kNaN
#include "jamkit/core/timer.hpp"

namespace jamkit::solvers {

namespace {


// GSL's default handler aborts the process on any error; jamkit translates status codes into
// Report fields instead. Switched off once, before the first GSL call.
void disable_gsl_abort() {
  static const bool once = [] {
    gsl_set_error_handler_off();
    return true;
  }();
  (void)once;
}

// The reparametrisation p(q) documented in the header, its inverse and dp/dq.
struct Transform {
  double lo, hi;
  bool has_lo() const { return std::isfinite(lo); }
  bool has_hi() const { return std::isfinite(hi); }
  double to_p(double q) const {
    if (has_lo() && has_hi()) return lo + (hi - lo) / (1.0 + std::exp(-q));
    if (has_lo()) return lo + std::exp(q);
    if (has_hi()) return hi - std::exp(q);
    return q;
  }
  double dp_dq(double q) const {
    if (has_lo() && has_hi()) {
      const double s = 1.0 / (1.0 + std::exp(-q));
      return (hi - lo) * s * (1.0 - s);
    }
    if (has_lo() || has_hi()) return (has_lo() ? 1.0 : -1.0) * std::exp(q);
    return 1.0;
  }
  // Starting values on or outside a bound are moved inside by 1e-6 of the interval (or of 1).
  double to_q(double p) const {
    const double margin = (has_lo() && has_hi()) ? 1e-6 * (hi - lo) : 1e-6 * std::max(1.0, std::abs(p));
    if (has_lo()) p = std::max(p, lo + margin);
    if (has_hi()) p = std::min(p, hi - margin);
    if (has_lo() && has_hi()) return std::log((p - lo) / (hi - p));
    if (has_lo()) return std::log(p - lo);
    if (has_hi()) return std::log(hi - p);
    return p;
  }
  bool at_bound(double p) const {
    const double scale = (has_lo() && has_hi()) ? (hi - lo) : std::max(1.0, std::abs(p));
    return (has_lo() && p - lo <= 1e-8 * scale) || (has_hi() && hi - p <= 1e-8 * scale);
  }
};

struct Context {
  const LeastSquaresProblem* problem;
  std::vector<Transform> transforms;
  std::vector<double> p;    // physical parameters of the last evaluation
  std::vector<double> jac;  // row-major dr/dp scratch
  std::vector<double> r;    // residual scratch
  int residual_calls = 0;
  int jacobian_calls = 0;

  void to_physical(const gsl_vector* q) {
    for (std::size_t j = 0; j < p.size(); ++j) p[j] = transforms[j].to_p(gsl_vector_get(q, j));
  }
};

bool all_finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

int gsl_residuals(const gsl_vector* q, void* params, gsl_vector* f) {
  auto* ctx = static_cast<Context*>(params);
  ctx->to_physical(q);
  ++ctx->residual_calls;
  // GSL's finite differences pass a Jacobian column (stride n) as f: fill a scratch vector.
  std::span<double> r(ctx->r);
  if (!ctx->problem->residuals(ctx->p, r) || !all_finite(r)) return GSL_EDOM;
  for (std::size_t i = 0; i < r.size(); ++i) gsl_vector_set(f, i, r[i]);
  return GSL_SUCCESS;
}

int gsl_jacobian(const gsl_vector* q, void* params, gsl_matrix* J) {
  auto* ctx = static_cast<Context*>(params);
  ctx->to_physical(q);
  ++ctx->jacobian_calls;
  const std::size_t m = ctx->problem->n_residuals, n = ctx->problem->n_parameters;
  if (!ctx->problem->jacobian(ctx->p, ctx->jac) || !all_finite(ctx->jac)) return GSL_EDOM;
  for (std::size_t j = 0; j < n; ++j) {
    const double d = ctx->transforms[j].dp_dq(gsl_vector_get(q, j));
    for (std::size_t i = 0; i < m; ++i) gsl_matrix_set(J, i, j, ctx->jac[i * n + j] * d);
  }
  return GSL_SUCCESS;
}

const gsl_multifit_nlinear_trs* trs_of(TrustRegionStep s) {
  switch (s) {
    case TrustRegionStep::levenberg_marquardt: return gsl_multifit_nlinear_trs_lm;
    case TrustRegionStep::levenberg_marquardt_accel: return gsl_multifit_nlinear_trs_lmaccel;
    case TrustRegionStep::dogleg: return gsl_multifit_nlinear_trs_dogleg;
    case TrustRegionStep::double_dogleg: return gsl_multifit_nlinear_trs_ddogleg;
    case TrustRegionStep::subspace_2d: return gsl_multifit_nlinear_trs_subspace2D;
  }
  return gsl_multifit_nlinear_trs_lm;
}

// GSL's workspace residual is already weighted (sqrt(w_i) r_i): chi2 is its squared norm.
double chi2_of(const gsl_vector* f) {
  double s = 0.0;
  for (std::size_t i = 0; i < f->size; ++i) s += gsl_vector_get(f, i) * gsl_vector_get(f, i);
  return s;
}

// Jacobian in the physical parameters at p: analytic, or central differences that stay inside
// the bounds (one-sided next to a bound). Returns false if the model cannot be evaluated.
bool physical_jacobian(Context& ctx, std::span<const double> p, Eigen::MatrixXd& J) {
  const auto& prob = *ctx.problem;
  const std::size_t m = prob.n_residuals, n = prob.n_parameters;
  J.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(n));
  if (prob.jacobian) {
    ++ctx.jacobian_calls;
    if (!prob.jacobian(p, ctx.jac) || !all_finite(ctx.jac)) return false;
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < n; ++j) J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = ctx.jac[i * n + j];
    return true;
  }
  std::vector<double> pp(p.begin(), p.end()), rp(m), rm(m);
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(std::abs(p[j]), 1e-3);  // ~ eps^(1/3): central-difference optimum
    double up = p[j] + h, dn = p[j] - h;
    const auto& t = ctx.transforms[j];
    if (t.has_hi() && up > t.hi) up = p[j];
    if (t.has_lo() && dn < t.lo) dn = p[j];
    pp[j] = up;
    ctx.residual_calls += 2;
    if (!prob.residuals(pp, rp)) return false;
    pp[j] = dn;
    if (!prob.residuals(pp, rm)) return false;
    pp[j] = p[j];
    for (std::size_t i = 0; i < m; ++i)
      J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (rp[i] - rm[i]) / (up - dn);
  }
  return all_finite(std::span<const double>(J.data(), static_cast<std::size_t>(J.size())));
}

// Covariance (J^T W J)^+ via SVD of the column-scaled sqrt(W) J; see the header comment.
void covariance(Context& ctx, LeastSquaresReport& rep, double rank_tol) {
  const auto& prob = *ctx.problem;
  const auto n = static_cast<Eigen::Index>(prob.n_parameters);
  rep.covariance.assign(static_cast<std::size_t>(n * n), kNaN);
  rep.standard_errors.assign(static_cast<std::size_t>(n), kNaN);
  if (n == 0) return;
  Eigen::MatrixXd J;
  if (!physical_jacobian(ctx, rep.parameters, J)) return;
  for (Eigen::Index i = 0; i < J.rows(); ++i)
    J.row(i) *= std::sqrt(prob.weights.empty() ? 1.0 : prob.weights[static_cast<std::size_t>(i)]);
  Eigen::VectorXd scale(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    double ss = 0.0;
    for (Eigen::Index i = 0; i < J.rows(); ++i) ss += J(i, j) * J(i, j);
    scale(j) = ss > 0.0 ? std::sqrt(ss) : 1.0;  // a parameter with no influence: caught as null direction
  }
  // SVD Js = U S V^T by GSL's one-sided Jacobi (accurate small singular values). It needs at
  // least as many rows as columns: zero rows added below change neither S nor V.
  const Eigen::Index rows = std::max(J.rows(), n);
  gsl_matrix* a = gsl_matrix_calloc(static_cast<std::size_t>(rows), static_cast<std::size_t>(n));
  gsl_matrix* q = gsl_matrix_alloc(static_cast<std::size_t>(n), static_cast<std::size_t>(n));
  gsl_vector* sv = gsl_vector_alloc(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < J.rows(); ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      gsl_matrix_set(a, static_cast<std::size_t>(i), static_cast<std::size_t>(j), J(i, j) / scale(j));
  const int status = gsl_linalg_SV_decomp_jacobi(a, q, sv);
  Eigen::VectorXd s(n);
  Eigen::MatrixXd V(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    s(k) = gsl_vector_get(sv, static_cast<std::size_t>(k));
    for (Eigen::Index j = 0; j < n; ++j) V(j, k) = gsl_matrix_get(q, static_cast<std::size_t>(j), static_cast<std::size_t>(k));
  }
  gsl_vector_free(sv);
  gsl_matrix_free(q);
  gsl_matrix_free(a);
  if (status != GSL_SUCCESS) return;
  double smax = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) smax = std::max(smax, s(k));
  Eigen::MatrixXd Cs = Eigen::MatrixXd::Zero(n, n);
  std::vector<char> undetermined(static_cast<std::size_t>(n), 0);
  int rank = 0;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (smax > 0.0 && s(k) > rank_tol * smax) {
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) Cs(i, j) += V(i, k) * V(j, k) / (s(k) * s(k));
      ++rank;
    } else {
      for (Eigen::Index j = 0; j < n; ++j)
        if (std::abs(V(j, k)) > 1e-6) undetermined[static_cast<std::size_t>(j)] = 1;
    }
  }
  rep.covariance_rank = rank;
  Eigen::MatrixXd C(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      C(i, j) = Cs(i, j) / (scale(i) * scale(j));
      rep.covariance[static_cast<std::size_t>(i * n + j)] = C(i, j);
    }
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    if (!undetermined[ju] && !rep.at_bound[ju]) rep.standard_errors[ju] = std::sqrt(C(j, j));
  }
}

}  // namespace

void LeastSquaresOptions::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& rule) {
    throw core::InputError("least squares options", 0, "least_squares." + field, core::format_value(v), rule);
  };
  if (max_iterations < 1) bad("max_iterations", max_iterations, "must be >= 1");
  if (!(xtol > 0.0 && xtol < 1.0)) bad("xtol", xtol, "must be in (0, 1)");
  if (!(gtol > 0.0 && gtol < 1.0)) bad("gtol", gtol, "must be in (0, 1)");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) bad("rank_tolerance", rank_tolerance, "must be in (0, 1)");
}

LeastSquaresReport solve_least_squares(const LeastSquaresProblem& problem,
                                       std::span<const double> initial,
                                       const LeastSquaresOptions& options) {
  options.validate();
  disable_gsl_abort();
  const auto t0 = std::chrono::steady_clock::now();
  LeastSquaresReport rep;
  const std::size_t m = problem.n_residuals, n = problem.n_parameters;
  rep.parameters.assign(initial.begin(), initial.end());
  rep.at_bound.assign(n, 0);
  rep.dof = static_cast<long>(m) - static_cast<long>(n);
  rep.analytic_jacobian = static_cast<bool>(problem.jacobian);
  auto finish = [&](Termination t, std::string msg) {
    rep.termination = t;
    rep.converged = (t == Termination::small_step || t == Termination::small_gradient);
    rep.message = std::move(msg);
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  const bool sizes_ok = n > 0 && m >= n && initial.size() == n && problem.residuals &&
                        (problem.weights.empty() || problem.weights.size() == m) &&
                        (problem.bounds.empty() || problem.bounds.size() == n);
  if (!sizes_ok) return finish(Termination::invalid_problem, "inconsistent sizes or no residual function");
  for (double w : problem.weights)
    if (!(w > 0.0) || !std::isfinite(w)) return finish(Termination::invalid_problem, "weights must be finite and > 0");
  Context ctx{&problem, {}, std::vector<double>(n), std::vector<double>(m * n), std::vector<double>(m)};
  for (std::size_t j = 0; j < n; ++j) {
    const ParameterBound b = problem.bounds.empty() ? ParameterBound{} : problem.bounds[j];
    if (!(b.lower < b.upper) || !std::isfinite(initial[j]))
      return finish(Termination::invalid_problem, "bound lower >= upper or non-finite start");
    ctx.transforms.push_back({b.lower, b.upper});
  }

  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  params.trs = trs_of(options.step);
  gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, m, n);
  if (w == nullptr) return finish(Termination::backend_error, "gsl_multifit_nlinear_alloc failed");
  gsl_vector* q = gsl_vector_alloc(n);
  gsl_vector* wts = gsl_vector_alloc(m);
  for (std::size_t j = 0; j < n; ++j) gsl_vector_set(q, j, ctx.transforms[j].to_q(initial[j]));
  for (std::size_t i = 0; i < m; ++i) gsl_vector_set(wts, i, problem.weights.empty() ? 1.0 : problem.weights[i]);

  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = gsl_residuals;
  fdf.df = problem.jacobian ? gsl_jacobian : nullptr;  // nullptr: GSL's forward differences
  fdf.fvv = nullptr;
  fdf.n = m;
  fdf.p = n;
  fdf.params = &ctx;

  Termination term = Termination::backend_error;
  std::string msg;
  int status = gsl_multifit_nlinear_winit(q, wts, &fdf, w);
  if (status == GSL_SUCCESS) {
    rep.chi2_initial = chi2_of(gsl_multifit_nlinear_residual(w));
    int info = 0;
    status = gsl_multifit_nlinear_driver(static_cast<std::size_t>(options.max_iterations), options.xtol,
                                         options.gtol, 0.0, nullptr, nullptr, &info, w);
    rep.iterations = static_cast<int>(gsl_multifit_nlinear_niter(w));
    if (status == GSL_SUCCESS) term = (info == 2) ? Termination::small_gradient : Termination::small_step;
    else if (status == GSL_EMAXITER) term = Termination::max_iterations;
    else if (status == GSL_ENOPROG) term = Termination::no_progress;
    else if (status == GSL_EDOM) term = Termination::evaluation_failed;
    if (status != GSL_SUCCESS) msg = gsl_strerror(status);
  } else {
    term = (status == GSL_EDOM) ? Termination::evaluation_failed : Termination::backend_error;
    msg = std::string("at the starting point: ") + gsl_strerror(status);
  }
  // The workspace holds the last accepted point (the best reached): report it either way.
  gsl_vector* qend = gsl_multifit_nlinear_position(w);
  for (std::size_t j = 0; j < n; ++j) rep.parameters[j] = ctx.transforms[j].to_p(gsl_vector_get(qend, j));
  if (status == GSL_SUCCESS || term == Termination::max_iterations || term == Termination::no_progress) {
    rep.chi2 = chi2_of(gsl_multifit_nlinear_residual(w));
  }
  gsl_multifit_nlinear_free(w);
  gsl_vector_free(q);
  gsl_vector_free(wts);

  for (std::size_t j = 0; j < n; ++j) rep.at_bound[j] = ctx.transforms[j].at_bound(rep.parameters[j]) ? 1 : 0;
  if (std::isfinite(rep.chi2)) {
    if (rep.dof > 0) rep.chi2_reduced = rep.chi2 / static_cast<double>(rep.dof);
    covariance(ctx, rep, options.rank_tolerance);
  }
  rep.residual_evaluations = ctx.residual_calls;
  rep.jacobian_evaluations = ctx.jacobian_calls;
  return finish(term, msg);
}

}  // namespace jamkit::solvers
