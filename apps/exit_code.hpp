// jamkit::apps::ExitCode — the exit codes of the jamkit command (ARCHITECTURE.md, Errors;
// docs/rigidity.md, exit codes): 2 for bad input (core::InputError), 3 for ran but did not
// converge, 1 for a true internal error.
#pragma once

namespace jamkit::apps {

enum class ExitCode : int {
  success = 0,
  internal_error = 1,
  bad_input = 2,
  not_converged = 3,
};

}  // namespace jamkit::apps
