// Rank backends: every test body runs over both backends (ARCHITECTURE.md, solver backends), and the dense SVD
// checks the sparse QR on random matrices.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>

#include "jamkit/solvers/rank.hpp"
#include "jamkit/solvers/sparse_least_squares.hpp"

using namespace jamkit;
using solvers::RankBackend;

namespace {

struct SparseQr { static constexpr RankBackend backend = RankBackend::sparse_qr; };
struct DenseSvd { static constexpr RankBackend backend = RankBackend::dense_svd; };

solvers::RankReport rank_of(const solvers::SparseMatrix& a, RankBackend b, bool null_space = false) {
  solvers::RankOptions o;
  o.backend = b;
  o.null_space = null_space;
  return solvers::compute_rank(a, o);
}

// Random m x n matrix of rank r (product of random m x r and r x n factors, sparse-ish).
solvers::SparseMatrix random_low_rank(int m, int n, int r, std::uint64_t seed) {
  std::uint64_t s = seed;
  auto next = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53 - 0.5;
  };
  std::vector<double> u(static_cast<std::size_t>(m * r)), v(static_cast<std::size_t>(r * n));
  for (auto& x : u) x = next() > 0.1 ? 0.0 : next();  // ~40% nonzero
  for (int k = 0; k < r; ++k) u[static_cast<std::size_t>((k % m) * r + k)] = 1.0 + next();  // keep rank r
  for (auto& x : v) x = next();
  solvers::SparseMatrix a(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int k = 0; k < r; ++k) sum += u[static_cast<std::size_t>(i * r + k)] * v[static_cast<std::size_t>(k * n + j)];
      if (sum != 0.0) a.add(i, j, sum);
    }
  return a;
}

// Checks that the null-space basis is orthonormal and annihilated by A.
void check_null_space(const solvers::SparseMatrix& a, const solvers::RankReport& r) {
  REQUIRE(r.null_space_columns == a.cols() - r.rank);
  const auto n = static_cast<std::size_t>(a.cols());
  for (std::int64_t k = 0; k < r.null_space_columns; ++k) {
    std::span<const double> v(r.null_space.data() + static_cast<std::size_t>(k) * n, n);
    CHECK(solvers::norm2(a.multiply(v)) < 1e-10);
    for (std::int64_t q = 0; q <= k; ++q) {
      double dot = 0.0;
      for (std::size_t i = 0; i < n; ++i) dot += v[i] * r.null_space[static_cast<std::size_t>(q) * n + i];
      CHECK(dot == Approx(q == k ? 1.0 : 0.0).margin(1e-10));
    }
  }
}

}  // namespace

TEMPLATE_TEST_CASE("rank of low-rank random matrices", "[unit][property]", SparseQr, DenseSvd) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int m = 5 + static_cast<int>(seed % 7), n = 4 + static_cast<int>((seed * 3) % 9);
    const int r = 1 + static_cast<int>(seed % static_cast<std::uint64_t>(std::min(m, n)));
    const auto a = random_low_rank(m, n, r, seed);
    const auto rep = rank_of(a, TestType::backend, true);
    INFO("seed " << seed << " m " << m << " n " << n << " r " << r);
    CHECK(rep.rank == r);
    CHECK(rep.termination == "ok");
    CHECK(rep.tolerance_used > 0.0);
    check_null_space(a, rep);
  }
}

TEST_CASE("sparse QR rank agrees with dense SVD on random sparse matrices", "[unit][property]") {
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const auto a = random_low_rank(20, 15 + static_cast<int>(seed % 10), 3 + static_cast<int>(seed % 12), seed * 7);
    CHECK(rank_of(a, RankBackend::sparse_qr).rank == rank_of(a, RankBackend::dense_svd).rank);
  }
}

TEMPLATE_TEST_CASE("duplicate entries are summed and duplicate or empty columns do not add rank",
                   "[unit][known-answer]", SparseQr, DenseSvd) {
  // Columns: e0, e0 again (a duplicate column), nothing (empty), e1 built from two triplets
  // 0.5 + 0.5, and an entry that cancels to zero (2 - 2) in column 4.
  solvers::SparseMatrix a(3, 5);
  a.add(0, 0, 1.0);
  a.add(0, 1, 1.0);
  a.add(1, 3, 0.5);
  a.add(1, 3, 0.5);
  a.add(2, 4, 2.0);
  a.add(2, 4, -2.0);
  CHECK(a.to_csc().nnz() == 3);
  const auto r = rank_of(a, TestType::backend, true);
  CHECK(r.rank == 2);
  check_null_space(a, r);  // 3-dimensional: e0 - e1, e2, e4
}

TEMPLATE_TEST_CASE("zero and empty matrices have rank 0", "[unit]", SparseQr, DenseSvd) {
  const auto r = rank_of(solvers::SparseMatrix(4, 3), TestType::backend, true);
  CHECK(r.rank == 0);
  CHECK(r.null_space_columns == 3);
  CHECK(rank_of(solvers::SparseMatrix(0, 0), TestType::backend).rank == 0);
}

TEMPLATE_TEST_CASE("a user rank tolerance drops a tiny singular direction", "[unit]", SparseQr, DenseSvd) {
  solvers::SparseMatrix a(2, 2);  // diag(1, 1e-9)
  a.add(0, 0, 1.0);
  a.add(1, 1, 1e-9);
  solvers::RankOptions o;
  o.backend = TestType::backend;
  CHECK(solvers::compute_rank(a, o).rank == 2);
  o.tolerance = 1e-6;
  const auto r = solvers::compute_rank(a, o);
  CHECK(r.rank == 1);
  CHECK(r.tolerance_used == 1e-6);
}

TEST_CASE("rank options reject a non-finite tolerance", "[unit]") {
  solvers::RankOptions o;
  o.tolerance = std::nan("");
  CHECK_THROWS(o.validate());
}

TEST_CASE("sparse least squares projects onto the range", "[unit][known-answer]") {
  // A = [1 0; 0 1; 1 1] (rank 2), b = (1, 2, 0): the normal equations give x = (0, 1)
  // by hand: A^T A = [2 1; 1 2], A^T b = (1, 2) -> x = (0, 1), residual (1, 1, -1), norm sqrt 3.
  solvers::SparseMatrix a(3, 2);
  a.add(0, 0, 1.0), a.add(1, 1, 1.0), a.add(2, 0, 1.0), a.add(2, 1, 1.0);
  const std::vector<double> b{1.0, 2.0, 0.0};
  const auto r = solvers::solve_sparse_least_squares(a, b, {});
  REQUIRE(r.termination == "ok");
  CHECK(r.x[0] == Approx(0.0).margin(1e-12));
  CHECK(r.x[1] == Approx(1.0));
  CHECK(r.residual_norm == Approx(std::sqrt(3.0)));
  CHECK(r.rank == 2);
}

TEMPLATE_TEST_CASE("independent rows span the row space", "[unit][property]", SparseQr, DenseSvd) {
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const auto a = random_low_rank(12, 9, 2 + static_cast<int>(seed % 6), seed * 13);
    solvers::RankOptions o;
    o.backend = TestType::backend;
    o.independent_rows = true;
    const auto r = solvers::compute_rank(a, o);
    REQUIRE(static_cast<std::int64_t>(r.independent_rows.size()) == r.rank);
    // The kept rows alone have the full rank (checked with the dense reference).
    std::vector<std::int64_t> map(12, -1);
    for (std::size_t k = 0; k < r.independent_rows.size(); ++k) map[static_cast<std::size_t>(r.independent_rows[k])] = static_cast<std::int64_t>(k);
    solvers::SparseMatrix sub(r.rank, a.cols());
    for (const auto& t : a.triplets())
      if (map[static_cast<std::size_t>(t.row)] >= 0) sub.add(map[static_cast<std::size_t>(t.row)], t.col, t.value);
    CHECK(rank_of(sub, RankBackend::dense_svd).rank == r.rank);
  }
}
