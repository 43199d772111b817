// LpSolver: Mehrotra's predictor-corrector interior-point method for min c.x, E x = b, x >= 0
// (Wright, Primal-Dual Interior-Point Methods, SIAM 1997, ch. 10; Nocedal & Wright, Numerical
// Optimization, 2nd ed., Alg. 14.3, starting point (14.41)-(14.42)). Per iteration, with
// D = X S^-1, residuals rp = b - E x, rd = c - E^T y - s and a complementarity target rc:
//
//   (E D E^T) dy = rp + E (D rd - S^-1 rc),   ds = rd - E^T dy,   dx = S^-1 (rc - X ds),
//
// solved twice with one factorization: the affine step (rc = -XSe) and the corrected one
// (rc = -XSe - dXaff dSaff e + sigma mu e, sigma = (mu_aff / mu)^3). The factorization is of
// E D E^T + delta I (delta tiny, raised only if a pivot fails); the regularization's error is
// removed by iterative refinement against the exact E D E^T, so it does not bias the steps.
// Up to two Gondzio centrality correctors per iteration reuse the same factorization.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "jamkit/core/error.hpp"
#include "jamkit/core/timer.hpp"
#include "lp_factor.hpp"

namespace jamkit::solvers {

const char* to_string(LpBackend b) {
  switch (b) {
    case LpBackend::supernodal: return "supernodal";
    case LpBackend::cholmod: return "cholmod";
    case LpBackend::dense: return "dense";
  }
  return "unknown";
}

LpBackend parse_lp_backend(const std::string& name) {
  for (LpBackend b : {LpBackend::supernodal, LpBackend::cholmod, LpBackend::dense})
    if (name == to_string(b)) return b;
  throw core::InputError("", 0, "lp.backend", name, "must be supernodal, cholmod or dense");
}

void LpOptions::validate() const {
  if (!(tol > 0.0 && std::isfinite(tol)))
    throw core::InputError("", 0, "lp.tol", core::format_value(tol), "must be finite and > 0");
  if (max_iterations < 0)
    throw core::InputError("", 0, "lp.max_iterations", std::to_string(max_iterations), "must be >= 0");
  if (!(max_seconds > 0.0))
    throw core::InputError("", 0, "lp.max_seconds", core::format_value(max_seconds), "must be > 0");
}

namespace {

using core::seconds_since;

double inf_norm(std::span<const double> v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double dot(std::span<const double> a, std::span<const double> b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// Largest alpha in (0, 1] with v + alpha dv >= 0 (v > 0).
double max_step(std::span<const double> v, std::span<const double> dv) {
  double a = 1.0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (dv[i] < 0.0) a = std::min(a, -v[i] / dv[i]);
  return a;
}

// y = E x and y = E^T x on the CSC matrix.
void multiply(const CscMatrix& e, std::span<const double> x, std::span<double> y) {
  std::fill(y.begin(), y.end(), 0.0);
  for (std::int64_t c = 0; c < e.cols; ++c) {
    const double xc = x[static_cast<std::size_t>(c)];
    if (xc == 0.0) continue;
    for (auto k = e.col_start[static_cast<std::size_t>(c)]; k < e.col_start[static_cast<std::size_t>(c) + 1]; ++k)
      y[static_cast<std::size_t>(e.row_index[static_cast<std::size_t>(k)])] += e.value[static_cast<std::size_t>(k)] * xc;
  }
}
void multiply_transpose(const CscMatrix& e, std::span<const double> y, std::span<double> x) {
  for (std::int64_t c = 0; c < e.cols; ++c) {
    double s = 0.0;
    for (auto k = e.col_start[static_cast<std::size_t>(c)]; k < e.col_start[static_cast<std::size_t>(c) + 1]; ++k)
      s += e.value[static_cast<std::size_t>(k)] * y[static_cast<std::size_t>(e.row_index[static_cast<std::size_t>(k)])];
    x[static_cast<std::size_t>(c)] = s;
  }
}

}  // namespace

LpSolver::LpSolver(const SparseMatrix& e, std::vector<double> b, const LpOptions& opt)
    : csc_(e.to_csc()), b_(std::move(b)), opt_(opt) {
  opt_.validate();
  if (b_.size() != static_cast<std::size_t>(e.rows()))
    throw core::InputError("", 0, "lp.b", std::to_string(b_.size()), "must have one entry per row of E (" + std::to_string(e.rows()) + ")");
  if (e.rows() > e.cols())
    throw core::InputError("", 0, "lp.E", std::to_string(e.rows()) + " x " + std::to_string(e.cols()), "needs rows <= columns (full row rank)");
  for (double v : csc_.value)
    if (!std::isfinite(v)) throw core::InputError("", 0, "lp.E", core::format_value(v), "entries must be finite");
  for (double v : b_)
    if (!std::isfinite(v)) throw core::InputError("", 0, "lp.b", core::format_value(v), "entries must be finite");
  switch (opt_.backend) {
    case LpBackend::supernodal: factor_ = make_lp_factor_supernodal(csc_); break;
    case LpBackend::cholmod: factor_ = make_lp_factor_cholmod(csc_); break;
    case LpBackend::dense: factor_ = make_lp_factor_dense(csc_); break;
  }
}

LpSolver::~LpSolver() = default;

double LpSolver::analyse_s() const { return factor_->analyse_s(); }

LpReport LpSolver::solve(std::span<const double> c) {
  const auto t0 = std::chrono::steady_clock::now();
  LpReport r;
  r.factorize_s = 0.0;
  const std::size_t m = b_.size(), n = static_cast<std::size_t>(csc_.cols);
  if (c.size() != n) {
    r.status = OptimizeStatus::invalid_problem;
    r.message = "c has " + std::to_string(c.size()) + " entries, E has " + std::to_string(n) + " columns";
    return r;
  }
  for (double v : c)
    if (!std::isfinite(v)) {
      r.status = OptimizeStatus::invalid_problem, r.message = "non-finite objective coefficient";
      return r;
    }
  const double bnorm = inf_norm(b_), cnorm = inf_norm(c);
  std::vector<double> x(n), s(n), y(m), d(n, 1.0), dx(n), ds(n), dy(m), rp(m), rd(n), rc(n), tmp_n(n), tmp_m(m);
  std::vector<double> dx_aff(n), ds_aff(n), rhs(m), res(m), dx_c(n), ds_c(n), dy_c(m);
  constexpr int kCorrectors = 2;
  double delta = 0.0;  // regularization of the last successful factorization

  // Factorization of E D E^T (+ delta I), with delta raised from ~1e-14 of the largest diagonal
  // until the pivots hold; false if even a large delta fails (D not finite).
  auto factorize = [&]() {
    double max_diag = 0.0;
    std::fill(tmp_m.begin(), tmp_m.end(), 0.0);
    for (std::size_t col = 0; col < n; ++col)
      for (auto k = csc_.col_start[col]; k < csc_.col_start[col + 1]; ++k)
        tmp_m[static_cast<std::size_t>(csc_.row_index[static_cast<std::size_t>(k)])] +=
            csc_.value[static_cast<std::size_t>(k)] * csc_.value[static_cast<std::size_t>(k)] * d[col];
    for (double v : tmp_m) max_diag = std::max(max_diag, v);
    if (!(max_diag > 0.0) || !std::isfinite(max_diag)) return false;
    const auto tf = std::chrono::steady_clock::now();
    bool ok = false;
    for (double rel = 1e-14; rel <= 1e-4 && !ok; rel *= 100.0) {
      delta = rel * max_diag;
      ok = factor_->factorize(d, delta);
      ++r.factorizations;
    }
    r.factorize_s += seconds_since(tf);
    return ok;
  };
  // dy = (E D E^T)^-1 rhs by the regularized factor plus refinement against the exact matrix.
  auto solve_normal = [&](std::span<const double> b_in, std::span<double> out) {
    std::copy(b_in.begin(), b_in.end(), out.begin());
    factor_->solve(out);
    const double bn = inf_norm(b_in);
    for (int it = 0; it < 3 && delta > 0.0; ++it) {
      multiply_transpose(csc_, out, tmp_n);
      for (std::size_t i = 0; i < n; ++i) tmp_n[i] *= d[i];
      multiply(csc_, tmp_n, res);
      for (std::size_t i = 0; i < m; ++i) res[i] = b_in[i] - res[i];
      if (inf_norm(res) <= 1e-10 * bn) break;
      factor_->solve(res);
      for (std::size_t i = 0; i < m; ++i) out[i] += res[i];
    }
  };
  // One Newton direction for the complementarity target rc (dx, dy, ds from rp, rd, rc).
  // with_residuals = false: rp = rd = 0 (a pure centrality correction, Gondzio).
  auto direction = [&](bool with_residuals) {
    const double w = with_residuals ? 1.0 : 0.0;
    for (std::size_t i = 0; i < n; ++i) tmp_n[i] = w * d[i] * rd[i] - rc[i] / s[i];
    multiply(csc_, tmp_n, rhs);
    for (std::size_t i = 0; i < m; ++i) rhs[i] += w * rp[i];
    solve_normal(rhs, dy);
    multiply_transpose(csc_, dy, ds);
    for (std::size_t i = 0; i < n; ++i) {
      ds[i] = w * rd[i] - ds[i];
      dx[i] = (rc[i] - x[i] * ds[i]) / s[i];
    }
  };

  // --- starting point (Mehrotra): least-norm x, least-squares y, both shifted positive -------
  if (!factorize()) {
    r.status = OptimizeStatus::failed, r.message = "E E^T is not positive definite (E without full row rank?)";
    r.seconds = seconds_since(t0);
    return r;
  }
  solve_normal(b_, tmp_m);
  multiply_transpose(csc_, tmp_m, x);
  multiply(csc_, c, rhs);
  solve_normal(rhs, y);
  multiply_transpose(csc_, y, s);
  for (std::size_t i = 0; i < n; ++i) s[i] = c[i] - s[i];
  {
    double xmin = 0.0, smin = 0.0;
    for (std::size_t i = 0; i < n; ++i) xmin = std::min(xmin, x[i]), smin = std::min(smin, s[i]);
    const double sx = std::max(-1.5 * xmin, 0.0), ss = std::max(-1.5 * smin, 0.0);
    double sum_x = 0.0, sum_s = 0.0, xs = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      x[i] += sx, s[i] += ss;
      sum_x += x[i], sum_s += s[i], xs += x[i] * s[i];
    }
    const double px = sum_s > 0.0 ? 0.5 * xs / sum_s : 0.0, ps = sum_x > 0.0 ? 0.5 * xs / sum_x : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      x[i] += px, s[i] += ps;
      if (!(x[i] > 0.0)) x[i] = 1.0;  // degenerate start (b = 0 and c in the row space): a unit one
      if (!(s[i] > 0.0)) s[i] = 1.0;
    }
  }

  // Polish primal feasibility: late in the iteration the regularized solves leave |b - E x| at
  // ~tol, and a sum of many rows (a dependent row the caller dropped) adds those up. The
  // D-weighted least-norm correction dx = D E^T (E D E^T)^-1 (b - E x) moves the basic unknowns
  // (large D) and leaves those at their bound (D ~ 0) alone; kept only while it reduces the
  // residual (x >= 0 is kept by clipping).
  auto polish = [&] {
    for (int k = 0; k < 3 && inf_norm(rp) > 0.0; ++k) {
      solve_normal(rp, dy);
      multiply_transpose(csc_, dy, dx);
      for (std::size_t i = 0; i < n; ++i) dx[i] = std::max(x[i] + d[i] * dx[i], 0.0);
      multiply(csc_, dx, res);
      for (std::size_t i = 0; i < m; ++i) res[i] = b_[i] - res[i];
      if (!(inf_norm(res) < inf_norm(rp))) break;
      x.swap(dx), rp.swap(res);
    }
    r.primal_residual = inf_norm(rp) / (1.0 + bnorm);
    r.objective = dot(c, x);
  };
  std::vector<double> errors;  // max(primal, dual, gap) per iteration
  const double big = 1e14;
  for (r.iterations = 0;; ++r.iterations) {
    multiply(csc_, x, rp);
    for (std::size_t i = 0; i < m; ++i) rp[i] = b_[i] - rp[i];
    multiply_transpose(csc_, y, rd);
    for (std::size_t i = 0; i < n; ++i) rd[i] = c[i] - rd[i] - s[i];
    const double mu = dot(x, s) / static_cast<double>(n);
    r.objective = dot(c, x), r.dual_objective = dot(b_, y);
    r.primal_residual = inf_norm(rp) / (1.0 + bnorm);
    r.dual_residual = inf_norm(rd) / (1.0 + cnorm);
    r.gap = std::abs(r.objective - r.dual_objective) / (1.0 + std::abs(r.objective));
    if (opt_.verbose)
      std::fprintf(stderr, "lp %3lld  obj %+.10e  pres %.2e  dres %.2e  gap %.2e  mu %.2e  delta %.1e\n",
                   static_cast<long long>(r.iterations), r.objective, r.primal_residual, r.dual_residual, r.gap, mu, delta);
    if (!std::isfinite(mu) || !std::isfinite(r.objective) || !std::isfinite(r.dual_objective)) {
      r.status = OptimizeStatus::failed, r.message = "non-finite iterate";
      break;
    }
    const double err = std::max({r.primal_residual, r.dual_residual, r.gap});
    errors.push_back(err);
    // Stalled: the error has not halved in 5 iterations. Late in a degenerate LP the normal
    // equations lose the digits that tol asks for (measured at N = 14,200: tol 1e-7 stalls near
    // 5e-7); an iterate within 100 tol is then reported acceptable instead of iterating on.
    const bool stalled = errors.size() > 5 && err > 0.5 * errors[errors.size() - 6];
    if (err <= opt_.tol || (stalled && err <= 100.0 * opt_.tol)) {
      polish();
      r.status = err <= opt_.tol ? OptimizeStatus::optimal : OptimizeStatus::acceptable;
      r.message = err <= opt_.tol ? "converged" : "stalled within 100 tol";
      break;
    }
    if (inf_norm(x) > big * (1.0 + bnorm)) {  // primal iterates diverge along a ray of descent
      r.status = OptimizeStatus::unbounded, r.message = "primal iterates diverge: objective unbounded below";
      break;
    }
    if (inf_norm(y) > big * (1.0 + cnorm)) {  // dual iterates diverge: a certificate of no x
      r.status = OptimizeStatus::infeasible, r.message = "dual iterates diverge: E x = b, x >= 0 has no solution";
      break;
    }
    if (r.iterations >= opt_.max_iterations) {
      r.status = OptimizeStatus::max_iterations, r.message = "iteration limit";
      break;
    }
    if (seconds_since(t0) > opt_.max_seconds) {
      r.status = OptimizeStatus::max_time, r.message = "time limit";
      break;
    }
    for (std::size_t i = 0; i < n; ++i) d[i] = x[i] / s[i];
    if (!factorize()) {
      r.status = OptimizeStatus::failed, r.message = "normal equations could not be factorized";
      break;
    }
    // predictor
    for (std::size_t i = 0; i < n; ++i) rc[i] = -x[i] * s[i];
    direction(true);
    const double ap_aff = max_step(x, dx), ad_aff = max_step(s, ds);
    double mu_aff = 0.0;
    for (std::size_t i = 0; i < n; ++i) mu_aff += (x[i] + ap_aff * dx[i]) * (s[i] + ad_aff * ds[i]);
    mu_aff /= static_cast<double>(n);
    const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3.0);
    dx_aff.swap(dx), ds_aff.swap(ds);
    // corrector
    for (std::size_t i = 0; i < n; ++i) rc[i] = -x[i] * s[i] - dx_aff[i] * ds_aff[i] + sigma * mu;
    direction(true);
    // Gondzio's multiple centrality correctors (Gondzio 1996; Colombo & Gondzio 2008): aim at a
    // trial point further along the direction, pull its complementarity products that fall
    // outside [0.1, 10] sigma mu back into that box by a pure centring step (same factor, one
    // solve), and keep the correction only if it lengthens the step.
    double ap_max = max_step(x, dx), ad_max = max_step(s, ds);
    for (int k = 0; k < kCorrectors; ++k) {
      const double a = std::min(ap_max, ad_max), target = std::min(1.0, 1.5 * a + 0.1);
      if (a >= 0.999) break;
      dx_c.assign(dx.begin(), dx.end()), ds_c.assign(ds.begin(), ds.end()), dy_c.assign(dy.begin(), dy.end());
      const double lo = 0.1 * sigma * mu, hi = 10.0 * sigma * mu;
      for (std::size_t i = 0; i < n; ++i) {
        const double v = (x[i] + target * dx[i]) * (s[i] + target * ds[i]);
        rc[i] = v < lo ? lo - v : v > hi ? std::max(hi - v, -hi) : 0.0;
      }
      direction(false);
      for (std::size_t i = 0; i < n; ++i) dx[i] += dx_c[i], ds[i] += ds_c[i];
      for (std::size_t i = 0; i < m; ++i) dy[i] += dy_c[i];
      const double ap_new = max_step(x, dx), ad_new = max_step(s, ds);
      if (std::min(ap_new, ad_new) < 1.01 * a) {  // no better: restore and stop
        dx.swap(dx_c), ds.swap(ds_c), dy.swap(dy_c);
        break;
      }
      ap_max = ap_new, ad_max = ad_new;
      ++r.correctors;
    }
    const double eta = std::clamp(1.0 - 10.0 * mu / (1.0 + std::abs(r.objective)), 0.9, 0.9995);
    const double ap = std::min(1.0, eta * ap_max), ad = std::min(1.0, eta * ad_max);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] += ap * dx[i];
      s[i] += ad * ds[i];
      x[i] = std::max(x[i], 1e-300), s[i] = std::max(s[i], 1e-300);
    }
    for (std::size_t i = 0; i < m; ++i) y[i] += ad * dy[i];
    if (opt_.verbose) std::fprintf(stderr, "       steps %.3f %.3f  affine %.3f %.3f  sigma %.2e\n", ap, ad, ap_aff, ad_aff, sigma);
  }
  r.x = std::move(x), r.y = std::move(y), r.s = std::move(s);
  r.seconds = seconds_since(t0);
  if (opt_.verbose)
    std::fprintf(stderr, "lp %s after %lld iterations: %.3f s, of which %lld factorizations %.3f s\n", r.message.c_str(),
                 static_cast<long long>(r.iterations), r.seconds, static_cast<long long>(r.factorizations), r.factorize_s);
  return r;
}

}  // namespace jamkit::solvers
