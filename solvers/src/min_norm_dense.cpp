// Dense backend of solvers::solve_min_norm: LAPACK's dgelsd (SVD by divide and conquer) gives
// the minimum-norm least-squares solution directly, dependent rows or not; singular values below
// max(m, n) eps s_max count as zero (numpy's lstsq rule). The reference for the CHOLMOD backend
// on small systems; O(m n min(m, n)) time.
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>

#include "jamkit/solvers/min_norm.hpp"
#include "lapack.hpp"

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
    const int mi = lapack::dim(m, "min-norm rows"), ni = lapack::dim(n, "min-norm columns");
    const int nrhs = 1, ldb = std::max(mi, ni);
    // b holds r on entry (m rows) and x on exit (n rows).
    std::vector<double> b(static_cast<std::size_t>(ldb), 0.0);
    std::copy(r.begin(), r.begin() + m, b.begin());
    std::vector<double> s(static_cast<std::size_t>(std::min(mi, ni)));
    const double rcond = static_cast<double>(ldb) * std::numeric_limits<double>::epsilon();
    int rank = 0, lwork = -1, info = 0, iwork_query = 0;
    double query = 0.0;
    dgelsd_(&mi, &ni, &nrhs, d.data(), &mi, b.data(), &ldb, s.data(), &rcond, &rank, &query, &lwork, &iwork_query,
            &info);
    lwork = lapack::workspace(query);
    std::vector<double> work(static_cast<std::size_t>(lwork));
    std::vector<int> iwork(static_cast<std::size_t>(std::max(iwork_query, 1)));
    dgelsd_(&mi, &ni, &nrhs, d.data(), &mi, b.data(), &ldb, s.data(), &rcond, &rank, work.data(), &lwork,
            iwork.data(), &info);
    if (info != 0) throw std::runtime_error("dense minimum-norm solve (LAPACK dgelsd) did not converge: info = " + std::to_string(info));
    rep.factorize_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::copy(b.begin(), b.begin() + n, rep.x.begin());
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
