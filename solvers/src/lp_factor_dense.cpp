// Dense backend of LpSolver's normal equations: LAPACK's Cholesky (dpotrf) of E D E^T + delta I
// (small systems, and the reference the CHOLMOD backend is tested against). The product is one
// dgemm of (E D) with E^T; Eigen's dense matrix holds the blocks column-major for LAPACK.
#include <Eigen/Core>

#include "lapack.hpp"
#include "lp_factor.hpp"

namespace jamkit::solvers {
namespace {

class DenseFactor final : public LpSolver::Factor {
 public:
  explicit DenseFactor(const CscMatrix& e)
      : n_(lapack::dim(e.rows, "LP normal equations")), k_(lapack::dim(e.cols, "LP columns")),
        e_(Eigen::MatrixXd::Zero(e.rows, e.cols)), ed_(e.rows, e.cols), m_(e.rows, e.rows) {
    for (std::int64_t c = 0; c < e.cols; ++c)
      for (auto k = e.col_start[static_cast<std::size_t>(c)]; k < e.col_start[static_cast<std::size_t>(c) + 1]; ++k)
        e_(e.row_index[static_cast<std::size_t>(k)], c) = e.value[static_cast<std::size_t>(k)];
  }
  bool factorize(std::span<const double> d, double delta) override {
    if (n_ == 0) return true;
    for (int c = 0; c < k_; ++c) ed_.col(c) = e_.col(c) * d[static_cast<std::size_t>(c)];
    const double one = 1.0, zero = 0.0;
    const int ld = n_;
    if (k_ > 0) {
      dgemm_("N", "T", &n_, &n_, &k_, &one, ed_.data(), &ld, e_.data(), &ld, &zero, m_.data(), &ld, 1, 1);
    } else {
      m_.setZero();
    }
    for (int i = 0; i < n_; ++i) m_(i, i) += delta;
    int info = 0;
    dpotrf_("L", &n_, m_.data(), &ld, &info, 1);
    return info == 0;
  }
  void solve(std::span<double> rhs) override {
    if (n_ == 0) return;
    const int one = 1;
    int info = 0;
    dpotrs_("L", &n_, &one, m_.data(), &n_, rhs.data(), &n_, &info, 1);
  }
  double analyse_s() const override { return 0.0; }

 private:
  int n_, k_;
  Eigen::MatrixXd e_, ed_;  // E, and E D
  Eigen::MatrixXd m_;       // E D E^T + delta I, then its Cholesky factor (lower)
};

}  // namespace

std::unique_ptr<LpSolver::Factor> make_lp_factor_dense(const CscMatrix& e) { return std::make_unique<DenseFactor>(e); }

}  // namespace jamkit::solvers
