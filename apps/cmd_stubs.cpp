// Subcommands whose work later issues build. Each validates what it can and then says so.
#include <fmt/format.h>

#include "commands.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::apps {

int not_built(const char* command, const char* issue) {
  fmt::print(stderr, "jamkit {}: not built yet ({})\n", command, issue);
  return 1;
}

Runner add_generate(CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("generate", "Generate a jammed packing by quasi-static compression");
  struct Opts {
    std::string scene, output, resume;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("scene", o->scene, "Scene file (TOML)")->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Run file to write (HDF5)");
  cmd->add_option("--resume", o->resume, "Continue an interrupted run from its last stored state");
  return [o] {
    if (!o->scene.empty()) (void)core::load_scene(o->scene);  // bad scenes fail with exit code 2
    return not_built("generate", "the DEM engine, issue #3");
  };
}

Runner add_bench(CLI::App& app, const GlobalOptions&) {
  app.add_subcommand("bench", "Benchmarks against LAMMPS");
  return [] { return not_built("bench", "the DEM engine, issue #3"); };
}

}  // namespace jamkit::apps
