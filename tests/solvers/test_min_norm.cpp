// Minimum-norm correction backends: every body runs over CHOLMOD and the dense COD, checked
// against hand computations and an independent Cholesky of E E^T written out here.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "jamkit/core/error.hpp"
#include "jamkit/solvers/min_norm.hpp"

using namespace jamkit;
using solvers::MinNormBackend;

namespace {

struct Cholmod { static constexpr MinNormBackend backend = MinNormBackend::cholmod; };
struct Dense { static constexpr MinNormBackend backend = MinNormBackend::dense; };

solvers::MinNormReport min_norm(const solvers::SparseMatrix& e, const std::vector<double>& r, MinNormBackend b) {
  solvers::MinNormOptions o;
  o.backend = b;
  return solvers::solve_min_norm(e, r, o);
}

// Random sparse m x n matrix (about 30% nonzero), with a unit diagonal so that rank = m <= n.
solvers::SparseMatrix random_wide(int m, int n, std::uint64_t seed) {
  std::uint64_t s = seed;
  auto next = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53 - 0.5;
  };
  solvers::SparseMatrix e(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      const double v = (i == j ? 2.0 : 0.0) + (next() > 0.2 ? 0.0 : next());
      if (v != 0.0) e.add(i, j, v);
    }
  return e;
}

// The reference: dx = E^T y with E E^T y = r by a textbook dense Cholesky (full row rank only).
std::vector<double> reference(const solvers::SparseMatrix& e, const std::vector<double>& r) {
  const auto m = static_cast<std::size_t>(e.rows()), n = static_cast<std::size_t>(e.cols());
  const std::vector<double> d = e.to_dense();
  std::vector<double> g(m * m, 0.0), l(m * m, 0.0), y(r);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < m; ++j)
      for (std::size_t k = 0; k < n; ++k) g[i * m + j] += d[i * n + k] * d[j * n + k];
  for (std::size_t j = 0; j < m; ++j) {
    double s = g[j * m + j];
    for (std::size_t k = 0; k < j; ++k) s -= l[j * m + k] * l[j * m + k];
    l[j * m + j] = std::sqrt(s);
    for (std::size_t i = j + 1; i < m; ++i) {
      double t = g[i * m + j];
      for (std::size_t k = 0; k < j; ++k) t -= l[i * m + k] * l[j * m + k];
      l[i * m + j] = t / l[j * m + j];
    }
  }
  for (std::size_t i = 0; i < m; ++i) {  // L z = r
    for (std::size_t k = 0; k < i; ++k) y[i] -= l[i * m + k] * y[k];
    y[i] /= l[i * m + i];
  }
  for (std::size_t i = m; i-- > 0;) {  // L^T y = z
    for (std::size_t k = i + 1; k < m; ++k) y[i] -= l[k * m + i] * y[k];
    y[i] /= l[i * m + i];
  }
  return e.multiply_transpose(y);
}

}  // namespace

TEMPLATE_TEST_CASE("min-norm correction onto one hyperplane is along its normal", "[unit][known-answer]", Cholmod, Dense) {
  // x1 + x2 = 2 nearest to the origin: (1, 1); 3 x1 = 3 in R^3: (1, 0, 0).
  solvers::SparseMatrix e(1, 2);
  e.add(0, 0, 1.0), e.add(0, 1, 1.0);
  const auto c = min_norm(e, {2.0}, TestType::backend);
  REQUIRE(c.termination == "ok");
  CHECK(c.x[0] == Approx(1.0).epsilon(1e-12));
  CHECK(c.x[1] == Approx(1.0).epsilon(1e-12));
  CHECK(c.residual_norm < 1e-12);
  solvers::SparseMatrix f(1, 3);
  f.add(0, 0, 3.0);
  const auto d = min_norm(f, {3.0}, TestType::backend);
  CHECK(d.x[0] == Approx(1.0).epsilon(1e-12));
  CHECK(d.x[1] == 0.0);
  CHECK(d.x[2] == 0.0);
}

TEMPLATE_TEST_CASE("min-norm correction matches normal equations on random wide matrices", "[unit][property]", Cholmod, Dense) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const auto e = random_wide(12, 30, seed);
    std::vector<double> r(12);
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = std::sin(static_cast<double>(i + seed));
    const auto c = min_norm(e, r, TestType::backend);
    REQUIRE(c.termination == "ok");
    const auto ref = reference(e, r);
    for (std::size_t k = 0; k < ref.size(); ++k) CHECK(c.x[k] == Approx(ref[k]).margin(1e-11));
    CHECK(c.residual_norm < 1e-12 * c.rhs_norm + 1e-14);
  }
}

TEMPLATE_TEST_CASE("dependent rows do not change the min-norm correction", "[unit][property]", Cholmod, Dense) {
  // Rows 12.. repeat combinations of rows 0..11 with consistent right-hand sides: the affine set
  // and hence its nearest point are those of the first 12 rows.
  const auto base = random_wide(12, 30, 7);
  std::vector<double> r(12);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = std::cos(static_cast<double>(i));
  solvers::SparseMatrix e(15, 30);
  for (const auto& t : base.triplets()) e.add(t.row, t.col, t.value);
  for (const auto& t : base.triplets()) {
    if (t.row == 3) e.add(12, t.col, t.value);                               // duplicate
    if (t.row == 4 || t.row == 5) e.add(13, t.col, t.row == 4 ? 2.0 * t.value : -t.value);  // 2 r4 - r5
  }
  std::vector<double> rr = r;
  rr.push_back(r[3]);
  rr.push_back(2.0 * r[4] - r[5]);
  rr.push_back(0.0);  // row 14 is empty and asks for nothing
  const auto c = min_norm(e, rr, TestType::backend);
  REQUIRE(c.termination == "ok");
  const auto ref = reference(base, r);
  for (std::size_t k = 0; k < ref.size(); ++k) CHECK(c.x[k] == Approx(ref[k]).margin(1e-9));
  CHECK(c.residual_norm < 1e-10);
}

TEMPLATE_TEST_CASE("an inconsistent right-hand side leaves its distance from the range", "[unit][known-answer]", Cholmod, Dense) {
  // x1 = 1 and x1 = 3: no solution; the least-squares x1 = 2 leaves residual sqrt(2).
  solvers::SparseMatrix e(2, 2);
  e.add(0, 0, 1.0), e.add(1, 0, 1.0);
  const auto c = min_norm(e, {1.0, 3.0}, TestType::backend);
  REQUIRE(c.termination == "ok");
  CHECK(c.residual_norm == Approx(std::sqrt(2.0)).epsilon(1e-6));
  CHECK(c.x[0] == Approx(2.0).epsilon(1e-6));
  CHECK(c.x[1] == Approx(0.0).margin(1e-9));
}

TEMPLATE_TEST_CASE("an empty system asks for no correction", "[unit]", Cholmod, Dense) {
  const auto c = min_norm(solvers::SparseMatrix(0, 4), {}, TestType::backend);
  CHECK(c.termination == "ok");
  REQUIRE(c.x.size() == 4);
  for (double v : c.x) CHECK(v == 0.0);
  const auto d = min_norm(solvers::SparseMatrix(2, 3), {1.0, 0.0}, TestType::backend);
  CHECK(d.residual_norm == Approx(1.0));
}

TEST_CASE("min-norm options are validated", "[unit]") {
  solvers::MinNormOptions o;
  o.regularization = 0.0;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  o = {};
  o.max_refinements = -1;
  CHECK_THROWS_AS(o.validate(), core::InputError);
}
