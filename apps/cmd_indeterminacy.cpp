// jamkit indeterminacy — admissible ranges of fn for a seeded sample of contacts of a stored
// state or a LAMMPS snapshot, as LPs (network::analyze_indeterminacy): interior point on the normal
// equations (supernodal Cholesky on CHOLMOD's analysis) or Ipopt.
//
//   jamkit indeterminacy run.h5 --state 3 --contacts 100
//   jamkit indeterminacy --lammps-atoms atoms.dump --lammps-contacts contacts.dump --mu 0.5 --contacts 3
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
#include "jamkit/network/indeterminacy.hpp"

namespace jamkit::apps {

Runner add_indeterminacy(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("indeterminacy", "Admissible force ranges of sampled contacts (LPs: interior point, or Ipopt)");
  struct Opts {
    PackingInputArgs in;  // run file + --state, or LAMMPS dumps; --mu
    std::string json;
    std::int64_t contacts = 100;
    std::uint64_t seed = 1;
    double tol = core::kNaN;  // the solver's default
    std::string solver = "ipm";
    std::string factor = "supernodal";
    int threads = 0;
    bool warm_start = false;
    int rattler_min_contacts = 0;  // 0: the default rule for mu
  };
  auto o = std::make_shared<Opts>();
  add_packing_input_options(*cmd, o->in);
  cmd->add_option("--contacts", o->contacts, "Contacts to sample (-1: all; two LPs each)")->check(integer_in(-1, kMaxIndex));
  cmd->add_option("--seed", o->seed, "Seed of the contact sample")->check(integer_in(0, 18446744073709551615ULL));
  cmd->add_option("--solver", o->solver, "LP solver of the ranges: ipm (interior point) or ipopt")
      ->capture_default_str();
  cmd->add_option("--factor", o->factor, "ipm: factorization of the normal equations: supernodal, cholmod or dense")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "ipm: contacts solved in parallel (0: all cores)");
  cmd->add_option("--tol", o->tol, "LP tolerance in units of <fn> (default: ipm 1e-6, ipopt 1e-7)")->check(finite_positive());
  cmd->add_flag("--warm-start", o->warm_start, "Ipopt: start each LP from the previous solution (default: from the observed state)");
  cmd->add_option("--json", o->json, "Write the full report, one entry per contact, as JSON");
  cmd->add_option("--rattler-min-contacts", o->rattler_min_contacts,
                  "Rattler: fewer than this many force-bearing contacts (0 = 2 frictional, 3 frictionless)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  return [o, &g] {
    o->in.validate();
    check_output(o->json, "--json", {{o->in.run, "the run file"}, {o->in.lammps_atoms, "--lammps-atoms"},
                                     {o->in.lammps_contacts, "--lammps-contacts"}});
    const PackingInput s = read_packing_input(o->in);
    network::IndeterminacyOptions opt;
    opt.contacts = o->contacts;
    opt.seed = o->seed;
    network::NetworkOptions no;
    no.friction = o->in.mu;  // NaN: the state's own
    if (!std::isnan(o->in.mu)) no.friction_source = "--mu";
    // A state without its own mu takes the stored scene's, as analyze does (one resolution rule).
    if (std::isnan(no.friction) && std::isnan(s.packing.friction) && !s.scene_text.empty())
      no.friction = resolve_friction(core::kNaN, s.packing, s.scene_text, s.source, &no.friction_source);
    no.rattler_min_contacts = o->rattler_min_contacts;
    try {
      opt.range_solver = network::parse_range_solver(o->solver);
    } catch (const core::InputError& e) {
      throw core::InputError("command line", 0, "--solver", e.value(), e.rule());
    }
    try {
      opt.lp.backend = solvers::parse_lp_backend(o->factor);
    } catch (const core::InputError& e) {
      throw core::InputError("command line", 0, "--factor", e.value(), e.rule());
    }
    if (!std::isnan(o->tol)) (opt.range_solver == network::RangeSolver::ipm ? opt.lp.tol : opt.optimizer.tol) = o->tol;
    opt.threads = o->threads;
    opt.optimizer.warm_start = o->warm_start;
    opt.optimizer.verbose = g.verbose;
    opt.lp.verbose = g.verbose;
    if (std::isnan(no.friction) && std::isnan(s.packing.friction))
      throw core::InputError(s.source, 0, "friction", "nan", "not recorded in the run: give --mu");
    try {
      no.validate();
      opt.validate();
    } catch (const core::InputError& e) {  // name the flag the user typed
      const std::string flag = e.field() == "contacts" ? "--contacts" : e.field() == "friction" ? "--mu"
                               : e.field() == "optimize.tol" || e.field() == "lp.tol" ? "--tol"
                               : e.field() == "threads" ? "--threads" : e.field();
      throw core::InputError("command line", 0, flag, e.value(), e.rule());
    }
    apps::Progress bar("indeterminacy", opt.contacts > 0 ? static_cast<std::size_t>(opt.contacts) : 0, g.verbosity());
    const network::IndeterminacyReport r =
        network::analyze_indeterminacy(network::build_force_network(s.packing, no), opt, [&bar](std::size_t done, std::size_t) { bar.update(done); });
    bar.finish(fmt::format("{} contacts", r.n_sampled));
    if (g.verbosity() != apps::Verbosity::quiet) {
      fmt::print("{}: N' = {}, Nc = {}, mu = {}, {} contacts sampled (seed {}), {} failed\n", s.title,
                 r.n_nonrattlers, r.n_contacts, r.friction, r.n_sampled, r.seed, r.n_failed);
      fmt::print("observed state: |Af|/|f| = {:.2e}, Coulomb excess {:.2e}, distance {:.2e} ({}; balance and "
                 "stress alone {:.2e}): {}\n",
                 r.observed_residual, r.observed_coulomb_excess, r.observed_distance,
                 r.distance_method == "qp" || r.distance_method.empty() ? "QP " + r.distance_status : r.distance_method,
                 r.observed_distance_equality,
                 r.admissible_set_empty ? "admissible set EMPTY" : r.observed_feasible ? "feasible" : "NOT feasible");
      const char* group[3] = {"weak", "strong", "all"};
      for (int kind = 0; kind < 2; ++kind) {
        const auto& st = kind == 0 ? r.relative_width_stats : r.width_stats;
        std::string line = kind == 0 ? "relative width (max - min)/fn:   " : "width (max - min)/<fn>:          ";
        for (std::size_t q = 0; q < 3; ++q)
          line += fmt::format("{} {:.4f} ± {:.2g}, median {:.4f} ({}){}", group[q], st[q].mean, st[q].standard_error,
                              st[q].median, st[q].n, q < 2 ? "; " : "\n");
        fmt::print("{}", line);
      }
      fmt::print("{}{} tol {:.1e}{}, {} thread{}: {:.2f} s per contact, {:.2f} s total ({} iterations)\n", r.range_solver,
                 r.lp_factor.empty() ? "" : " (" + r.lp_factor + ")",
                 r.optimizer_tol, r.range_solver == "ipopt" ? (r.warm_start ? ", warm start on" : ", warm start off") : "",
                 r.threads, r.threads == 1 ? "" : "s", r.mean_range_s, r.total_s, r.total_iterations);
      if (g.verbose)
        for (const auto& c : r.ranges)
          fmt::print("  contact {:>7} ({:>6},{:>6}) fn {:.4e}: [{:.4f}, {:.4f}] x fn  {} {}\n", c.contact, c.i, c.j,
                     c.fn_observed, c.relative_min, c.relative_max, c.status_min, c.status_max);
    }
    if (!o->json.empty()) {
      nlohmann::json j = indeterminacy_report_json(r);
      j.update(input_json(s));  // source, state, and the LAMMPS dump names
      write_output_file(o->json, j.dump(2) + "\n", "--json");
    }
    if (r.n_failed > 0) {
      fmt::print(stderr, "jamkit indeterminacy: {} of {} ranges not solved{}\n", r.n_failed, r.n_sampled,
                 r.admissible_set_empty ? " (no admissible force state has the observed stress)" : "");
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
