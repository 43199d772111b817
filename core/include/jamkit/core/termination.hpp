// jamkit::core::Termination — how an iterative computation ended, one enum for the whole project
// (relaxation, protocol, fits, LPs, QPs, rank and minimum-norm solves), with the string form
// written to JSON and run files (to_string / parse_termination; the names are part of the
// output contract, docs/analysis-output.md and docs/run-file.md).
//
//   report.termination = core::Termination::max_iterations;
//   j["termination"] = core::to_string(report.termination);   // "max_iterations"
//   if (core::converged(report.termination)) ...
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <string_view>

namespace jamkit::core {

enum class Termination {
  not_run,            // report never filled
  // Converged.
  converged,          // the method's own criterion met (relaxation: residuals below tol)
  ok,                 // a direct method finished (rank, minimum-norm correction)
  optimal,            // an optimizer converged to its tolerance
  acceptable,         // an optimizer converged to its looser acceptable level only
  small_step,         // least squares: relative step below xtol
  small_gradient,     // least squares: scaled gradient below gtol
  target_reached,     // protocol: the target <xi_n> was passed
  // Ended by a limit.
  max_iterations,
  max_steps,          // relaxation: MD step limit
  max_time,
  max_states,         // protocol: state limit
  completed,          // MD run: the requested steps ran
  interrupted,        // SIGINT / SIGTERM: a clean stop, resumable
  // The problem, not the method.
  infeasible,         // the constraints admit no point
  unbounded,          // the objective is unbounded
  unjammed,           // relaxation: the packing lost its contacts (no force network)
  overshoot,          // protocol: the compression step passed the window
  phi_cap,            // protocol: the packing fraction passed the densest possible state
  box_too_small,      // protocol: the box would break the nearest-image rule
  too_few_degrees_of_freedom,
  invalid_problem,    // sizes inconsistent, NaN in the data, bounds crossed
  // Failures of the method.
  no_progress,        // the iteration could not decrease its merit function
  blown_up,           // dynamics: non-finite or runaway forces or kinetic energy
  evaluation_failed,  // a callback returned false or a non-finite value
  null_space_too_large,  // rank: the requested null-space basis would not fit in memory
  failed,             // any other failure of a backend (its message says which)
  backend_error,      // least squares: any other backend status
};

constexpr const char* termination_name(Termination t) {
  switch (t) {
    case Termination::not_run: return "not_run";
    case Termination::converged: return "converged";
    case Termination::ok: return "ok";
    case Termination::optimal: return "optimal";
    case Termination::acceptable: return "acceptable";
    case Termination::small_step: return "small_step";
    case Termination::small_gradient: return "small_gradient";
    case Termination::target_reached: return "target_reached";
    case Termination::max_iterations: return "max_iterations";
    case Termination::max_steps: return "max_steps";
    case Termination::max_time: return "max_time";
    case Termination::max_states: return "max_states";
    case Termination::completed: return "completed";
    case Termination::interrupted: return "interrupted";
    case Termination::infeasible: return "infeasible";
    case Termination::unbounded: return "unbounded";
    case Termination::unjammed: return "unjammed";
    case Termination::overshoot: return "overshoot";
    case Termination::phi_cap: return "phi_cap";
    case Termination::box_too_small: return "box_too_small";
    case Termination::too_few_degrees_of_freedom: return "too_few_degrees_of_freedom";
    case Termination::invalid_problem: return "invalid_problem";
    case Termination::no_progress: return "no_progress";
    case Termination::blown_up: return "blown_up";
    case Termination::evaluation_failed: return "evaluation_failed";
    case Termination::null_space_too_large: return "null_space_too_large";
    case Termination::failed: return "failed";
    case Termination::backend_error: return "backend_error";
  }
  return "unknown";
}

// The JSON name (a std::string, so that comparisons with literals compare text).
inline std::string to_string(Termination t) { return termination_name(t); }
// The same name on a stream (logs, test messages).
inline std::ostream& operator<<(std::ostream& os, Termination t) { return os << termination_name(t); }

// The enumerator whose to_string is `name` (nullopt for any other text).
inline std::optional<Termination> parse_termination(std::string_view name) {
  for (int k = 0; k <= static_cast<int>(Termination::backend_error); ++k)
    if (std::string_view(termination_name(static_cast<Termination>(k))) == name) return static_cast<Termination>(k);
  return std::nullopt;
}

// True for the converged group (converged, ok, optimal, acceptable, small_step,
// small_gradient, target_reached).
constexpr bool converged(Termination t) {
  return t == Termination::converged || t == Termination::ok || t == Termination::optimal ||
         t == Termination::acceptable || t == Termination::small_step ||
         t == Termination::small_gradient || t == Termination::target_reached;
}

}  // namespace jamkit::core
