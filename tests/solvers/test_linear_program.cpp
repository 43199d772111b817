// Standard-form LP interior point (solvers::LpSolver): every body runs over the three
// factorizations of the normal equations (jamkit's supernodal one on CHOLMOD's analysis,
// CHOLMOD's own, dense Eigen), against vertices computed by hand, against Ipopt on random LPs,
// and against each other on a network LP large enough for many supernodes.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "jamkit/core/error.hpp"
#include "jamkit/solvers/linear_program.hpp"
#include "jamkit/solvers/optimize.hpp"

using namespace jamkit;
using solvers::LpBackend;
using solvers::OptimizeStatus;

namespace {

struct Supernodal { static constexpr LpBackend backend = LpBackend::supernodal; };
struct Cholmod { static constexpr LpBackend backend = LpBackend::cholmod; };
struct Dense { static constexpr LpBackend backend = LpBackend::dense; };

solvers::LpOptions options(LpBackend b) {
  solvers::LpOptions o;
  o.backend = b;
  o.tol = 1e-10;
  return o;
}

double lcg(std::uint64_t& s) {  // uniform in [-0.5, 0.5)
  s = s * 6364136223846793005ull + 1442695040888963407ull;
  return static_cast<double>(s >> 11) * 0x1.0p-53 - 0.5;
}

}  // namespace

TEMPLATE_TEST_CASE("a two-variable LP with slacks reaches the vertex computed by hand", "[unit][known-answer]", Supernodal, Cholmod, Dense) {
  // min -x1 - x2  s.t.  x1 + 2 x2 + x3 = 4,  3 x1 + x2 + x4 = 6,  x >= 0.
  // Both inequalities bind at the optimum: x1 = 8/5, x2 = 6/5, objective -14/5.
  solvers::SparseMatrix e(2, 4);
  e.add(0, 0, 1.0), e.add(0, 1, 2.0), e.add(0, 2, 1.0);
  e.add(1, 0, 3.0), e.add(1, 1, 1.0), e.add(1, 3, 1.0);
  solvers::LpSolver lp(e, {4.0, 6.0}, options(TestType::backend));
  const solvers::LpReport r = lp.solve(std::vector<double>{-1.0, -1.0, 0.0, 0.0});
  REQUIRE(r.status == OptimizeStatus::optimal);
  CHECK(r.x[0] == Approx(1.6).margin(1e-8));
  CHECK(r.x[1] == Approx(1.2).margin(1e-8));
  CHECK(r.x[2] == Approx(0.0).margin(1e-8));
  CHECK(r.x[3] == Approx(0.0).margin(1e-8));
  CHECK(r.objective == Approx(-2.8).margin(1e-8));
  CHECK(r.dual_objective == Approx(-2.8).margin(1e-8));
  // Dual: y = (-2/5, -1/5) solves E_B^T y = c_B for the basis {x1, x2}.
  CHECK(r.y[0] == Approx(-0.4).margin(1e-7));
  CHECK(r.y[1] == Approx(-0.2).margin(1e-7));
  // A second objective over the same feasible set (the analysis is reused): max x3 = 4 at x = (0,0,4,6).
  const solvers::LpReport r2 = lp.solve(std::vector<double>{0.0, 0.0, -1.0, 0.0});
  REQUIRE(r2.status == OptimizeStatus::optimal);
  CHECK(r2.objective == Approx(-4.0).margin(1e-8));
}

TEMPLATE_TEST_CASE("random feasible LPs agree with Ipopt", "[unit][property]", Supernodal, Cholmod, Dense) {
  // E random sparse 6 x 14 with a unit block (full row rank), b = E x0 for x0 > 0 (feasible),
  // c >= 0 plus a random part in E's row space (bounded below on the feasible set).
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    std::uint64_t s = seed;
    const int m = 6, n = 14;
    solvers::SparseMatrix e(m, n);
    for (int i = 0; i < m; ++i) {
      e.add(i, i, 1.0);
      for (int j = m; j < n; ++j)
        if (lcg(s) > 0.1) e.add(i, j, lcg(s));
    }
    std::vector<double> x0(n), c(n);
    for (auto& v : x0) v = 1.0 + lcg(s);
    for (auto& v : c) v = 0.6 + lcg(s);  // c > 0: the objective is bounded below by 0
    const std::vector<double> b = e.multiply(x0);
    solvers::LpSolver lp(e, b, options(TestType::backend));
    const solvers::LpReport r = lp.solve(c);
    REQUIRE(r.status == OptimizeStatus::optimal);
    solvers::Program p;
    p.n_variables = n;
    p.linear = c;
    p.lower.assign(n, 0.0);
    p.constraints = e;
    p.constraint_lower = p.constraint_upper = b;
    solvers::OptimizeOptions io;
    io.tol = 1e-10;
    const solvers::OptimizeReport ref = solvers::optimize(p, io);
    REQUIRE(ref.status == OptimizeStatus::optimal);
    CHECK(r.objective == Approx(ref.objective).epsilon(1e-7));
    const std::vector<double> ex = e.multiply(r.x);
    for (int i = 0; i < m; ++i) CHECK(ex[static_cast<std::size_t>(i)] == Approx(b[static_cast<std::size_t>(i)]).margin(1e-9));
    for (double v : r.x) CHECK(v >= 0.0);
  }
}

TEMPLATE_TEST_CASE("duplicate and zero columns do not break the normal equations", "[unit][known-answer]", Supernodal, Cholmod, Dense) {
  // Columns 0 and 1 are equal (a degenerate face), column 3 is empty: E D E^T is still
  // positive definite. min x0 + 2 x1 + x2 - 0 x3 s.t. x0 + x1 + x2 = 1, x0 + x1 - x2 = 0:
  // x2 = 1/2 and x0 + x1 = 1/2 with x1 = 0 (dearer): objective 1.
  solvers::SparseMatrix e(2, 4);
  e.add(0, 0, 1.0), e.add(0, 1, 1.0), e.add(0, 2, 1.0);
  e.add(1, 0, 1.0), e.add(1, 1, 1.0), e.add(1, 2, -1.0);
  solvers::LpSolver lp(e, {1.0, 0.0}, options(TestType::backend));
  const solvers::LpReport r = lp.solve(std::vector<double>{1.0, 2.0, 1.0, 0.5});
  REQUIRE(r.status == OptimizeStatus::optimal);
  CHECK(r.objective == Approx(1.0).margin(1e-8));
  CHECK(r.x[0] == Approx(0.5).margin(1e-7));
  CHECK(r.x[1] == Approx(0.0).margin(1e-7));
  CHECK(r.x[3] == Approx(0.0).margin(1e-7));  // c_3 > 0 and unconstrained by E: at its bound
}

TEMPLATE_TEST_CASE("an infeasible LP is reported infeasible", "[unit][known-answer]", Supernodal, Cholmod, Dense) {
  // x0 + x1 = -1 with x >= 0 has no solution.
  solvers::SparseMatrix e(1, 2);
  e.add(0, 0, 1.0), e.add(0, 1, 1.0);
  solvers::LpSolver lp(e, {-1.0}, options(TestType::backend));
  const solvers::LpReport r = lp.solve(std::vector<double>{1.0, 1.0});
  CHECK(r.status == OptimizeStatus::infeasible);
}

TEMPLATE_TEST_CASE("an unbounded LP is reported unbounded", "[unit][known-answer]", Supernodal, Cholmod, Dense) {
  // min -x0 s.t. x0 - x1 = 0: the ray x0 = x1 -> infinity.
  solvers::SparseMatrix e(1, 2);
  e.add(0, 0, 1.0), e.add(0, 1, -1.0);
  solvers::LpSolver lp(e, {0.0}, options(TestType::backend));
  const solvers::LpReport r = lp.solve(std::vector<double>{-1.0, 0.0});
  CHECK(r.status == OptimizeStatus::unbounded);
}

TEST_CASE("a network LP with a dense row: the three factorizations reach the same optimum", "[unit][property]") {
  // Shaped like the admissible-force LPs: 3 rows per node of a 14 x 14 periodic grid, 2 columns
  // per bond touching the 6 rows of its two nodes, one dense row with positive entries in every
  // column (the pressure), b = E x0 with x0 > 0. The supernodal factorization then has hundreds
  // of supernodes with descendant updates, off-diagonal blocks and a dense last supernode.
  const int side = 14, nodes = side * side, m = 3 * nodes + 1;
  std::uint64_t s = 7;
  std::vector<std::array<int, 2>> bonds;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int a = i * side + j;
      bonds.push_back({a, i * side + (j + 1) % side});
      bonds.push_back({a, ((i + 1) % side) * side + j});
      bonds.push_back({a, ((i + 1) % side) * side + (j + 1) % side});
    }
  const int n = 2 * static_cast<int>(bonds.size());
  solvers::SparseMatrix e(m, n);
  for (std::size_t k = 0; k < bonds.size(); ++k)
    for (int half = 0; half < 2; ++half) {
      const int col = 2 * static_cast<int>(k) + half;
      for (int node : bonds[k])
        for (int r = 0; r < 3; ++r) e.add(3 * node + r, col, lcg(s));
      e.add(m - 1, col, 0.75 + lcg(s));
    }
  std::vector<double> x0(static_cast<std::size_t>(n)), c_min(static_cast<std::size_t>(n)), c_max(static_cast<std::size_t>(n), 0.0);
  for (auto& v : x0) v = 1.0 + lcg(s);
  for (auto& v : c_min) v = 0.6 + lcg(s);
  c_max[17] = -1.0;  // max x_17: bounded by the dense row
  const std::vector<double> b = e.multiply(x0);
  std::vector<double> objectives;
  for (LpBackend backend : {LpBackend::supernodal, LpBackend::cholmod, LpBackend::dense}) {
    CAPTURE(solvers::to_string(backend));
    solvers::LpOptions o = options(backend);
    o.tol = 1e-7;  // at 1e-9 the max LP stalls near 1e-8 with every factorization alike (degenerate vertex)
    solvers::LpSolver lp(e, b, o);
    for (const auto* c : {&c_min, &c_max}) {
      const solvers::LpReport r = lp.solve(*c);
      REQUIRE(r.status == OptimizeStatus::optimal);
      const std::vector<double> ex = e.multiply(r.x);
      for (int i = 0; i < m; ++i) CHECK(ex[static_cast<std::size_t>(i)] == Approx(b[static_cast<std::size_t>(i)]).margin(1e-5));
      for (double v : r.x) CHECK(v >= 0.0);
      CHECK(r.objective == Approx(r.dual_objective).epsilon(1e-7));
      objectives.push_back(r.objective);
    }
  }
  REQUIRE(objectives.size() == 6);
  CHECK(objectives[1] < -1.5);  // x_17 can exceed its value in x0 (< 1.5): the LP is not trivial
  for (std::size_t k = 2; k < 6; ++k) CHECK(objectives[k] == Approx(objectives[k % 2]).epsilon(1e-7));
}

TEST_CASE("LP inputs and options are validated", "[unit]") {
  solvers::SparseMatrix e(1, 2);
  e.add(0, 0, 1.0);
  CHECK_THROWS_AS(solvers::LpSolver(e, {1.0, 2.0}, {}), core::InputError);  // b has 2 rows
  solvers::SparseMatrix tall(3, 2);
  CHECK_THROWS_AS(solvers::LpSolver(tall, {0.0, 0.0, 0.0}, {}), core::InputError);
  solvers::LpOptions bad;
  bad.tol = 0.0;
  CHECK_THROWS_AS(bad.validate(), core::InputError);
  solvers::LpSolver lp(e, {1.0}, {});
  CHECK(lp.solve(std::vector<double>{1.0}).status == OptimizeStatus::invalid_problem);  // c too short
  CHECK(lp.solve(std::vector<double>{1.0, std::nan("")}).status == OptimizeStatus::invalid_problem);
}
