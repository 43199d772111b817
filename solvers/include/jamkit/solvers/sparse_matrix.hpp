// jamkit::solvers::SparseMatrix — the matrix value every solver backend takes.
//
// A plain value of its own (no library type): entries are collected as (row, column, value)
// triplets, duplicates are summed when the matrix is compressed to CSC (column-major), which is
// what SuiteSparse, Ipopt's Jacobian and Eigen's dense copy are built from inside the backends.
//
//   solvers::SparseMatrix a(3, 2);
//   a.add(0, 0, 1.0);  a.add(2, 1, -0.5);  a.add(2, 1, 0.25);   // (2,1) becomes -0.25
//   std::vector<double> y = a.multiply(x);                     // y = A x
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "jamkit/core/constants.hpp"

namespace jamkit::solvers {

// Sentinel of unfilled report fields: the project's one NaN.
using core::kNaN;

struct Triplet {
  std::int64_t row = -1;
  std::int64_t col = -1;
  double value = 0.0;
};

// Compressed sparse columns: column c holds entries col_start[c] .. col_start[c+1]-1, with row
// indices ascending and unique. Exact zeros left after summing duplicates are dropped.
struct CscMatrix {
  std::int64_t rows = 0;
  std::int64_t cols = 0;
  std::vector<std::int64_t> col_start;  // size cols + 1
  std::vector<std::int64_t> row_index;  // size nnz
  std::vector<double> value;            // size nnz
  std::int64_t nnz() const { return static_cast<std::int64_t>(value.size()); }
};

class SparseMatrix {
 public:
  SparseMatrix() = default;
  SparseMatrix(std::int64_t rows, std::int64_t cols);

  // Appends one entry; an index out of range is a programmer error (assertion).
  void add(std::int64_t row, std::int64_t col, double value);
  void reserve(std::size_t n) { triplets_.reserve(n); }

  std::int64_t rows() const { return rows_; }
  std::int64_t cols() const { return cols_; }
  const std::vector<Triplet>& triplets() const { return triplets_; }

  CscMatrix to_csc() const;             // duplicates summed, zeros dropped
  SparseMatrix transpose() const;
  std::vector<double> multiply(std::span<const double> x) const;            // A x
  std::vector<double> multiply_transpose(std::span<const double> y) const;  // A^T y
  // Row-major dense copy (tests and the dense backend; rows*cols doubles).
  std::vector<double> to_dense() const;

 private:
  std::int64_t rows_ = 0;
  std::int64_t cols_ = 0;
  std::vector<Triplet> triplets_;
};

double norm2(std::span<const double> v);  // Euclidean norm, fixed summation order

}  // namespace jamkit::solvers
