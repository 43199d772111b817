#include "jamkit/solvers/rank.hpp"

#include <cmath>

#include "jamkit/core/error.hpp"

namespace jamkit::solvers {

const char* to_string(RankBackend b) {
  switch (b) {
    case RankBackend::sparse_qr: return "sparse_qr";
    case RankBackend::dense_svd: return "dense_svd";
  }
  return "unknown";
}

void RankOptions::validate() const {
  if (!std::isfinite(tolerance))
    throw core::InputError("", 0, "rank.tolerance", core::format_value(tolerance),
                           "must be finite (negative: the backend's default)");
}

RankReport compute_rank(const SparseMatrix& a, const RankOptions& opt) {
  opt.validate();
  return opt.backend == RankBackend::sparse_qr ? rank_sparse_qr(a, opt) : rank_dense_svd(a, opt);
}

}  // namespace jamkit::solvers
