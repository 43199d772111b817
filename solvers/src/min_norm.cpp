#include "jamkit/solvers/min_norm.hpp"

#include <cmath>

#include "jamkit/core/error.hpp"

namespace jamkit::solvers {

const char* to_string(MinNormBackend b) {
  switch (b) {
    case MinNormBackend::cholmod: return "cholmod";
    case MinNormBackend::dense: return "dense";
  }
  return "unknown";
}

void MinNormOptions::validate() const {
  if (!(regularization > 0.0 && regularization < 1.0))
    throw core::InputError("", 0, "min_norm.regularization", core::format_value(regularization), "must be in (0, 1)");
  if (max_refinements < 0)
    throw core::InputError("", 0, "min_norm.max_refinements", std::to_string(max_refinements), "must be >= 0");
  if (!(tolerance >= 0.0 && std::isfinite(tolerance)))
    throw core::InputError("", 0, "min_norm.tolerance", core::format_value(tolerance), "must be finite and >= 0");
}

MinNormReport solve_min_norm(const SparseMatrix& e, std::span<const double> r, const MinNormOptions& opt) {
  opt.validate();
  return opt.backend == MinNormBackend::cholmod ? min_norm_cholmod(e, r, opt) : min_norm_dense(e, r, opt);
}

}  // namespace jamkit::solvers
