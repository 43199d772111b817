// SuiteSparse SPQR backend: rank, null space and least squares. The only file that includes
// SuiteSparse headers (ARCHITECTURE.md, solver backends).
//
// Rank: SPQR factors A^T E = Q R with Heath's rank detection — a column whose remaining norm is
// below the tolerance is declared dependent and dropped, so R has rank(A) live rows. The null
// space of A is the orthogonal complement of range(A^T) = span Q(:, 0:r), i.e. Q(:, r:n), formed
// by applying Q (Householder form) to the trailing columns of the identity.
#include <SuiteSparseQR.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "cholmod_support.hpp"
#include "jamkit/solvers/rank.hpp"
#include "jamkit/core/timer.hpp"
#include "jamkit/solvers/sparse_least_squares.hpp"

namespace jamkit::solvers {
namespace {

using detail::Long;
using detail::to_cholmod;
using Common = detail::CholmodCommon;

using core::seconds_since;

// SPQR's default threshold, written out so that the report can state it even for matrices
// that SPQR never sees (empty ones): 20 (m + n) eps max_j ||column j||.
double default_tolerance(const CscMatrix& c) {
  double max_norm = 0.0;
  for (std::int64_t j = 0; j < c.cols; ++j) {
    double s = 0.0;
    for (auto k = c.col_start[static_cast<std::size_t>(j)]; k < c.col_start[static_cast<std::size_t>(j) + 1]; ++k)
      s += c.value[static_cast<std::size_t>(k)] * c.value[static_cast<std::size_t>(k)];
    max_norm = std::max(max_norm, std::sqrt(s));
  }
  return 20.0 * static_cast<double>(c.rows + c.cols) * std::numeric_limits<double>::epsilon() * max_norm;
}

}  // namespace

RankReport rank_sparse_qr(const SparseMatrix& a, const RankOptions& opt) {
  RankReport r;
  r.backend = to_string(RankBackend::sparse_qr);
  r.rows = a.rows();
  r.cols = a.cols();
  const auto t0 = std::chrono::steady_clock::now();
  const CscMatrix at = a.transpose().to_csc();  // n x m: its columns are A's rows
  r.nnz = at.nnz();
  const double tol = opt.tolerance >= 0.0 ? opt.tolerance : default_tolerance(at);
  r.tolerance_rule = opt.tolerance >= 0.0 ? "user (absolute column-norm threshold)"
                                          : "default: 20 (m+n) eps max column norm (SPQR)";
  const Long n = a.cols();
  if (at.nnz() == 0) {  // no equation constrains anything: rank 0, null space = everything
    r.rank = 0;
    r.tolerance_used = tol;
    r.factorize_s = seconds_since(t0);
    if (opt.null_space) {
      const auto t1 = std::chrono::steady_clock::now();
      if (static_cast<double>(n) * static_cast<double>(n) * 8.0 > static_cast<double>(opt.max_null_space_bytes)) {
        r.termination = "null_space_too_large";
        return r;
      }
      r.null_space.assign(static_cast<std::size_t>(n * n), 0.0);
      for (Long k = 0; k < n; ++k) r.null_space[static_cast<std::size_t>(k * n + k)] = 1.0;
      r.null_space_columns = n;
      r.null_space_s = seconds_since(t1);
    }
    r.termination = "ok";
    return r;
  }
  Common c;
  cholmod_sparse* A = nullptr;
  cholmod_sparse* R = nullptr;
  cholmod_sparse* H = nullptr;
  cholmod_dense* HTau = nullptr;
  Long* E = nullptr;
  Long* HPinv = nullptr;
  try {
    A = to_cholmod(at, &c.cc);
    Long rank = -1;
    if (opt.null_space)
      rank = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, tol, 0, A, &R, &E, &H, &HPinv, &HTau, &c.cc);
    else
      rank = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, tol, 0, A, &R, &E, &c.cc);
    r.factorize_s = seconds_since(t0);
    if (rank < 0 || c.cc.status < CHOLMOD_OK) {
      r.termination = "failed: SPQR status " + std::to_string(c.cc.status);
    } else {
      r.rank = rank;
      r.tolerance_used = c.cc.SPQR_tol_used;
      r.termination = "ok";
      if (opt.independent_rows) {
        // R is squeezed: a column that Heath's rank detection declared dead has no entry in
        // the next "diagonal" row. The live columns of A^T E — rows E[k] of A — are independent.
        const auto* rp = static_cast<const Long*>(R->p);
        const auto* ri = static_cast<const Long*>(R->i);
        const auto* rx = static_cast<const double*>(R->x);
        Long live = 0;
        for (Long k = 0; k < static_cast<Long>(R->ncol) && live < rank; ++k) {
          bool pivot = false;
          for (Long q = rp[k]; q < rp[k + 1]; ++q)
            if (ri[q] == live && rx[q] != 0.0) pivot = true;
          if (pivot) {
            r.independent_rows.push_back(E ? E[k] : k);
            ++live;
          }
        }
        std::sort(r.independent_rows.begin(), r.independent_rows.end());
      }
      if (opt.null_space) {
        const auto t1 = std::chrono::steady_clock::now();
        const Long k = n - rank;
        if (static_cast<double>(n) * static_cast<double>(k) * 8.0 > static_cast<double>(opt.max_null_space_bytes)) {
          r.termination = "null_space_too_large";
        } else {
          cholmod_dense* X = cholmod_l_zeros(static_cast<size_t>(n), static_cast<size_t>(k), CHOLMOD_REAL, &c.cc);
          auto* xv = static_cast<double*>(X->x);
          for (Long q = 0; q < k; ++q) xv[q * n + rank + q] = 1.0;  // column-major, leading dim n
          cholmod_dense* Y = SuiteSparseQR_qmult<double>(SPQR_QX, H, HTau, HPinv, X, &c.cc);
          if (Y) {
            const auto* yv = static_cast<const double*>(Y->x);
            r.null_space.assign(yv, yv + n * k);
            r.null_space_columns = k;
            cholmod_l_free_dense(&Y, &c.cc);
          } else {
            r.termination = "failed: SPQR qmult status " + std::to_string(c.cc.status);
          }
          cholmod_l_free_dense(&X, &c.cc);
        }
        r.null_space_s = seconds_since(t1);
      }
    }
  } catch (const std::exception& e) {
    r.termination = std::string("failed: ") + e.what();
  }
  cholmod_l_free_sparse(&A, &c.cc);
  cholmod_l_free_sparse(&R, &c.cc);
  cholmod_l_free_sparse(&H, &c.cc);
  cholmod_l_free_dense(&HTau, &c.cc);
  if (E) cholmod_l_free(static_cast<size_t>(at.cols), sizeof(Long), E, &c.cc);  // size: columns of A^T
  if (HPinv) cholmod_l_free(static_cast<size_t>(n), sizeof(Long), HPinv, &c.cc);  // size: rows of A^T
  return r;
}

LeastSquaresReport solve_sparse_least_squares(const SparseMatrix& a, std::span<const double> b,
                                              const LeastSquaresOptions& opt) {
  LeastSquaresReport r;
  const auto t0 = std::chrono::steady_clock::now();
  const CscMatrix csc = a.to_csc();
  const double tol = opt.tolerance >= 0.0 ? opt.tolerance : default_tolerance(csc);
  if (csc.nnz() == 0) {
    r.x.assign(static_cast<std::size_t>(a.cols()), 0.0);
    r.rank = 0;
    r.tolerance_used = tol;
    r.residual_norm = norm2(b);
    r.seconds = seconds_since(t0);
    r.termination = "ok";
    return r;
  }
  Common c;
  cholmod_sparse* A = nullptr;
  cholmod_dense* B = nullptr;
  cholmod_dense* X = nullptr;
  try {
    A = to_cholmod(csc, &c.cc);
    B = cholmod_l_allocate_dense(static_cast<size_t>(a.rows()), 1, static_cast<size_t>(a.rows()), CHOLMOD_REAL, &c.cc);
    std::copy(b.begin(), b.end(), static_cast<double*>(B->x));
    X = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, tol, A, B, &c.cc);
    if (!X || c.cc.status < CHOLMOD_OK) {
      r.termination = "failed: SPQR status " + std::to_string(c.cc.status);
    } else {
      const auto* xv = static_cast<const double*>(X->x);
      r.x.assign(xv, xv + a.cols());
      r.rank = c.cc.SPQR_istat[4];  // estimated rank of A
      r.tolerance_used = c.cc.SPQR_tol_used;
      std::vector<double> res = a.multiply(r.x);
      for (std::size_t k = 0; k < res.size(); ++k) res[k] -= b[k];
      r.residual_norm = norm2(res);
      r.termination = "ok";
    }
  } catch (const std::exception& e) {
    r.termination = std::string("failed: ") + e.what();
  }
  cholmod_l_free_sparse(&A, &c.cc);
  cholmod_l_free_dense(&B, &c.cc);
  cholmod_l_free_dense(&X, &c.cc);
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace jamkit::solvers
