// jamkit::solvers linear programs in standard form, by a primal-dual interior-point method
// (Mehrotra's predictor-corrector) on the normal equations:
//
//   minimise   c.x   subject to   E x = b,   x >= 0.
//
// Built for many objectives over one feasible set (the range of each of many unknowns): the
// sparsity pattern of E D E^T is the same for every D, so an LpSolver analyses it once (CHOLMOD's
// fill-reducing ordering and symbolic factorization) and each solve(c) only refactors
// numerically, ~25-40 times. Ipopt (optimize.hpp) solves the same LPs as a general NLP, with a
// monotone barrier and an LDL^T of the whole KKT system per iteration; docs/rigidity.md compares.
//
// E must have full row rank (drop dependent rows first, e.g. with RankOptions::independent_rows);
// a tiny regularization delta I keeps the Cholesky factorization defined as D degenerates.
// Three factorizations of E D E^T + delta I run the same algorithm and the same tests:
//   * supernodal — CHOLMOD's ordering and symbolic analysis, jamkit's own numeric supernodal
//                  Cholesky and triangular solves over BLAS/LAPACK (lp_factor_supernodal.cpp);
//                  the default, 2x faster per range than cholmod on the N = 14,200 state;
//   * cholmod    — CHOLMOD's cholmod_factorize / cholmod_solve (lp_factor_cholmod.cpp);
//   * dense      — Eigen's LLT, for small systems and as the reference.
//
//   solvers::LpSolver lp(e, b, {});
//   solvers::LpReport r = lp.solve(c);
//   if (r.status == solvers::OptimizeStatus::optimal) use(r.x);
#pragma once

#include <functional>
#include <limits>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "jamkit/solvers/optimize.hpp"
#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::solvers {

enum class LpBackend { supernodal, cholmod, dense };
const char* to_string(LpBackend b);
LpBackend parse_lp_backend(const std::string& name);  // throws core::InputError (field lp.backend)

struct LpOptions {
  LpBackend backend = LpBackend::supernodal;
  // Converged (optimal) when the relative primal residual |b - E x|_inf / (1 + |b|_inf), dual
  // residual |c - E^T y - s|_inf / (1 + |c|_inf) and duality gap |c.x - b.y| / (1 + |c.x|) are
  // all <= tol; acceptable when they stall (no halving in 5 iterations) within 100 tol.
  double tol = 1e-8;
  int max_iterations = 200;
  double max_seconds = 1e6;
  bool verbose = false;  // one line per iteration on stderr
  void validate() const;  // throws core::InputError naming the field
};

struct LpReport {
  OptimizeStatus status = OptimizeStatus::not_run;
  std::string message;                  // what stopped it, in words
  std::int64_t iterations = 0;
  double objective = kNaN;              // c.x
  double dual_objective = kNaN;         // b.y
  double primal_residual = kNaN;        // relative, as in LpOptions::tol
  double dual_residual = kNaN;
  double gap = kNaN;
  double seconds = kNaN;
  double factorize_s = kNaN;            // of which numeric factorizations
  std::int64_t factorizations = 0;
  std::int64_t correctors = 0;          // centrality correctors kept (Gondzio)
  std::vector<double> x, y, s;          // primal, equality multipliers, reduced costs
};

class LpSolver {
 public:
  // Analyses E (m x n, m <= n) once; b has size m. Throws core::InputError on bad sizes or
  // non-finite data, std::runtime_error if the library fails.
  LpSolver(const SparseMatrix& e, std::vector<double> b, const LpOptions& opt);
  ~LpSolver();
  LpSolver(const LpSolver&) = delete;
  LpSolver& operator=(const LpSolver&) = delete;

  LpReport solve(std::span<const double> c);  // c has size n
  double analyse_s() const;                   // seconds of the symbolic analysis

  struct Factor;  // the backend's E D E^T factorization (solvers/src)

 private:
  CscMatrix csc_;
  std::vector<double> b_;
  LpOptions opt_;
  std::unique_ptr<Factor> factor_;
};

// The BLAS's own thread count, for callers that parallelise over LPs themselves: OpenBLAS's
// openblas_set_num_threads when the process's BLAS is OpenBLAS (looked up at run time: the BLAS
// is chosen by Debian's alternatives, not at link time). Returns the previous count, or -1 (and
// does nothing) for a BLAS without threads of its own.
int set_blas_threads(int n);

// Many LPs over the same (E, b), only c changing (e.g. one range per contact): task(q, solver)
// for q in [0, n), in parallel over OpenMP threads, each with its own LpSolver (one analysis of
// E D E^T per thread). `threads` 0: OpenMP's default; at most n are used. Inside, BLAS runs on
// one thread and nested OpenMP regions (CHOLMOD's) are inactive, so a task's result does not
// depend on the thread count. after_each (optional) runs after each task, one at a time. The
// first exception of a task or of a solver's set-up is rethrown after the loop.
struct ParallelLpReport {
  int threads = 1;                    // threads used
  double analyse_s = kNaN;  // slowest symbolic analysis
};
ParallelLpReport for_each_lp(const SparseMatrix& e, const std::vector<double>& b, const LpOptions& opt,
                             std::size_t n, int threads, const std::function<void(std::size_t, LpSolver&)>& task,
                             const std::function<void()>& after_each = {});

}  // namespace jamkit::solvers
