// The jamkit command's subcommands. Each add_* registers its options on the CLI11 app and
// returns the function that runs it once parsing is done (returning the exit code).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

#include "progress.hpp"

namespace jamkit::apps {

struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
  apps::Verbosity verbosity() const {
    return quiet ? apps::Verbosity::quiet : verbose ? apps::Verbosity::verbose : apps::Verbosity::normal;
  }
};

using Runner = std::function<int()>;

Runner add_generate(CLI::App& app, const GlobalOptions& g);
Runner add_analyze(CLI::App& app, const GlobalOptions& g);
Runner add_rigidity(CLI::App& app, const GlobalOptions& g);
Runner add_indeterminacy(CLI::App& app, const GlobalOptions& g);
Runner add_report(CLI::App& app, const GlobalOptions& g);
Runner add_bench(CLI::App& app, const GlobalOptions& g);
Runner add_info(CLI::App& app, const GlobalOptions& g);
Runner add_study(CLI::App& app, const GlobalOptions& g);
Runner add_export(CLI::App& app, const GlobalOptions& g);
Runner add_import(CLI::App& app, const GlobalOptions& g);

}  // namespace jamkit::apps
