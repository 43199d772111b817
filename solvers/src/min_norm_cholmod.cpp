// CHOLMOD backend of solvers::solve_min_norm: dx = E^T y, (E E^T + delta I) y = r refined by
// iterated Tikhonov (min_norm.hpp). CHOLMOD analyses and factors E E^T given E itself (an
// unsymmetric cholmod_sparse means "factor A A^T"), with its fill-reducing ordering (AMD or
// METIS, whichever fills less); the product is never formed by us.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "cholmod_support.hpp"
#include "jamkit/solvers/min_norm.hpp"
#include "jamkit/core/timer.hpp"

namespace jamkit::solvers {
namespace {

using core::seconds_since;

}  // namespace

MinNormReport min_norm_cholmod(const SparseMatrix& e, std::span<const double> r, const MinNormOptions& opt) {
  MinNormReport rep;
  rep.backend = to_string(MinNormBackend::cholmod);
  const auto t0 = std::chrono::steady_clock::now();
  const auto m = static_cast<std::size_t>(e.rows()), n = static_cast<std::size_t>(e.cols());
  rep.rhs_norm = norm2(r);
  rep.x.assign(n, 0.0);
  const CscMatrix csc = e.to_csc();
  double max_diag = 0.0;  // max_i (E E^T)_ii = max squared row norm
  {
    std::vector<double> row_sq(m, 0.0);
    for (std::size_t k = 0; k < csc.value.size(); ++k) row_sq[static_cast<std::size_t>(csc.row_index[k])] += csc.value[k] * csc.value[k];
    for (double v : row_sq) max_diag = std::max(max_diag, v);
  }
  if (m == 0 || csc.nnz() == 0) {  // nothing constrains dx: dx = 0 is the smallest
    rep.residual_norm = rep.rhs_norm;
    rep.regularization_used = 0.0;
    rep.refinements = 0;
    rep.factorize_s = rep.solve_s = 0.0;
    rep.seconds = seconds_since(t0);
    rep.termination = "ok";
    return rep;
  }
  const double delta = opt.regularization * max_diag;
  rep.regularization_used = delta;
  detail::CholmodCommon c;
  cholmod_sparse* E = nullptr;
  cholmod_factor* L = nullptr;
  cholmod_dense* B = nullptr;
  try {
    E = detail::to_cholmod(csc, &c.cc);
    L = cholmod_l_analyze(E, &c.cc);
    double beta[2] = {delta, 0.0};
    if (!L || !cholmod_l_factorize_p(E, beta, nullptr, 0, L, &c.cc) || c.cc.status != CHOLMOD_OK) {
      rep.termination = "failed: CHOLMOD status " + std::to_string(c.cc.status);
    } else {
      rep.factorize_s = seconds_since(t0);
      const auto t1 = std::chrono::steady_clock::now();
      B = cholmod_l_allocate_dense(m, 1, m, CHOLMOD_REAL, &c.cc);
      auto* b = static_cast<double*>(B->x);
      std::vector<double> y(m, 0.0), res(r.begin(), r.end());  // residual r - E E^T y at y = 0
      std::vector<double> best = rep.x;
      double best_norm = rep.rhs_norm;
      rep.refinements = -1;
      for (int step = 0; step <= opt.max_refinements && best_norm > opt.tolerance * rep.rhs_norm; ++step) {
        std::copy(res.begin(), res.end(), b);
        cholmod_dense* Y = cholmod_l_solve(CHOLMOD_A, L, B, &c.cc);
        if (!Y) {
          rep.termination = "failed: CHOLMOD solve status " + std::to_string(c.cc.status);
          break;
        }
        const auto* yv = static_cast<const double*>(Y->x);
        for (std::size_t i = 0; i < m; ++i) y[i] += yv[i];
        cholmod_l_free_dense(&Y, &c.cc);
        ++rep.refinements;
        const std::vector<double> dx = e.multiply_transpose(y);
        const std::vector<double> edx = e.multiply(dx);
        for (std::size_t i = 0; i < m; ++i) res[i] = r[i] - edx[i];
        const double rn = norm2(res);
        if (!(rn < best_norm)) break;  // no progress: the rest of r is not in the range of E
        best_norm = rn, best = dx;
      }
      rep.x = std::move(best);
      rep.residual_norm = best_norm;
      rep.refinements = std::max<std::int64_t>(rep.refinements, 0);
      rep.solve_s = seconds_since(t1);
      if (rep.termination.empty()) rep.termination = "ok";
    }
  } catch (const std::exception& ex) {
    rep.termination = std::string("failed: ") + ex.what();
  }
  cholmod_l_free_dense(&B, &c.cc);
  cholmod_l_free_factor(&L, &c.cc);
  cholmod_l_free_sparse(&E, &c.cc);
  if (std::isnan(rep.residual_norm)) rep.residual_norm = rep.rhs_norm;
  rep.seconds = seconds_since(t0);
  return rep;
}

}  // namespace jamkit::solvers
