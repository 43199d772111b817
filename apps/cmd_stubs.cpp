// Subcommands whose work later issues build. Each validates what it can and then says so.
#include <fmt/format.h>

#include "commands.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::apps {

int not_built(const char* command, const char* issue) {
  fmt::print(stderr, "jamkit {}: not built yet ({})\n", command, issue);
  return 1;
}

Runner add_analyze(CLI::App& app, const GlobalOptions&) {
  app.add_subcommand("analyze", "Analyse the contact network of a packing");
  return [] { return not_built("analyze", "contact-network analysis, issue #4"); };
}

Runner add_rigidity(CLI::App& app, const GlobalOptions&) {
  app.add_subcommand("rigidity", "Rank of the equilibrium matrix and degree of force indeterminacy");
  return [] { return not_built("rigidity", "rigidity and indeterminacy, issue #6"); };
}

Runner add_indeterminacy(CLI::App& app, const GlobalOptions&) {
  app.add_subcommand("indeterminacy", "Admissible force ranges of sampled contacts (Ipopt)");
  return [] { return not_built("indeterminacy", "rigidity and indeterminacy, issue #6"); };
}

Runner add_report(CLI::App& app, const GlobalOptions&) {
  app.add_subcommand("report", "Figures and a summary of a run");
  return [] { return not_built("report", "reports, issue #7"); };
}


}  // namespace jamkit::apps
