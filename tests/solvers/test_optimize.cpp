// Ipopt backend: LPs, a QP and a smooth NLP with known optima; infeasible and invalid programs
// come back as statuses, not exceptions.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamkit/solvers/optimize.hpp"

using namespace jamkit;
using solvers::OptimizeStatus;

TEST_CASE("a two-variable LP reaches the vertex computed by hand", "[unit][known-answer]") {
  // min x + y  s.t. x + 2y >= 2, 3x + y >= 3, x, y >= 0. Vertices: (0, 3) -> 3, (2, 0) -> 2, and
  // the intersection x + 2y = 2, 3x + y = 3 -> x = 4/5, y = 3/5 -> 7/5 (the minimum).
  solvers::Program p;
  p.n_variables = 2;
  p.linear = {1.0, 1.0};
  p.lower = {0.0, 0.0};
  p.upper = {solvers::kInf, solvers::kInf};
  p.constraints = solvers::SparseMatrix(2, 2);
  p.constraints.add(0, 0, 1.0), p.constraints.add(0, 1, 2.0);
  p.constraints.add(1, 0, 3.0), p.constraints.add(1, 1, 1.0);
  p.constraint_lower = {2.0, 3.0};
  p.constraint_upper = {solvers::kInf, solvers::kInf};
  const auto r = solvers::optimize(p, {});
  REQUIRE(r.status == OptimizeStatus::optimal);
  CHECK(r.objective == Approx(1.4).epsilon(1e-7));
  CHECK(r.x[0] == Approx(0.8).epsilon(1e-6));
  CHECK(r.x[1] == Approx(0.6).epsilon(1e-6));
  CHECK(r.iterations > 0);
  CHECK(r.constraint_violation < 1e-7);  // Ipopt relaxes bounds by 1e-8 relative (bound_relax_factor)
  CHECK(r.seconds >= 0.0);
}

TEST_CASE("a diagonal QP projects a point onto a hyperplane", "[unit][known-answer]") {
  // min 1/2 |x - a|^2 s.t. sum x = 1, a = (1, 2, 3): x = a - (sum a - 1)/3 = a - 5/3.
  solvers::Program p;
  p.n_variables = 3;
  p.quadratic_diagonal = {1.0, 1.0, 1.0};
  p.linear = {-1.0, -2.0, -3.0};
  p.constraints = solvers::SparseMatrix(1, 3);
  for (int k = 0; k < 3; ++k) p.constraints.add(0, k, 1.0);
  p.constraint_lower = p.constraint_upper = {1.0};
  const auto r = solvers::optimize(p, {});
  REQUIRE(r.status == OptimizeStatus::optimal);
  for (int k = 0; k < 3; ++k) CHECK(r.x[static_cast<std::size_t>(k)] == Approx(k + 1 - 5.0 / 3.0).epsilon(1e-7));
}

TEST_CASE("a smooth nonlinear objective uses the callback and L-BFGS", "[unit][known-answer]") {
  // min exp(x0) + exp(x1) s.t. x0 + x1 = 1: by symmetry and convexity x = (1/2, 1/2).
  solvers::Program p;
  p.n_variables = 2;
  p.objective = [](std::span<const double> x) { return std::exp(x[0]) + std::exp(x[1]); };
  p.gradient = [](std::span<const double> x, std::span<double> g) { g[0] = std::exp(x[0]), g[1] = std::exp(x[1]); };
  p.constraints = solvers::SparseMatrix(1, 2);
  p.constraints.add(0, 0, 1.0), p.constraints.add(0, 1, 1.0);
  p.constraint_lower = p.constraint_upper = {1.0};
  const auto r = solvers::optimize(p, {});
  REQUIRE(r.status == OptimizeStatus::optimal);
  CHECK(r.x[0] == Approx(0.5).epsilon(1e-6));
  CHECK(r.objective == Approx(2.0 * std::exp(0.5)).epsilon(1e-8));
}

TEST_CASE("an infeasible LP is reported infeasible", "[unit][known-answer]") {
  // x, y >= 0 and x + y = -1: no point.
  solvers::Program p;
  p.n_variables = 2;
  p.linear = {1.0, 0.0};
  p.lower = {0.0, 0.0};
  p.constraints = solvers::SparseMatrix(1, 2);
  p.constraints.add(0, 0, 1.0), p.constraints.add(0, 1, 1.0);
  p.constraint_lower = p.constraint_upper = {-1.0};
  const auto r = solvers::optimize(p, {});
  CHECK(r.status == OptimizeStatus::infeasible);
  CHECK(r.library_status == "Infeasible_Problem_Detected");
}

TEST_CASE("an inconsistent program is invalid and Ipopt is not called", "[unit]") {
  solvers::Program p;
  p.n_variables = 2;
  p.lower = {1.0, 0.0};
  p.upper = {0.0, 1.0};  // crossed bounds on x0
  const auto r = solvers::optimize(p, {});
  CHECK(r.status == OptimizeStatus::invalid_problem);
  CHECK(r.iterations == -1);
}

TEST_CASE("a warm start from the solution converges in few iterations", "[unit]") {
  solvers::Program p;
  p.n_variables = 2;
  p.linear = {1.0, 1.0};
  p.lower = {0.0, 0.0};
  p.constraints = solvers::SparseMatrix(2, 2);
  p.constraints.add(0, 0, 1.0), p.constraints.add(0, 1, 2.0);
  p.constraints.add(1, 0, 3.0), p.constraints.add(1, 1, 1.0);
  p.constraint_lower = {2.0, 3.0};
  p.constraint_upper = {solvers::kInf, solvers::kInf};
  const auto cold = solvers::optimize(p, {});
  const auto ws = cold.warm_start();
  const auto warm = solvers::optimize(p, {}, &ws);
  REQUIRE(warm.status == OptimizeStatus::optimal);
  CHECK(warm.objective == Approx(1.4).epsilon(1e-7));
  CHECK(warm.iterations <= cold.iterations);
}

TEST_CASE("optimizer options are validated", "[unit]") {
  solvers::OptimizeOptions o;
  o.tol = 0.0;
  CHECK_THROWS(o.validate());
}
