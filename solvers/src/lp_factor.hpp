// Private to solvers/src: the factorization behind LpSolver, E diag(d) E^T + delta I = L L^T,
// one implementation per library (lp_factor_cholmod.cpp, lp_factor_dense.cpp).
#pragma once

#include <memory>
#include <span>

#include "jamkit/solvers/linear_program.hpp"

namespace jamkit::solvers {

struct LpSolver::Factor {
  virtual ~Factor() = default;
  // false if the matrix is not numerically positive definite at this delta.
  virtual bool factorize(std::span<const double> d, double delta) = 0;
  virtual void solve(std::span<double> rhs) = 0;  // in place: rhs <- (E D E^T + delta I)^-1 rhs
  virtual double analyse_s() const = 0;
};

std::unique_ptr<LpSolver::Factor> make_lp_factor_supernodal(const CscMatrix& e);
std::unique_ptr<LpSolver::Factor> make_lp_factor_cholmod(const CscMatrix& e);
std::unique_ptr<LpSolver::Factor> make_lp_factor_dense(const CscMatrix& e);

}  // namespace jamkit::solvers
