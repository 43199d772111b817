// jamkit analyze — contact-network observables of jamkit run states or LAMMPS dumps
// (docs/analysis.md; output contract docs/analysis-output.md; LAMMPS recipe docs/lammps.md).
//
//   jamkit analyze run.h5 --state 3 --json s3.json
//   jamkit analyze run.h5 --all --json all.json --csv all.csv
//   jamkit analyze --lammps-atoms atoms.dump --lammps-contacts contacts.dump --mu 0.5 --json l.json
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "analysis_output.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"

namespace jamkit::apps {

namespace {

struct AnalyzeArgs {
  PackingInputArgs in;  // run file + --state, or LAMMPS dumps; --mu
  bool all = false;
  std::string json, csv, hist;
  bool no_hist = false;
  bool rigidity = false;  // also the equilibrium matrix's rank and indeterminacy per state
  bool clusters = false;  // also the rigid clusters by the pebble game per state
  network::NetworkOptions net;  // rattler rule, mobilization threshold (mu: --mu or the state's)
  network::AnalysisOptions opt;
};

// An existing --hist target must be HDF5 (its signature at offset 0 or at a user-block
// boundary 512, 1024, ...), so that a typo does not end as an internal HDF5 error.
void check_hist_target(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // created by the write
  static const char sig[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  for (std::streamoff off = 0; off <= 8192; off = off == 0 ? 512 : 2 * off) {
    char buf[8] = {};
    in.seekg(off);
    if (!in.read(buf, 8)) break;
    if (std::equal(buf, buf + 8, sig)) return;
  }
  throw core::InputError(path, 0, "--hist", path, "exists and is not an HDF5 file");
}

int run_analyze(const AnalyzeArgs& a, const GlobalOptions& g) {
  a.in.validate({{"--all", a.all}});
  if (a.all && a.in.state >= 0) throw core::InputError("", 0, "--state", std::to_string(a.in.state), "not with --all");
  a.net.validate();
  a.opt.validate();
  // Outputs never replace an input; the histograms go only where --hist says (the run file
  // itself when it is named: then under its writer lock, its states untouched).
  const bool write_hist = !a.hist.empty() && !a.no_hist;
  const std::vector<NamedInput> inputs = {{a.in.run, "the run file"},
                                          {a.in.lammps_atoms, "--lammps-atoms"},
                                          {a.in.lammps_contacts, "--lammps-contacts"}};
  check_output(a.json, "--json", inputs);
  check_output(a.csv, "--csv", inputs);
  if (write_hist) {
    check_output(a.hist, "--hist",
                 same_file(a.hist, a.in.run) ? std::vector<NamedInput>{inputs[1], inputs[2]} : inputs,
                 Existing::update);
    check_hist_target(a.hist);
  }
  for (auto [x, y] : {std::pair{&a.json, &a.csv}, std::pair{&a.json, &a.hist}, std::pair{&a.csv, &a.hist}})
    if (!x->empty() && (*x == *y || same_file(*x, *y)))
      throw core::InputError(*x, 0, "--json/--csv/--hist", *x, "two outputs name the same file");
  const bool quiet = g.quiet, verbose = g.verbose;

  std::vector<nlohmann::ordered_json> objects;
  std::map<std::string, core::NamedArrays> groups;
  std::string source;

  if (a.in.lammps()) {
    const LammpsInput in = read_lammps_input(a.in);
    const core::LammpsImport& imp = in.imp;
    const core::LammpsContactColumns& columns = in.columns;
    source = a.in.lammps_contacts;
    // One network, shared by the analysis and the rigidity.
    const network::ForceNetwork net =
        network::build_force_network(imp.packing, network_options(a.net, a.in.mu, imp.packing, "", source));
    const auto r = network::analyze(net, a.opt);
    auto j = state_json(r, source, -1);
    if (a.rigidity) j["rigidity"] = rigidity_json(network::analyze_rigidity(net, network::RigidityOptions{}));
    if (a.clusters) j["clusters"] = clusters_json(network::rigid_clusters(net, network::ClusterOptions{}));
    j["lammps_atoms"] = a.in.lammps_atoms;
    j["lammps_timestep"] = imp.timestep;
    j["lammps_contact_columns"] = columns.to_string();
    j["lammps_contact_rows"] = imp.n_contact_rows;
    j["lammps_max_dist_mismatch"] = std::isfinite(imp.max_dist_mismatch) ? nlohmann::ordered_json(imp.max_dist_mismatch) : nlohmann::ordered_json(nullptr);
    if (!quiet) fmt::print("{}", summary_text(r, fmt::format("{} (LAMMPS, timestep {})", source, imp.timestep), verbose));
    if (!quiet && a.rigidity) fmt::print("{}", rigidity_text(j));
    if (!quiet && a.clusters) fmt::print("{}", clusters_text(j));
    if (!imp.tangential && r.frictional && !quiet)
      fmt::print("  note: the contact layout has no ftx, fty: tangential forces taken as 0\n");
    objects.push_back(std::move(j));
    if (write_hist) groups = histogram_groups(r, histogram_base(-1));
  } else {
    core::RunReader reader(a.in.run);
    source = a.in.run;
    if (reader.n_states() == 0) throw core::InputError(a.in.run, 0, "states", "0", "the run holds no state");
    std::vector<std::size_t> states;
    if (a.all) {
      for (std::size_t k = 0; k < reader.n_states(); ++k) states.push_back(k);
    } else {
      const std::size_t k = a.in.state >= 0 ? static_cast<std::size_t>(a.in.state) : reader.n_states() - 1;
      states.push_back(k);  // read_state names the valid range when k is out of it
    }
    const network::RigidityOptions rigidity;  // of the same network as the analysis (analyze_run)
    const network::ClusterOptions cluster_options;
    auto res = analyze_run(reader, states, a.net, a.opt, a.in.mu, write_hist, g.verbosity(),
                           [&](std::size_t k, const network::AnalysisReport& r) {
                             if (!quiet && !a.all)
                               fmt::print("{}", summary_text(r, fmt::format("{} state {}", a.in.run, k), verbose));
                           },
                           a.rigidity ? &rigidity : nullptr, a.clusters ? &cluster_options : nullptr);
    objects = std::move(res.states);
    groups = std::move(res.groups);
    if (!quiet && a.all) fmt::print("{}{}", table_text(objects), scaling_text(scaling_json(objects)));
    if (!quiet && !a.all && a.rigidity) fmt::print("{}", rigidity_text(objects.front()));
    if (!quiet && !a.all && a.clusters) fmt::print("{}", clusters_text(objects.front()));
  }

  if (!a.json.empty()) {
    nlohmann::ordered_json out = a.all ? run_json(source, objects) : objects.front();
    if (a.all) out["scaling"] = scaling_json(objects);  // phi_J and the exponents over the run
    write_text_file(a.json, out.dump(2) + "\n", "--json");
  }
  if (!a.csv.empty()) write_text_file(a.csv, csv_table(objects), "--csv");
  if (!groups.empty()) {
    const std::string& target = a.hist;
    try {
      core::write_named_arrays(target, groups);
    } catch (const core::InputError& e) {
      // A full disk, a read-only folder, a run file another writer holds: the JSON and CSV
      // are written; say how to go on.
      throw core::InputError(target, 0, "--hist", target,
                             fmt::format("cannot write the histograms ({}): give --hist FILE elsewhere", e.what()));
    }
    if (verbose) fmt::print("histograms written to {}:/analysis\n", target);
  }
  return 0;
}

}  // namespace

Runner add_analyze(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("analyze", "Analyse the contact network of a packing");
  auto a = std::make_shared<AnalyzeArgs>();
  add_packing_input_options(*cmd, a->in);
  cmd->add_flag("--all", a->all, "Analyse every state of the run: one table against <xi_n>");
  cmd->add_option("--json", a->json, "Write the results as JSON");
  cmd->add_option("--csv", a->csv, "Write the results as CSV (one row per state)");
  cmd->add_option("--hist", a->hist,
                  "HDF5 file for the histograms (default: none; naming the run file itself writes them into it)");
  cmd->add_flag("--no-hist", a->no_hist, "Do not write histograms (the default; overrides --hist)");
  cmd->add_flag("--rigidity", a->rigidity,
                "Also the equilibrium matrix per state: rank, degree of force indeterminacy, floppy modes (SPQR)");
  cmd->add_flag("--clusters", a->clusters,
                "Also the rigid clusters per state (pebble game; frictional: Henkes et al.'s double bonds; "
                "docs/rigidity.md)");
  cmd->add_option("--mobilized-threshold", a->net.mobilized_threshold, "eta above this is fully mobilized")
      ->check(finite_in(1e-300, 1.0))
      ->capture_default_str();
  cmd->add_option("--rattler-min-contacts", a->net.rattler_min_contacts,
                  "Rattler: fewer than this many force-bearing contacts (0 = 2 frictional, 3 frictionless)")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  const auto bins = CLI::Range(1, 1000000);
  cmd->add_option("--bins", a->opt.lin_bins, "Linear bins of f~n and f~t")->check(bins)->capture_default_str();
  cmd->add_option("--log-bins", a->opt.log_bins, "Logarithmic bins of f~n and f~t")->check(bins)->capture_default_str();
  cmd->add_option("--log-min", a->opt.log_min, "Lowest logarithmic edge of f~n and f~t, in (0, 1)")
      ->check(finite_in(1e-300, 0.999999))
      ->capture_default_str();
  cmd->add_option("--eta-bins", a->opt.eta_bins, "Bins of eta in [0, 1]")->check(bins)->capture_default_str();
  cmd->add_flag("!--no-fits", a->opt.fits, "Skip the fits of P(f~n) and P(f~t)");
  cmd->add_option("--fit-bins", a->opt.fit.bins, "Histogram bins of the fits (0: automatic, n^(1/3))")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--bootstrap", a->opt.fit.bootstrap_resamples,
                  "Bootstrap resamples over contacts for the fit errors (0: none)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  add_fit_weights_option(*cmd, a->opt.fit.variance);
  cmd->add_option("--fit-seed", a->opt.fit.seed, "Seed of the bootstrap")
      ->check(integer_in(0, 18446744073709551615ULL))
      ->capture_default_str();
  return [a, &g] { return run_analyze(*a, g); };
}

}  // namespace jamkit::apps
