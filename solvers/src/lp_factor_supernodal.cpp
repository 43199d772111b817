// Supernodal backend of LpSolver's normal equations: CHOLMOD's symbolic analysis (fill-reducing
// ordering, relaxed supernodes) with jamkit's own numeric factorization and triangular solves.
//
// Why not cholmod_super_numeric / cholmod_solve: Debian's CHOLMOD 3 is compiled with OpenMP, and
// its numeric factorization opens a parallel region (num_threads(4), if(size)) per supernode
// and per descendant update. Inside our one-LP-per-thread region those teams are serialized, but
// each still costs a futex system call; on the N = 14,200 state (4,500 supernodes) that was
// ~75,000 system calls and ~40% of every factorization, and the BLAS-2 calls of cholmod_solve on
// small supernodes another ~35% of an interior-point iteration (docs/benchmarks.md). The
// algorithm here is the same left-looking supernodal Cholesky (Ng & Peyton 1993; Davis,
// Direct Methods for Sparse Linear Systems, ch. 9), with no parallel regions, no allocation
// after the set-up, BLAS-3/LAPACK for the dense blocks and plain loops for the solves.
//
// The matrix M = P (E D E^T + delta I) P^T is assembled straight into L's supernodal storage:
// the set-up lists, for every column c of E and every pair of its entries, the slot of L that
// E_ic E_jc d_c adds to.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cholmod_support.hpp"
#include "lapack.hpp"
#include "lp_factor.hpp"

namespace jamkit::solvers {
namespace {

using detail::Long;

int to_int(Long v) {
  if (v > static_cast<Long>(INT32_MAX)) throw std::runtime_error("supernode too large for 32-bit BLAS: " + std::to_string(v));
  return static_cast<int>(v);
}

class SupernodalFactor final : public LpSolver::Factor {
 public:
  explicit SupernodalFactor(const CscMatrix& e) : n_(static_cast<std::size_t>(e.rows)) {
    const auto t0 = std::chrono::steady_clock::now();
    if (n_ > 0) analyse(e);
    analyse_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  bool factorize(std::span<const double> d, double delta) override {
    if (n_ == 0) return true;
    std::fill(lx_.begin(), lx_.end(), 0.0);
    for (std::size_t c = 0; c + 1 < plan_start_.size(); ++c) {
      const double dc = d[c];
      for (std::size_t t = plan_start_[c]; t < plan_start_[c + 1]; ++t) lx_[dest_[t]] += coef_[t] * dc;
    }
    for (std::size_t k = 0; k < n_; ++k) lx_[diag_[k]] += delta;

    std::fill(head_.begin(), head_.end(), Long{-1});
    for (Long s = 0; s < nsuper_; ++s) {
      const Long k1 = super_[s], k2 = super_[s + 1], psi = pi_[s], nsrow = pi_[s + 1] - psi, nscol = k2 - k1;
      double* block = lx_.data() + px_[s];
      for (Long k = 0; k < nsrow; ++k) map_[ls_[psi + k]] = k;
      for (Long dsn = head_[s]; dsn != -1;) {
        const Long next = next_[dsn];
        update(s, dsn, block, nsrow);
        dsn = next;
      }
      const int ncol = to_int(nscol), nrow = to_int(nsrow);
      int info = 0;
      dpotrf_("L", &ncol, block, &nrow, &info, 1);
      if (info != 0) return false;
      if (nsrow > nscol) {
        const int nbelow = nrow - ncol;
        const double one = 1.0;
        dtrsm_("R", "L", "T", "N", &nbelow, &ncol, &one, block, &nrow, block + nscol, &nrow, 1, 1, 1, 1);
        lpos_[s] = nscol;
        link(s, ls_[psi + nscol]);
      }
    }
    return true;
  }

  void solve(std::span<double> rhs) override {
    if (n_ == 0) return;
    for (std::size_t k = 0; k < n_; ++k) y_[k] = rhs[perm_[k]];
    // L y = P b, supernode by supernode: the dense triangle on the block's own (contiguous)
    // rows, then the rows below gathered into one product and scattered once per row.
    for (Long s = 0; s < nsuper_; ++s) {
      const Long k1 = super_[s], psi = pi_[s], nsrow = pi_[s + 1] - psi, nscol = super_[s + 1] - k1, nb = nsrow - nscol;
      const double* block = lx_.data() + px_[s];
      double* x = y_.data() + k1;
      double* t = tmp_.data();
      for (Long j = 0; j < nscol; ++j) {
        const double* col = block + j * nsrow;
        const double xj = (x[j] /= col[j]);
        for (Long i = j + 1; i < nscol; ++i) x[i] -= col[i] * xj;
      }
      if (nb == 0) continue;
      std::fill(t, t + nb, 0.0);
      for (Long j = 0; j < nscol; ++j) {
        const double* col = block + j * nsrow + nscol;
        const double xj = x[j];
        for (Long i = 0; i < nb; ++i) t[i] += col[i] * xj;
      }
      const Long* below = ls_.data() + psi + nscol;
      for (Long i = 0; i < nb; ++i) y_[below[i]] -= t[i];
    }
    // L^T x = y, in reverse: the rows below (final already) gathered once, then the triangle.
    for (Long s = nsuper_ - 1; s >= 0; --s) {
      const Long k1 = super_[s], psi = pi_[s], nsrow = pi_[s + 1] - psi, nscol = super_[s + 1] - k1, nb = nsrow - nscol;
      const double* block = lx_.data() + px_[s];
      double* x = y_.data() + k1;
      double* t = tmp_.data();
      const Long* below = ls_.data() + psi + nscol;
      for (Long i = 0; i < nb; ++i) t[i] = y_[below[i]];
      for (Long j = 0; j < nscol; ++j) {
        const double* col = block + j * nsrow + nscol;
        double sum = 0.0;
        for (Long i = 0; i < nb; ++i) sum += col[i] * t[i];
        x[j] -= sum;
      }
      for (Long j = nscol - 1; j >= 0; --j) {
        const double* col = block + j * nsrow;
        double sum = x[j];
        for (Long i = j + 1; i < nscol; ++i) sum -= col[i] * x[i];
        x[j] = sum / col[j];
      }
    }
    for (std::size_t k = 0; k < n_; ++k) rhs[perm_[k]] = y_[k];
  }

  double analyse_s() const override { return analyse_s_; }

 private:
  // Symbolic analysis by CHOLMOD, then the assembly plan.
  void analyse(const CscMatrix& e) {
    detail::CholmodCommon c;
    cholmod_sparse* a = detail::to_cholmod(e, &c.cc);
    c.cc.supernodal = CHOLMOD_SUPERNODAL;
    // CHOLMOD's default amalgamation (nrelax 4/16/48, zrelax 0.8/0.1/0.05): measured on the
    // N = 14,200 state against 0/0/0 up to 16/64/192, it is within noise of the best, and larger
    // supernodes only add explicit zeros that every (memory-bound) solve reads.
    cholmod_factor* l = cholmod_l_analyze(a, &c.cc);
    cholmod_l_free_sparse(&a, &c.cc);
    if (!l) throw std::runtime_error("cholmod_l_analyze failed: status " + std::to_string(c.cc.status));
    if (!l->is_super) {
      cholmod_l_free_factor(&l, &c.cc);
      throw std::runtime_error("cholmod_l_analyze returned a simplicial factor");
    }
    nsuper_ = static_cast<Long>(l->nsuper);
    const auto* sup = static_cast<const Long*>(l->super);
    const auto* pi = static_cast<const Long*>(l->pi);
    const auto* px = static_cast<const Long*>(l->px);
    const auto* ls = static_cast<const Long*>(l->s);
    const auto* perm = static_cast<const Long*>(l->Perm);
    super_.assign(sup, sup + nsuper_ + 1);
    pi_.assign(pi, pi + nsuper_ + 1);
    px_.assign(px, px + nsuper_ + 1);
    ls_.assign(ls, ls + pi_[static_cast<std::size_t>(nsuper_)]);
    perm_.assign(perm, perm + n_);
    cholmod_l_free_factor(&l, &c.cc);
    // CHOLMOD's supernode layout, relied on below: block s is nsrow x nscol column-major at
    // px[s], its first nscol rows are its own columns k1..k2-1, rows sorted ascending.
    for (Long s = 0; s < nsuper_; ++s) {
      const Long psi = pi_[s], nsrow = pi_[s + 1] - psi, nscol = super_[s + 1] - super_[s];
      if (px_[s + 1] - px_[s] != nsrow * nscol) throw std::runtime_error("CHOLMOD supernode layout not as expected");
      for (Long k = 0; k < nsrow; ++k)
        if ((k < nscol && ls_[psi + k] != super_[s] + k) || (k > 0 && ls_[psi + k] <= ls_[psi + k - 1]))
          throw std::runtime_error("CHOLMOD supernode rows not as expected");
    }
    lx_.assign(static_cast<std::size_t>(px_[static_cast<std::size_t>(nsuper_)]), 0.0);
    y_.assign(n_, 0.0);
    Long max_rows = 0;
    for (Long s = 0; s < nsuper_; ++s) max_rows = std::max(max_rows, pi_[s + 1] - pi_[s]);
    tmp_.assign(static_cast<std::size_t>(max_rows), 0.0);
    map_.assign(n_, 0);
    head_.assign(static_cast<std::size_t>(nsuper_), -1);
    next_.assign(static_cast<std::size_t>(nsuper_), -1);
    lpos_.assign(static_cast<std::size_t>(nsuper_), 0);
    super_of_.resize(n_);
    for (Long s = 0; s < nsuper_; ++s)
      for (Long k = super_[s]; k < super_[s + 1]; ++k) super_of_[static_cast<std::size_t>(k)] = s;

    std::vector<Long> iperm(n_);
    for (std::size_t k = 0; k < n_; ++k) iperm[static_cast<std::size_t>(perm_[k])] = static_cast<Long>(k);
    auto slot = [&](Long row, Long col) {  // index in lx_ of L(row, col), row >= col
      const Long s = super_of_[static_cast<std::size_t>(col)], psi = pi_[s], pend = pi_[s + 1];
      const Long* it = std::lower_bound(ls_.data() + psi, ls_.data() + pend, row);
      if (it == ls_.data() + pend || *it != row) throw std::runtime_error("entry outside CHOLMOD's pattern of L");
      return static_cast<std::size_t>(px_[s] + (col - super_[s]) * (pend - psi) + (it - (ls_.data() + psi)));
    };
    plan_start_.assign(static_cast<std::size_t>(e.cols) + 1, 0);
    for (std::int64_t col = 0; col < e.cols; ++col) {
      const auto b = e.col_start[static_cast<std::size_t>(col)], end = e.col_start[static_cast<std::size_t>(col) + 1];
      for (auto p = b; p < end; ++p)
        for (auto q = b; q <= p; ++q) {
          const Long ip = iperm[static_cast<std::size_t>(e.row_index[static_cast<std::size_t>(p)])];
          const Long iq = iperm[static_cast<std::size_t>(e.row_index[static_cast<std::size_t>(q)])];
          dest_.push_back(slot(std::max(ip, iq), std::min(ip, iq)));
          // an off-diagonal pair is one entry of the lower triangle; the same row twice is the diagonal
          const double v = e.value[static_cast<std::size_t>(p)] * e.value[static_cast<std::size_t>(q)];
          coef_.push_back(p != q && ip == iq ? 2.0 * v : v);
        }
      plan_start_[static_cast<std::size_t>(col) + 1] = dest_.size();
    }
    diag_.resize(n_);
    for (std::size_t k = 0; k < n_; ++k) diag_[k] = slot(static_cast<Long>(k), static_cast<Long>(k));
  }

  void link(Long s, Long row) {  // s next updates the supernode holding column `row`
    const Long t = super_of_[static_cast<std::size_t>(row)];
    next_[s] = head_[t];
    head_[t] = s;
  }

  // Subtract descendant dsn's contribution L(rows, cols of dsn) L(cols of s, cols of dsn)^T
  // from the block of s (nsrow rows; map_ holds each row's position in it).
  void update(Long s, Long dsn, double* block, Long nsrow) {
    const Long k2 = super_[s + 1];
    const Long pdi = pi_[dsn], ndrow = pi_[dsn + 1] - pdi, ndcol = super_[dsn + 1] - super_[dsn];
    const Long p1 = pdi + lpos_[dsn], pend = pdi + ndrow;
    Long p2 = p1;
    while (p2 < pend && ls_[p2] < k2) ++p2;
    const Long ndrow1 = p2 - p1, ndrow2 = pend - p1;
    const double* l1 = lx_.data() + px_[dsn] + lpos_[dsn];
    if (c_.size() < static_cast<std::size_t>(ndrow1 * ndrow2)) c_.resize(static_cast<std::size_t>(ndrow1 * ndrow2));
    double* cbuf = c_.data();
    const int m1 = to_int(ndrow1), m2 = to_int(ndrow2), kk = to_int(ndcol), ld = to_int(ndrow);
    const double one = 1.0, zero = 0.0;
    dsyrk_("L", "N", &m1, &kk, &one, l1, &ld, &zero, cbuf, &m2, 1, 1);
    if (ndrow2 > ndrow1) {
      const int rest = m2 - m1;
      dgemm_("N", "T", &rest, &m1, &kk, &one, l1 + ndrow1, &ld, l1, &ld, &zero, cbuf + ndrow1, &m2, 1, 1);
    }
    rel_.resize(static_cast<std::size_t>(ndrow2));
    for (Long i = 0; i < ndrow2; ++i) rel_[static_cast<std::size_t>(i)] = map_[static_cast<std::size_t>(ls_[p1 + i])];
    for (Long j = 0; j < ndrow1; ++j) {
      double* target = block + rel_[static_cast<std::size_t>(j)] * nsrow;
      const double* cj = cbuf + j * ndrow2;
      for (Long i = j; i < ndrow2; ++i) target[rel_[static_cast<std::size_t>(i)]] -= cj[i];
    }
    lpos_[dsn] = p2 - pdi;
    if (p2 < pend) link(dsn, ls_[p2]);
  }

  std::size_t n_;
  Long nsuper_ = 0;
  std::vector<Long> super_, pi_, px_, ls_, perm_, super_of_, map_, head_, next_, lpos_, rel_;
  std::vector<std::size_t> plan_start_, dest_, diag_;
  std::vector<double> coef_, lx_, y_, tmp_, c_;
  double analyse_s_ = 0.0;
};

}  // namespace

std::unique_ptr<LpSolver::Factor> make_lp_factor_supernodal(const CscMatrix& e) {
  return std::make_unique<SupernodalFactor>(e);
}

}  // namespace jamkit::solvers
