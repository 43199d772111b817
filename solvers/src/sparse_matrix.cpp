#include "jamkit/solvers/sparse_matrix.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace jamkit::solvers {

SparseMatrix::SparseMatrix(std::int64_t rows, std::int64_t cols) : rows_(rows), cols_(cols) {
  assert(rows >= 0 && cols >= 0);
}

void SparseMatrix::add(std::int64_t row, std::int64_t col, double value) {
  assert(row >= 0 && row < rows_ && col >= 0 && col < cols_);
  triplets_.push_back({row, col, value});
}

CscMatrix SparseMatrix::to_csc() const {
  CscMatrix c;
  c.rows = rows_;
  c.cols = cols_;
  c.col_start.assign(static_cast<std::size_t>(cols_) + 1, 0);
  // Counting sort by column, then by row within each column (stable, deterministic).
  std::vector<Triplet> t = triplets_;
  std::stable_sort(t.begin(), t.end(), [](const Triplet& a, const Triplet& b) {
    return a.col != b.col ? a.col < b.col : a.row < b.row;
  });
  c.row_index.reserve(t.size());
  c.value.reserve(t.size());
  std::size_t k = 0;
  for (std::int64_t col = 0; col < cols_; ++col) {
    c.col_start[static_cast<std::size_t>(col)] = c.nnz();
    while (k < t.size() && t[k].col == col) {
      const std::int64_t row = t[k].row;
      double sum = 0.0;
      while (k < t.size() && t[k].col == col && t[k].row == row) sum += t[k++].value;
      if (sum != 0.0) {
        c.row_index.push_back(row);
        c.value.push_back(sum);
      }
    }
  }
  c.col_start[static_cast<std::size_t>(cols_)] = c.nnz();
  return c;
}

SparseMatrix SparseMatrix::transpose() const {
  SparseMatrix t(cols_, rows_);
  t.triplets_.reserve(triplets_.size());
  for (const auto& e : triplets_) t.triplets_.push_back({e.col, e.row, e.value});
  return t;
}

std::vector<double> SparseMatrix::multiply(std::span<const double> x) const {
  assert(static_cast<std::int64_t>(x.size()) == cols_);
  std::vector<double> y(static_cast<std::size_t>(rows_), 0.0);
  for (const auto& e : triplets_) y[static_cast<std::size_t>(e.row)] += e.value * x[static_cast<std::size_t>(e.col)];
  return y;
}

std::vector<double> SparseMatrix::multiply_transpose(std::span<const double> y) const {
  assert(static_cast<std::int64_t>(y.size()) == rows_);
  std::vector<double> x(static_cast<std::size_t>(cols_), 0.0);
  for (const auto& e : triplets_) x[static_cast<std::size_t>(e.col)] += e.value * y[static_cast<std::size_t>(e.row)];
  return x;
}

std::vector<double> SparseMatrix::to_dense() const {
  std::vector<double> d(static_cast<std::size_t>(rows_ * cols_), 0.0);
  for (const auto& e : triplets_) d[static_cast<std::size_t>(e.row * cols_ + e.col)] += e.value;
  return d;
}

double norm2(std::span<const double> v) {
  // Scaled sum of squares: no overflow or underflow for forces of any magnitude.
  double scale = 0.0;
  for (double x : v) scale = std::max(scale, std::abs(x));
  if (scale == 0.0 || !std::isfinite(scale)) return scale;
  double s = 0.0;
  for (double x : v) s += (x / scale) * (x / scale);
  return scale * std::sqrt(s);
}

}  // namespace jamkit::solvers
