// jamkit::solvers rank — numerical rank and null space of a sparse matrix.
//
// Two backends run the same interface (and the same tests):
//   * sparse_qr  — SuiteSparse SPQR, rank-revealing sparse QR (solvers/src/qr_spqr.cpp);
//   * dense_svd  — Eigen's BDCSVD on a dense copy, the reference for small systems
//                  (solvers/src/qr_dense.cpp).
// The null space returned is that of A (the x with A x = 0): SPQR factors A^T and takes the
// trailing n - rank columns of Q; the SVD takes the right singular vectors beyond the rank.
//
//   solvers::RankOptions opt;  opt.null_space = true;
//   solvers::RankReport r = solvers::compute_rank(a, opt);
//   // r.rank, r.tolerance_used, r.null_space (column-major, cols x r.null_space_columns)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers {

enum class RankBackend { sparse_qr, dense_svd };
const char* to_string(RankBackend b);

struct RankOptions {
  RankBackend backend = RankBackend::sparse_qr;  // dense_svd costs O(m n min(m,n)): small only
  // Absolute rank threshold in the units of A's entries; negative: the backend's default,
  //   sparse_qr: SPQR's 20 (m + n) eps max_j |A^T(:,j)|  (a column norm of R is "zero" below it)
  //   dense_svd: max(m, n) eps sigma_max                 (a singular value is "zero" below it)
  // Larger values count near-dependent contacts as dependent (lower rank) at no extra cost.
  double tolerance = -1.0;
  // Also return an orthonormal basis of the null space of A (cols x (cols - rank) doubles):
  // costs one application of Q per basis vector, and memory 8 n (n - rank) bytes.
  bool null_space = false;
  // Also return a maximal set of linearly independent rows of A (rank of them): what to keep of
  // a redundant system of equality constraints. Free with sparse_qr (read off R's staircase).
  bool independent_rows = false;
  // Refuse a null-space basis larger than this (the report says so) instead of exhausting memory.
  std::size_t max_null_space_bytes = std::size_t{1} << 30;  // 1 GiB
  void validate() const;  // throws core::InputError naming the field
};

struct RankReport {
  std::string backend;                   // "sparse_qr" / "dense_svd"
  std::int64_t rows = -1, cols = -1, nnz = -1;
  std::int64_t rank = -1;
  double tolerance_used = kNaN;    // the threshold actually applied
  std::string tolerance_rule;            // "default: 20 (m+n) eps max column norm", "user"
  // Null space of A, column-major: null_space[k * cols + i] is entry i of basis vector k.
  std::vector<double> null_space;
  std::int64_t null_space_columns = -1;  // -1: not asked for (or refused, see termination)
  std::vector<std::int64_t> independent_rows;  // ascending row indices, size rank (when asked)
  double factorize_s = kNaN;       // seconds: analysis + numerical factorization
  double null_space_s = kNaN;      // seconds: forming the null-space basis
  std::string termination;               // "ok", "null_space_too_large", "failed: ..."
};

RankReport compute_rank(const SparseMatrix& a, const RankOptions& opt);

// The backends themselves (compute_rank dispatches on opt.backend).
RankReport rank_sparse_qr(const SparseMatrix& a, const RankOptions& opt);
RankReport rank_dense_svd(const SparseMatrix& a, const RankOptions& opt);

}  // namespace jamkit::solvers
