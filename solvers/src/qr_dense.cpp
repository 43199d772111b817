// Dense Eigen backend: rank and null space from the SVD of a dense copy of A. The reference for
// the sparse backend on small systems (every backend runs the same tests: ARCHITECTURE.md, solver backends); O(m n min(m, n)) time, O(m n) memory.
#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <limits>

#include "jamkit/solvers/rank.hpp"

namespace jamkit::solvers {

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
  // Null space of A = the right singular vectors of its zero singular values: V(:, r:n).
  const unsigned flags = opt.null_space ? static_cast<unsigned>(Eigen::ComputeFullV) : 0u;
  Eigen::BDCSVD<Eigen::MatrixXd> svd;
  if (m > 0 && n > 0) svd.compute(d, flags);
  const Eigen::VectorXd sigma = (m > 0 && n > 0) ? Eigen::VectorXd(svd.singularValues()) : Eigen::VectorXd();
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
    // Column-pivoted QR of A^T: its first `rank` pivots are independent rows of A.
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(d.transpose());
    for (Eigen::Index k = 0; k < r.rank; ++k) r.independent_rows.push_back(qr.colsPermutation().indices()(k));
    std::sort(r.independent_rows.begin(), r.independent_rows.end());
  }
  if (opt.null_space) {
    const auto t1 = std::chrono::steady_clock::now();
    const Eigen::Index k = n - r.rank;
    if (static_cast<double>(n) * static_cast<double>(k) * 8.0 > static_cast<double>(opt.max_null_space_bytes)) {
      r.termination = "null_space_too_large";
    } else {
      const Eigen::MatrixXd v = (m > 0 && n > 0) ? Eigen::MatrixXd(svd.matrixV()) : Eigen::MatrixXd::Identity(n, n);
      r.null_space.resize(static_cast<std::size_t>(n * k));
      for (Eigen::Index q = 0; q < k; ++q)
        for (Eigen::Index i = 0; i < n; ++i) r.null_space[static_cast<std::size_t>(q * n + i)] = v(i, r.rank + q);
      r.null_space_columns = k;
    }
    r.null_space_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  return r;
}

}  // namespace jamkit::solvers
