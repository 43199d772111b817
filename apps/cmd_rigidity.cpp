// jamkit rigidity — rank of the equilibrium matrix, degree of force indeterminacy and floppy
// modes of a stored state or a LAMMPS snapshot (network::analyze_rigidity; docs/rigidity.md).
//
//   jamkit rigidity run.h5 --state 3 --json r.json
//   jamkit rigidity --lammps-atoms atoms.dump --lammps-contacts contacts.dump --mu 0.5
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "exit_code.hpp"
#include "analysis_output.hpp"
#include "command_json.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/network/rigidity.hpp"

namespace jamkit::apps {

Runner add_rigidity(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("rigidity", "Rank of the equilibrium matrix and degree of force indeterminacy");
  struct Opts {
    PackingInputArgs in;  // run file + --state, or LAMMPS dumps; --mu
    std::string json, backend = "sparse_qr";
    double rank_tol = -1.0, mobilized = 0.99;
    int rattler_min_contacts = 0;  // 0: the default rule for mu
    bool clusters = false;         // also the rigid clusters by the pebble game
  };
  auto o = std::make_shared<Opts>();
  add_packing_input_options(*cmd, o->in);
  cmd->add_option("--json", o->json, "Write the full report as JSON to this file");
  cmd->add_option("--rank-tol", o->rank_tol, "Absolute rank tolerance (default: the backend's)")->check(finite_positive());
  cmd->add_option("--mobilized,--mobilized-threshold", o->mobilized, "eta above which a contact is fully mobilized")
      ->check(finite_in(0.0, 1.0));
  cmd->add_option("--rattler-min-contacts", o->rattler_min_contacts,
                  "Rattler: fewer than this many force-bearing contacts (0 = 2 frictional, 3 frictionless)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  cmd->add_flag("--clusters", o->clusters,
                "Also the rigid clusters by the pebble game (frictional: Henkes et al.'s double bonds; the "
                "cluster of every contact in the JSON)");
  cmd->add_option("--backend", o->backend, "Rank backend: sparse_qr or dense_svd (small systems)")
      ->check(CLI::IsMember({"sparse_qr", "dense_svd"}));
  return [o, &g] {
    o->in.validate();
    check_output(o->json, "--json", {{o->in.run, "the run file"}, {o->in.lammps_atoms, "--lammps-atoms"},
                                     {o->in.lammps_contacts, "--lammps-contacts"}});
    const PackingInput s = read_packing_input(o->in);
    network::NetworkOptions no;
    no.friction = o->in.mu;  // NaN: the state's own
    if (!std::isnan(o->in.mu)) no.friction_source = "--mu";
    // A state without its own mu takes the stored scene's, as analyze does (one resolution rule).
    if (std::isnan(no.friction) && std::isnan(s.packing.friction) && !s.scene_text.empty())
      no.friction = resolve_friction(core::kNaN, s.packing, s.scene_text, s.source, &no.friction_source);
    no.mobilized_threshold = o->mobilized;
    no.rattler_min_contacts = o->rattler_min_contacts;
    network::RigidityOptions opt;
    opt.rank.tolerance = o->rank_tol;
    opt.rank.backend = o->backend == "dense_svd" ? solvers::RankBackend::dense_svd : solvers::RankBackend::sparse_qr;
    try {
      no.validate();
      opt.validate();
    } catch (const core::InputError& e) {  // name the flag the user typed
      const std::string flag = e.field() == "friction" ? "--mu" : e.field() == "mobilized_threshold" ? "--mobilized"
                               : e.field() == "rank.tolerance" ? "--rank-tol" : e.field();
      throw core::InputError("command line", 0, flag, e.value(), e.rule());
    }
    const network::ForceNetwork net = network::build_force_network(s.packing, no);
    const network::RigidityReport r = network::analyze_rigidity(net, opt);
    network::ClusterReport cl;
    if (o->clusters) cl = network::rigid_clusters(net, {});
    if (g.verbosity() != apps::Verbosity::quiet) {
      fmt::print("{}: N' = {} ({} rattlers), Nc = {}, z = {:.4f}, z_iso = {:.4f}, dz = {:.4f}\n", s.title,
                 r.n_nonrattlers, r.n_rattlers, r.n_contacts, r.z, r.z_iso, r.delta_z);
      fmt::print("{:>13} {:>9} {:>9} {:>9} {:>13} {:>9} {:>10} {:>10} {:>8}\n", "variant", "equations", "unknowns",
                 "rank", "indeterminacy", "floppy", "counting", "|Af|/|f|", "rank_s");
      for (const auto* v : {&r.frictional, &r.frictionless, &r.mobilized}) {
        if (!v->computed) {
          fmt::print("{:>13} skipped: {}\n", v->variant, v->skipped_because);
          continue;
        }
        fmt::print("{:>13} {:>9} {:>9} {:>9} {:>13} {:>9} {:>10} {:>10.2e} {:>8.3f}\n", v->variant, v->equations,
                   v->unknowns, v->rank, v->indeterminacy, v->floppy_modes, v->counting_estimate, v->residual, v->rank_s);
      }
      if (g.verbose)
        fmt::print("rank backend {}, tolerance {:.3e} ({}); rattlers: {}; floppy = equations - rank - 2 translations\n",
                   r.rank_backend, r.frictional.tolerance_used, r.frictional.tolerance_rule, r.rattler_rule);
      if (o->clusters) {
        const nlohmann::ordered_json c{{"clusters", clusters_json(cl)}};
        fmt::print("{}", clusters_text(c));
      }
    }
    if (!o->json.empty()) {
      nlohmann::json j = rigidity_report_json(r);
      if (o->clusters) j["clusters"] = nlohmann::json::parse(clusters_json(cl, true).dump());
      j.update(input_json(s));  // source, state, and the LAMMPS dump names
      write_output_file(o->json, j.dump(2) + "\n", "--json");
    }
    for (const auto* v : {&r.frictional, &r.frictionless})
      if (!v->computed || v->termination != "ok") {
        fmt::print(stderr, "jamkit rigidity: rank computation failed ({})\n", v->termination);
        return static_cast<int>(apps::ExitCode::not_converged);
      }
    return 0;
  };
}

}  // namespace jamkit::apps
