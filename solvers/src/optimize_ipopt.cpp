// Ipopt backend for solvers::optimize: a TNLP over the Program, its status codes translated into
// OptimizeStatus. The only file that includes Ipopt headers (ARCHITECTURE.md, solver backends).
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "jamkit/core/error.hpp"
#include "jamkit/solvers/optimize.hpp"

namespace jamkit::solvers {


void OptimizeOptions::validate() const {
  auto positive = [](const char* field, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw core::InputError("", 0, field, core::format_value(v), "must be finite and > 0");
  };
  positive("optimize.tol", tol);
  positive("optimize.constraint_tol", constraint_tol);
  positive("optimize.max_seconds", max_seconds);
  if (max_iterations < 0)
    throw core::InputError("", 0, "optimize.max_iterations", std::to_string(max_iterations), "must be >= 0");
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats |bound| >= 1e19 as no bound (nlp_lower/upper_bound_inf).
double ipopt_bound(double v) { return std::isinf(v) ? std::copysign(1e20, v) : v; }

class ProgramNlp : public Ipopt::TNLP {
 public:
  ProgramNlp(const Program& p, const CscMatrix& g, const WarmStart* start, OptimizeReport& out)
      : p_(p), start_(start), out_(out) {
    // Jacobian in triplet form, row by row for cache-friendly eval_g.
    for (std::int64_t c = 0; c < g.cols; ++c)
      for (auto k = g.col_start[static_cast<std::size_t>(c)]; k < g.col_start[static_cast<std::size_t>(c) + 1]; ++k)
        jac_.push_back({g.row_index[static_cast<std::size_t>(k)], c, g.value[static_cast<std::size_t>(k)]});
    std::stable_sort(jac_.begin(), jac_.end(), [](const Triplet& a, const Triplet& b) { return a.row < b.row; });
    for (std::size_t i = 0; i < p.quadratic_diagonal.size(); ++i)
      if (p.quadratic_diagonal[i] != 0.0) hess_.push_back(static_cast<Index>(i));
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.n_variables);
    m = static_cast<Index>(p_.constraints.rows());
    nnz_jac_g = static_cast<Index>(jac_.size());
    nnz_h_lag = p_.objective ? 0 : static_cast<Index>(hess_.size());
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = p_.lower.empty() ? -1e20 : ipopt_bound(p_.lower[static_cast<std::size_t>(i)]);
      x_u[i] = p_.upper.empty() ? 1e20 : ipopt_bound(p_.upper[static_cast<std::size_t>(i)]);
    }
    for (Index r = 0; r < m; ++r) {
      g_l[r] = ipopt_bound(p_.constraint_lower[static_cast<std::size_t>(r)]);
      g_u[r] = ipopt_bound(p_.constraint_upper[static_cast<std::size_t>(r)]);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    const bool warm = start_ != nullptr;  // the caller checked the sizes of x
    if (init_x) {
      for (Index i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        double v = warm ? start_->x[k] : 0.0;
        const double lo = p_.lower.empty() ? -kInf : p_.lower[k], hi = p_.upper.empty() ? kInf : p_.upper[k];
        x[i] = std::clamp(v, lo, std::max(lo, hi));
      }
    }
    if (init_z) {
      for (Index i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        z_L[i] = warm && start_->bound_lower_multipliers.size() == static_cast<std::size_t>(n) ? start_->bound_lower_multipliers[k] : 1.0;
        z_U[i] = warm && start_->bound_upper_multipliers.size() == static_cast<std::size_t>(n) ? start_->bound_upper_multipliers[k] : 1.0;
      }
    }
    if (init_lambda)
      for (Index r = 0; r < m; ++r)
        lambda[r] = warm && start_->constraint_multipliers.size() == static_cast<std::size_t>(m)
                        ? start_->constraint_multipliers[static_cast<std::size_t>(r)] : 0.0;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    double f = 0.0;
    for (std::size_t i = 0; i < p_.linear.size(); ++i) f += p_.linear[i] * x[i];
    for (Index i : hess_) f += 0.5 * p_.quadratic_diagonal[static_cast<std::size_t>(i)] * x[i] * x[i];
    if (p_.objective) f += p_.objective(std::span<const double>(x, static_cast<std::size_t>(n)));
    obj = f;
    return std::isfinite(f);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    std::fill(grad, grad + n, 0.0);
    for (std::size_t i = 0; i < p_.linear.size(); ++i) grad[i] = p_.linear[i];
    for (Index i : hess_) grad[i] += p_.quadratic_diagonal[static_cast<std::size_t>(i)] * x[i];
    if (p_.gradient) {
      std::vector<double> g(static_cast<std::size_t>(n), 0.0);
      p_.gradient(std::span<const double>(x, static_cast<std::size_t>(n)), g);
      for (Index i = 0; i < n; ++i) grad[i] += g[static_cast<std::size_t>(i)];
    }
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    std::fill(g, g + m, 0.0);
    for (const auto& e : jac_) g[e.row] += e.value * x[e.col];
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* irow, Index* jcol, Number* values) override {
    if (!values) {
      for (std::size_t k = 0; k < jac_.size(); ++k) {
        irow[k] = static_cast<Index>(jac_[k].row);
        jcol[k] = static_cast<Index>(jac_[k].col);
      }
    } else {
      for (std::size_t k = 0; k < jac_.size(); ++k) values[k] = jac_[k].value;
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* irow,
              Index* jcol, Number* values) override {
    if (!values) {
      for (std::size_t k = 0; k < hess_.size(); ++k) irow[k] = jcol[k] = hess_[k];
    } else {
      for (std::size_t k = 0; k < hess_.size(); ++k)
        values[k] = obj_factor * p_.quadratic_diagonal[static_cast<std::size_t>(hess_[k])];
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L, const Number* z_U,
                         Index m, const Number*, const Number* lambda, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    out_.x.assign(x, x + n);
    out_.bound_lower_multipliers.assign(z_L, z_L + n);
    out_.bound_upper_multipliers.assign(z_U, z_U + n);
    out_.constraint_multipliers.assign(lambda, lambda + m);
    out_.objective = obj_value;
  }

 private:
  const Program& p_;
  const WarmStart* start_;
  OptimizeReport& out_;
  std::vector<Triplet> jac_;
  std::vector<Index> hess_;
};

OptimizeStatus translate(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return OptimizeStatus::optimal;
    case Ipopt::Solved_To_Acceptable_Level: return OptimizeStatus::acceptable;
    case Ipopt::Infeasible_Problem_Detected: return OptimizeStatus::infeasible;
    case Ipopt::Diverging_Iterates: return OptimizeStatus::unbounded;
    case Ipopt::Maximum_Iterations_Exceeded: return OptimizeStatus::max_iterations;
    case Ipopt::Maximum_CpuTime_Exceeded: return OptimizeStatus::max_time;
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return OptimizeStatus::too_few_degrees_of_freedom;
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Invalid_Number_Detected: return OptimizeStatus::invalid_problem;
    default: return OptimizeStatus::failed;
  }
}

const char* ipopt_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown";
}

// Checks what Ipopt would otherwise reject with a message on stdout; returns "" when fine.
std::string check_program(const Program& p) {
  const std::size_t n = p.n_variables, m = static_cast<std::size_t>(p.constraints.rows());
  if (static_cast<std::size_t>(p.constraints.cols()) != n && m > 0) return "constraints has wrong column count";
  if (!p.lower.empty() && p.lower.size() != n) return "lower has wrong size";
  if (!p.upper.empty() && p.upper.size() != n) return "upper has wrong size";
  if (!p.linear.empty() && p.linear.size() != n) return "linear has wrong size";
  if (!p.quadratic_diagonal.empty() && p.quadratic_diagonal.size() != n) return "quadratic_diagonal has wrong size";
  if (p.constraint_lower.size() != m || p.constraint_upper.size() != m) return "constraint bounds have wrong size";
  if (static_cast<bool>(p.objective) != static_cast<bool>(p.gradient)) return "objective without gradient";
  for (std::size_t i = 0; i < n; ++i) {
    const double lo = p.lower.empty() ? -kInf : p.lower[i], hi = p.upper.empty() ? kInf : p.upper[i];
    if (std::isnan(lo) || std::isnan(hi) || lo > hi) return "variable bounds crossed or NaN at " + std::to_string(i);
  }
  for (std::size_t r = 0; r < m; ++r)
    if (std::isnan(p.constraint_lower[r]) || std::isnan(p.constraint_upper[r]) || p.constraint_lower[r] > p.constraint_upper[r])
      return "constraint bounds crossed or NaN at row " + std::to_string(r);
  for (const auto& t : p.constraints.triplets())
    if (!std::isfinite(t.value)) return "non-finite constraint coefficient";
  for (double v : p.linear)
    if (!std::isfinite(v)) return "non-finite objective coefficient";
  return "";
}

}  // namespace

OptimizeReport optimize(const Program& p, const OptimizeOptions& opt, const WarmStart* start) {
  opt.validate();
  OptimizeReport r;
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string why = check_program(p); !why.empty()) {
    r.status = OptimizeStatus::invalid_problem;
    r.library_status = why;
    r.seconds = 0.0;
    return r;
  }
  const CscMatrix g = p.constraints.to_csc();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto& o = *app->Options();
  o.SetIntegerValue("print_level", opt.verbose ? 5 : 0);
  o.SetStringValue("sb", "yes");  // no banner
  o.SetNumericValue("tol", opt.tol);
  o.SetNumericValue("constr_viol_tol", opt.constraint_tol);
  o.SetIntegerValue("max_iter", opt.max_iterations);
  o.SetNumericValue("max_cpu_time", opt.max_seconds);
  // Linear constraints: Ipopt evaluates the Jacobian once.
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  if (p.objective) {
    o.SetStringValue("hessian_approximation", "limited-memory");
  } else {
    o.SetStringValue("hessian_constant", "yes");
    if (opt.mehrotra) o.SetStringValue("mehrotra_algorithm", "yes");
  }
  if (!opt.mumps_scaling) {
    o.SetIntegerValue("mumps_permuting_scaling", 0);
    o.SetIntegerValue("mumps_scaling", 0);
  }
  if (!opt.least_squares_multipliers) o.SetNumericValue("constr_mult_init_max", 0.0);
  // A start with x only is an initial point; with multipliers too (a previous report) and
  // opt.warm_start it is an Ipopt warm start (primal-dual point, small initial barrier).
  const bool has_x = start && start->x.size() == p.n_variables;
  const bool warm = has_x && opt.warm_start &&
                    start->constraint_multipliers.size() == static_cast<std::size_t>(p.constraints.rows()) &&
                    start->bound_lower_multipliers.size() == p.n_variables &&
                    start->bound_upper_multipliers.size() == p.n_variables;
  if (warm) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
    o.SetNumericValue("mu_init", 1e-4);
  }
  const Ipopt::ApplicationReturnStatus init = app->Initialize();
  if (init != Ipopt::Solve_Succeeded) {
    r.status = OptimizeStatus::failed;
    r.library_status = ipopt_name(init);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new ProgramNlp(p, g, has_x ? start : nullptr, r);
  const Ipopt::ApplicationReturnStatus s = app->OptimizeTNLP(nlp);
  r.status = translate(s);
  r.library_status = ipopt_name(s);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> st = app->Statistics(); Ipopt::IsValid(st))
    r.iterations = st->IterationCount();
  if (r.x.size() == p.n_variables) {
    const std::vector<double> gx = p.constraints.rows() > 0 ? p.constraints.multiply(r.x) : std::vector<double>{};
    double cv = 0.0, bv = 0.0;
    for (std::size_t k = 0; k < gx.size(); ++k)
      cv = std::max({cv, p.constraint_lower[k] - gx[k], gx[k] - p.constraint_upper[k]});
    for (std::size_t i = 0; i < p.n_variables; ++i) {
      if (!p.lower.empty()) bv = std::max(bv, p.lower[i] - r.x[i]);
      if (!p.upper.empty()) bv = std::max(bv, r.x[i] - p.upper[i]);
    }
    r.constraint_violation = cv;
    r.bound_violation = bv;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace jamkit::solvers
