// jamkit indeterminacy — admissible ranges of fn for a seeded sample of contacts of a stored
// state or a LAMMPS snapshot, as LPs (network::analyze_indeterminacy): interior point on the normal
// equations (supernodal Cholesky on CHOLMOD's analysis) or Ipopt.
//
//   jamkit indeterminacy run.h5 --state 3 --contacts 100
//   jamkit indeterminacy --lammps-atoms atoms.dump --lammps-contacts contacts.dump --mu 0.5 --contacts 3
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "analysis_output.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/network/indeterminacy.hpp"

namespace jamkit::apps {
namespace {
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json stats_json(const std::array<network::WidthStatistics, 3>& s) {
  nlohmann::json j;
  const char* group[3] = {"weak", "strong", "all"};
  for (std::size_t q = 0; q < 3; ++q)
    j[group[q]] = {{"n", s[q].n}, {"mean", number(s[q].mean)}, {"standard_error", number(s[q].standard_error)},
                   {"median", number(s[q].median)}};
  return j;
}
}  // namespace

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
    core::Progress bar("indeterminacy", opt.contacts > 0 ? static_cast<std::size_t>(opt.contacts) : 0, g.verbosity());
    const network::IndeterminacyReport r =
        network::analyze_indeterminacy(network::build_force_network(s.packing, no), opt, [&bar](std::size_t done, std::size_t) { bar.update(done); });
    bar.finish(fmt::format("{} contacts", r.n_sampled));
    if (g.verbosity() != core::Verbosity::quiet) {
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
      nlohmann::json ranges = nlohmann::json::array();
      for (const auto& c : r.ranges)
        ranges.push_back({{"contact", c.contact}, {"i", c.i}, {"j", c.j}, {"fn", c.fn_observed},
                          {"fn_min", number(c.fn_min)}, {"fn_max", number(c.fn_max)},
                          {"relative_min", number(c.relative_min)}, {"relative_max", number(c.relative_max)},
                          {"relative_width", number(c.relative_width)}, {"weak", c.weak},
                          {"status_min", c.status_min}, {"status_max", c.status_max},
                          {"iterations_min", c.iterations_min}, {"iterations_max", c.iterations_max},
                          {"seconds", number(c.seconds)}});
      nlohmann::json j = {
          {"n_particles", r.n_particles}, {"n_nonrattlers", r.n_nonrattlers},
          {"n_contacts", r.n_contacts}, {"friction", number(r.friction)}, {"friction_source", r.friction_source}, {"mean_fn", number(r.mean_fn)},
          {"rattler_rule", r.rattler_rule}, {"n_variables", r.n_variables}, {"n_equalities", r.n_equalities},
          {"n_dropped_equalities", r.n_dropped_equalities}, {"n_inequalities", r.n_inequalities},
          {"stress", {{"xx", number(r.stress_xx)}, {"yy", number(r.stress_yy)}, {"xy", number(r.stress_xy)}, {"yx", number(r.stress_yx)}}},
          {"observed_residual", number(r.observed_residual)}, {"observed_coulomb_excess", number(r.observed_coulomb_excess)},
          {"observed_distance", number(r.observed_distance)},
          {"observed_distance_equality", number(r.observed_distance_equality)},
          {"distance_method", r.distance_method}, {"distance_status", r.distance_status},
          {"projection_rounds", r.projection_rounds}, {"projection_added", r.projection_added},
          {"projection_s", number(r.projection_s)},
          {"observed_feasible", r.observed_feasible}, {"admissible_set_empty", r.admissible_set_empty},
          {"seed", r.seed}, {"n_requested", r.n_requested}, {"n_sampled", r.n_sampled}, {"n_failed", r.n_failed},
          {"n_weak", r.n_weak}, {"n_strong", r.n_strong},
          {"mean_relative_width_weak", number(r.mean_relative_width_weak)},
          {"mean_relative_width_strong", number(r.mean_relative_width_strong)},
          {"mean_relative_width", number(r.mean_relative_width)},
          {"relative_width_stats", stats_json(r.relative_width_stats)}, {"width_stats", stats_json(r.width_stats)},
          {"optimizer_tol", r.optimizer_tol},
          {"range_solver", r.range_solver}, {"lp_factor", r.lp_factor}, {"threads", r.threads}, {"analyse_s", number(r.analyse_s)},
          {"warm_start", r.warm_start}, {"build_s", number(r.build_s)}, {"distance_s", number(r.distance_s)},
          {"ranges_s", number(r.ranges_s)}, {"mean_range_s", number(r.mean_range_s)}, {"total_s", number(r.total_s)},
          {"total_iterations", r.total_iterations}, {"ranges", ranges}};
      j.update(input_json(s));  // source, state, and the LAMMPS dump names
      write_output_file(o->json, j.dump(2) + "\n", "--json");
    }
    if (r.n_failed > 0) {
      fmt::print(stderr, "jamkit indeterminacy: {} of {} ranges not solved{}\n", r.n_failed, r.n_sampled,
                 r.admissible_set_empty ? " (no admissible force state has the observed stress)" : "");
      return static_cast<int>(core::ExitCode::not_converged);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
