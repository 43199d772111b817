// CHOLMOD backend of LpSolver's normal equations. CHOLMOD factors A A^T + beta I given an
// unsymmetric A; with A = E D^(1/2) (E's columns scaled) that is E D E^T + delta I, so the
// product is never formed. The analysis (fill-reducing ordering, supernodal structure) depends
// only on E's pattern and is done once; each factorize() is numeric only.
#include <dlfcn.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "cholmod_support.hpp"
#include "lp_factor.hpp"

namespace jamkit::solvers {
namespace {

class CholmodFactor final : public LpSolver::Factor {
 public:
  explicit CholmodFactor(const CscMatrix& e) {
    const auto t0 = std::chrono::steady_clock::now();
    e_ = detail::to_cholmod(e, &c_.cc);
    scaled_ = detail::to_cholmod(e, &c_.cc);
    nnz_ = static_cast<std::size_t>(e.nnz());
    values_.assign(e.value.begin(), e.value.end());
    col_.resize(nnz_);
    for (std::int64_t c = 0; c < e.cols; ++c)
      for (auto k = e.col_start[static_cast<std::size_t>(c)]; k < e.col_start[static_cast<std::size_t>(c) + 1]; ++k)
        col_[static_cast<std::size_t>(k)] = static_cast<std::size_t>(c);
    c_.cc.supernodal = CHOLMOD_SUPERNODAL;
    detail::relax_supernodes(&c_.cc);
    l_ = cholmod_l_analyze(e_, &c_.cc);
    if (!l_) throw std::runtime_error("cholmod_l_analyze failed: status " + std::to_string(c_.cc.status));
    rhs_ = cholmod_l_allocate_dense(static_cast<size_t>(e.rows), 1, static_cast<size_t>(e.rows), CHOLMOD_REAL, &c_.cc);
    if (!rhs_) throw std::runtime_error("cholmod_l_allocate_dense failed (out of memory?)");
    analyse_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  ~CholmodFactor() override {
    cholmod_l_free_dense(&rhs_, &c_.cc);
    cholmod_l_free_factor(&l_, &c_.cc);
    cholmod_l_free_sparse(&scaled_, &c_.cc);
    cholmod_l_free_sparse(&e_, &c_.cc);
  }
  CholmodFactor(const CholmodFactor&) = delete;
  CholmodFactor& operator=(const CholmodFactor&) = delete;

  bool factorize(std::span<const double> d, double delta) override {
    auto* x = static_cast<double*>(scaled_->x);
    for (std::size_t k = 0; k < nnz_; ++k) x[k] = values_[k] * std::sqrt(d[col_[k]]);
    double beta[2] = {delta, 0.0};
    c_.cc.quick_return_if_not_posdef = 1;
    const int ok = cholmod_l_factorize_p(scaled_, beta, nullptr, 0, l_, &c_.cc);
    return ok && c_.cc.status == CHOLMOD_OK && l_->minor == l_->n;
  }
  void solve(std::span<double> rhs) override {
    auto* b = static_cast<double*>(rhs_->x);
    for (std::size_t i = 0; i < rhs.size(); ++i) b[i] = rhs[i];
    cholmod_dense* y = cholmod_l_solve(CHOLMOD_A, l_, rhs_, &c_.cc);
    if (!y) throw std::runtime_error("cholmod_l_solve failed: status " + std::to_string(c_.cc.status));
    const auto* yv = static_cast<const double*>(y->x);
    for (std::size_t i = 0; i < rhs.size(); ++i) rhs[i] = yv[i];
    cholmod_l_free_dense(&y, &c_.cc);
  }
  double analyse_s() const override { return analyse_s_; }

 private:
  detail::CholmodCommon c_;
  cholmod_sparse* e_ = nullptr;
  cholmod_sparse* scaled_ = nullptr;
  cholmod_factor* l_ = nullptr;
  cholmod_dense* rhs_ = nullptr;
  std::size_t nnz_ = 0;
  std::vector<double> values_;
  std::vector<std::size_t> col_;
  double analyse_s_ = 0.0;
};

}  // namespace

int set_blas_threads(int n) {
  using Set = void (*)(int);
  using Get = int (*)();
  auto set = reinterpret_cast<Set>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  auto get = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (!set || !get) return -1;
  const int previous = get();
  set(n);
  return previous;
}

std::unique_ptr<LpSolver::Factor> make_lp_factor_cholmod(const CscMatrix& e) { return std::make_unique<CholmodFactor>(e); }

}  // namespace jamkit::solvers
