// Dense backend: rank and null space from the SVD of a dense copy of A (LAPACK dgesvd), the
// independent rows from a column-pivoted QR of A^T (dgeqp3). The reference for the sparse
// backend on small systems (every backend runs the same tests: ARCHITECTURE.md, solver
// backends); O(m n min(m, n)) time, O(m n) memory (n^2 more for the null space).
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

#include "jamkit/solvers/rank.hpp"
#include "lapack.hpp"

namespace jamkit::solvers {
namespace {

// Singular values of d (m x n, overwritten) in non-increasing order, and V^T (n x n) if asked.
Eigen::VectorXd singular_values(Eigen::MatrixXd& d, Eigen::MatrixXd* vt) {
  const int m = lapack::dim(d.rows(), "dense SVD rows"), n = lapack::dim(d.cols(), "dense SVD columns");
  Eigen::VectorXd s(std::min(m, n));
  const char jobvt = vt != nullptr ? 'A' : 'N';
  if (vt != nullptr) vt->resize(n, n);
  double* vt_data = vt != nullptr ? vt->data() : s.data();
  const int ldu = 1, ldvt = vt != nullptr ? n : 1;
  double u_unused = 0.0, query = 0.0;
  int lwork = -1, info = 0;
  dgesvd_("N", &jobvt, &m, &n, d.data(), &m, s.data(), &u_unused, &ldu, vt_data, &ldvt, &query, &lwork, &info, 1, 1);
  lwork = lapack::workspace(query);
  std::vector<double> work(static_cast<std::size_t>(lwork));
  dgesvd_("N", &jobvt, &m, &n, d.data(), &m, s.data(), &u_unused, &ldu, vt_data, &ldvt, work.data(), &lwork, &info,
          1, 1);
  if (info != 0) throw std::runtime_error("dense SVD (LAPACK dgesvd) did not converge: info = " + std::to_string(info));
  return s;
}

// Column-pivoted QR of t (overwritten): the original column index at each pivot position.
std::vector<std::int64_t> pivots(Eigen::MatrixXd& t) {
  const int m = lapack::dim(t.rows(), "dense QR rows"), n = lapack::dim(t.cols(), "dense QR columns");
  std::vector<int> jpvt(static_cast<std::size_t>(n), 0);  // 0: every column free to move
  std::vector<double> tau(static_cast<std::size_t>(std::min(m, n)) + 1);
  double query = 0.0;
  int lwork = -1, info = 0;
  dgeqp3_(&m, &n, t.data(), &m, jpvt.data(), tau.data(), &query, &lwork, &info);
  lwork = lapack::workspace(query);
  std::vector<double> work(static_cast<std::size_t>(lwork));
  dgeqp3_(&m, &n, t.data(), &m, jpvt.data(), tau.data(), work.data(), &lwork, &info);
  std::vector<std::int64_t> p(jpvt.size());
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = jpvt[k] - 1;
  return p;
}

}  // namespace

RankReport rank_dense_svd(const SparseMatrix& a, const RankOptions& opt) {
  RankReport r;
  r.backend = to_string(RankBackend::dense_svd);
  r.rows = a.rows();
  r.cols = a.cols();
  r.nnz = a.to_csc().nnz();
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index m = a.rows(), n = a.cols();
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(m, n);
  for (const auto& e : a.triplets()) d(e.row, e.col) += e.value;
  // Column-pivoted QR of A^T (below) needs A itself: the SVD overwrites d.
  Eigen::MatrixXd dt;
  if (opt.independent_rows && m > 0 && n > 0) dt = d.transpose();
  // Null space of A = the right singular vectors of its zero singular values: V(:, r:n).
  Eigen::MatrixXd vt;
  const Eigen::VectorXd sigma =
      (m > 0 && n > 0) ? singular_values(d, opt.null_space ? &vt : nullptr) : Eigen::VectorXd();
  const double sigma_max = sigma.size() > 0 ? sigma(0) : 0.0;
  const double tol = opt.tolerance >= 0.0
                         ? opt.tolerance
                         : static_cast<double>(std::max(m, n)) * std::numeric_limits<double>::epsilon() * sigma_max;
  r.tolerance_used = tol;
  r.tolerance_rule = opt.tolerance >= 0.0 ? "user (absolute singular-value threshold)"
                                          : "default: max(m,n) eps sigma_max (numpy matrix_rank)";
  r.rank = 0;
  // A zero matrix has rank 0 at any tolerance (sigma = 0 is never above a zero threshold).
  for (Eigen::Index k = 0; k < sigma.size(); ++k)
    if (sigma(k) > tol) ++r.rank;
  r.factorize_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.termination = "ok";
  if (opt.independent_rows && m > 0 && n > 0) {
    // Its first `rank` pivots are independent rows of A.
    const std::vector<std::int64_t> p = pivots(dt);
    r.independent_rows.assign(p.begin(), p.begin() + r.rank);
    std::sort(r.independent_rows.begin(), r.independent_rows.end());
  }
  if (opt.null_space) {
    const auto t1 = std::chrono::steady_clock::now();
    const Eigen::Index k = n - r.rank;
    if (static_cast<double>(n) * static_cast<double>(k) * 8.0 > static_cast<double>(opt.max_null_space_bytes)) {
      r.termination = "null_space_too_large";
    } else {
      // Column q of the basis is row rank + q of V^T (V = I for an empty A).
      r.null_space.resize(static_cast<std::size_t>(n * k));
      for (Eigen::Index q = 0; q < k; ++q)
        for (Eigen::Index i = 0; i < n; ++i)
          r.null_space[static_cast<std::size_t>(q * n + i)] =
              (m > 0 && n > 0) ? vt(r.rank + q, i) : (i == r.rank + q ? 1.0 : 0.0);
      r.null_space_columns = k;
    }
    r.null_space_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  return r;
}

}  // namespace jamkit::solvers
