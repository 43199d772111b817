// solvers::for_each_lp — the thread management of many LPs over one constraint set (the
// indeterminacy ranges, docs/rigidity.md "The LP solver"): one LpSolver per OpenMP thread.
#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>

#include <omp.h>

#include "jamkit/solvers/linear_program.hpp"

namespace jamkit::solvers {

ParallelLpReport for_each_lp(const SparseMatrix& e, const std::vector<double>& b, const LpOptions& opt,
                             std::size_t n, int threads, const std::function<void(std::size_t, LpSolver&)>& task,
                             const std::function<void()>& after_each) {
  ParallelLpReport rep;
  if (n == 0) return rep;
  const int used = std::max(1, std::min<int>(threads > 0 ? threads : omp_get_max_threads(), static_cast<int>(n)));
  rep.threads = used;
  std::exception_ptr error;
  // CHOLMOD's own OpenMP loops (teams of 4 compiled in) and the BLAS run serially inside each
  // solve: OpenBLAS's threads are set to 1, and only the region over tasks may be active
  // (max-active-levels 1; 0 when it has one thread, since a region of one thread is inactive
  // and CHOLMOD's would then become active). Measured: factorizations 0.17 -> 0.11 s; the
  // team start/end of CHOLMOD's serialized regions still costs ~20% in futex calls.
  const int saved_levels = omp_get_max_active_levels();
  const int saved_blas = set_blas_threads(1);
  omp_set_max_active_levels(used == 1 ? 0 : 1);
#pragma omp parallel num_threads(used)
  {
    std::unique_ptr<LpSolver> lps;
    try {
      lps = std::make_unique<LpSolver>(e, b, opt);
#pragma omp critical(jamkit_for_each_lp)
      rep.analyse_s = std::isnan(rep.analyse_s) ? lps->analyse_s() : std::max(rep.analyse_s, lps->analyse_s());
    } catch (...) {
#pragma omp critical(jamkit_for_each_lp)
      if (!error) error = std::current_exception();
    }
#pragma omp for schedule(dynamic, 1)
    for (std::size_t q = 0; q < n; ++q) {
      if (!lps) continue;
      try {
        task(q, *lps);
      } catch (...) {
#pragma omp critical(jamkit_for_each_lp)
        if (!error) error = std::current_exception();
      }
#pragma omp critical(jamkit_for_each_lp)
      if (after_each) after_each();
    }
  }
  omp_set_max_active_levels(saved_levels);
  if (saved_blas > 0) set_blas_threads(saved_blas);
  if (error) std::rethrow_exception(error);
  return rep;
}

}  // namespace jamkit::solvers
