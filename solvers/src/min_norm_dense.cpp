// Dense Eigen backend of solvers::solve_min_norm: the complete orthogonal decomposition
// E P = Q [T 0; 0 0] Z gives the minimum-norm least-squares solution directly, dependent rows or
// not. The reference for the CHOLMOD backend on small systems; O(m n min(m, n)) time.
#include <Eigen/Dense>

#include <chrono>

#include "jamkit/solvers/min_norm.hpp"

namespace jamkit::solvers {

MinNormReport min_norm_dense(const SparseMatrix& e, std::span<const double> r, const MinNormOptions&) {
  MinNormReport rep;
  rep.backend = to_string(MinNormBackend::dense);
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index m = e.rows(), n = e.cols();
  rep.rhs_norm = norm2(r);
  rep.regularization_used = 0.0;
  rep.refinements = 0;
  rep.x.assign(static_cast<std::size_t>(n), 0.0);
  if (m > 0 && n > 0) {
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(m, n);
    for (const auto& t : e.triplets()) d(t.row, t.col) += t.value;
    const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(d);
    rep.factorize_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Eigen::VectorXd dx = cod.solve(Eigen::Map<const Eigen::VectorXd>(r.data(), m));
    for (Eigen::Index i = 0; i < n; ++i) rep.x[static_cast<std::size_t>(i)] = dx(i);
  } else {
    rep.factorize_s = 0.0;
  }
  std::vector<double> res = e.multiply(rep.x);
  for (std::size_t i = 0; i < res.size(); ++i) res[i] = r[i] - res[i];
  rep.residual_norm = norm2(res);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.solve_s = rep.seconds - rep.factorize_s;
  rep.termination = "ok";
  return rep;
}

}  // namespace jamkit::solvers
