// jamkit info RUN.h5 — what a run file holds: provenance and one line per stored state.
#include <fmt/format.h>

#include "commands.hpp"
#include "jamkit/core/run_store.hpp"

namespace jamkit::apps {

Runner add_info(CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("info", "List the states stored in a run file");
  auto path = std::make_shared<std::string>();
  cmd->add_option("run", *path, "Run file (HDF5)")->required();
  return [path] {
    core::RunReader r(*path);
    if (auto p = r.provenance())
      fmt::print("{}: jamkit {} ({}), seed {}\n", *path, p->version, p->git_hash, p->seed);
    else
      fmt::print("{}: no jamkit provenance (written by another tool)\n", *path);
    fmt::print("{} stored states\n", r.n_states());
    fmt::print("{:>5} {:>10} {:>12} {:>9} {:>10} {:>11} {:>10} {:>9}\n", "state", "particles",
               "contacts", "phi", "<xi_n>", "max_resid", "steps", "wall_s");
    for (std::size_t k = 0; k < r.n_states(); ++k) {
      const auto s = r.read_state(k);
      fmt::print("{:>5} {:>10} {:>12} {:>9.6f} {:>10.4e} {:>11.3e} {:>10} {:>9.2f}\n", k,
                 s.packing.size(), s.packing.contacts.size(), s.info.packing_fraction,
                 s.info.mean_overlap, s.info.max_residual, s.info.steps, s.info.wall_s);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
