// Dense backend of LpSolver's normal equations: Eigen's LLT of E D E^T + delta I (small systems,
// and the reference the CHOLMOD backend is tested against).
#include <Eigen/Dense>

#include "lp_factor.hpp"

namespace jamkit::solvers {
namespace {

class DenseFactor final : public LpSolver::Factor {
 public:
  explicit DenseFactor(const CscMatrix& e) : e_(Eigen::MatrixXd::Zero(e.rows, e.cols)) {
    for (std::int64_t c = 0; c < e.cols; ++c)
      for (auto k = e.col_start[static_cast<std::size_t>(c)]; k < e.col_start[static_cast<std::size_t>(c) + 1]; ++k)
        e_(e.row_index[static_cast<std::size_t>(k)], c) = e.value[static_cast<std::size_t>(k)];
  }
  bool factorize(std::span<const double> d, double delta) override {
    const Eigen::Map<const Eigen::VectorXd> dv(d.data(), static_cast<Eigen::Index>(d.size()));
    Eigen::MatrixXd m = e_ * dv.asDiagonal() * e_.transpose();
    m.diagonal().array() += delta;
    llt_.compute(m);
    return llt_.info() == Eigen::Success;
  }
  void solve(std::span<double> rhs) override {
    Eigen::Map<Eigen::VectorXd> r(rhs.data(), static_cast<Eigen::Index>(rhs.size()));
    r = llt_.solve(r).eval();
  }
  double analyse_s() const override { return 0.0; }

 private:
  Eigen::MatrixXd e_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace

std::unique_ptr<LpSolver::Factor> make_lp_factor_dense(const CscMatrix& e) { return std::make_unique<DenseFactor>(e); }

}  // namespace jamkit::solvers
