// jamkit — one command for generating jammed packings and analysing contact networks.
// Exit codes (ARCHITECTURE.md, Errors): 0 success, 2 bad arguments or input, 3 ran but did not converge,
// 1 internal error; every non-zero exit prints one line saying why.
#include <cstdio>
#include <exception>
#include <vector>

#include <fmt/format.h>

#include "exit_code.hpp"
#include "commands.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/version.hpp"

int main(int argc, char** argv) {
  using namespace jamkit;
  using apps::ExitCode;
  CLI::App app{"jamkit: jammed packings of soft frictional disks and their contact-force networks"};
  app.set_version_flag("--version", fmt::format("jamkit {} ({})", kVersion, kGitHash));
  app.require_subcommand(1);
  app.fallthrough();  // global flags (--quiet, --verbose) also after the subcommand
  apps::GlobalOptions g;
  app.add_flag("-q,--quiet", g.quiet, "Print only errors and the final result");
  app.add_flag("-v,--verbose", g.verbose, "Print full report tables and library output");

  std::vector<std::pair<CLI::App*, apps::Runner>> commands;
  auto add = [&](auto adder) {
    const std::size_t before = app.get_subcommands({}).size();
    apps::Runner r = adder(app, g);
    commands.emplace_back(app.get_subcommands({})[before], std::move(r));
  };
  add(apps::add_generate);
  add(apps::add_analyze);
  add(apps::add_rigidity);
  add(apps::add_indeterminacy);
  add(apps::add_report);
  add(apps::add_bench);
  add(apps::add_info);
  add(apps::add_study);
  add(apps::add_export);
  add(apps::add_import);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help / the parse error
    return rc == 0 ? 0 : static_cast<int>(ExitCode::bad_input);
  }
  try {
    for (auto& [sub, run] : commands)
      if (sub->parsed()) return run();
  } catch (const core::InputError& e) {
    fmt::print(stderr, "jamkit: error: {}\n", e.what());
    return static_cast<int>(ExitCode::bad_input);
  } catch (const std::exception& e) {
    fmt::print(stderr, "jamkit: internal error: {}\n", e.what());
    return static_cast<int>(ExitCode::internal_error);
  }
  return static_cast<int>(ExitCode::internal_error);
}
