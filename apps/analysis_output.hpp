// Turning network::AnalysisReport values into the output contract of docs/analysis-output.md:
// the per-state JSON object, the CSV table, the HDF5 histogram groups, the terminal summary.
// Shared by `jamkit analyze` and `jamkit report` (which runs the analysis in-process).
//
//   auto r = network::analyze(network::build_force_network(packing, net_opt), opt);
//   nlohmann::ordered_json j = apps::state_json(r, "run.h5", 3);   // extend: j["fit_fn"] = ...
//   core::write_named_arrays("run.h5", apps::histogram_groups(r, apps::histogram_base(3)));
//   std::string csv = apps::csv_table({j, ...});
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

// CLI11 is declared only: its header costs ~10 CPU s per unit, and only the command units
// (apps/commands.hpp) and the option definitions need it.
namespace CLI {
class App;
class Option;
class Validator;
}  // namespace CLI

#include "progress.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/network/analysis.hpp"
#include "jamkit/network/clusters.hpp"
#include "jamkit/network/rigidity.hpp"
#include "jamkit/network/scaling.hpp"

namespace jamkit::apps {

// mu for the analysis of a state: `override_mu` when given (not NaN), else the state's
// `friction` attribute, else the scene text's contact.friction. Throws InputError naming
// `source` and asking for --mu when none is known.
// `used` (optional) receives where mu came from: "--mu", "state attribute" or "scene text".
double resolve_friction(double override_mu, const core::Packing& p, const std::string& scene_text,
                        const std::string& source, std::string* used = nullptr);

// `base` with mu resolved as above (friction and friction_source set): the options of the one
// network of a state, which every part of its analysis then shares.
network::NetworkOptions network_options(const network::NetworkOptions& base, double override_mu,
                                        const core::Packing& p, const std::string& scene_text,
                                        const std::string& source);

// The JSON object of one state with every contract key (NaN -> null, count -1 -> null).
// state < 0 writes "state": null (imported packings). With `info` (a stored state's record)
// it adds what the generating run recorded: state_mean_overlap, max_residual,
// max_torque_residual, tol, termination. The one place per-state keys are made: add further
// keys (fits) to the returned object.
nlohmann::ordered_json state_json(const network::AnalysisReport& r, const std::string& source,
                                  std::int64_t state, const core::StateInfo* info = nullptr);

// The stress and fabric keys of a state (docs/analysis-output.md): "stress" {xx, yy, xy, yx},
// "pressure", "shear_stress", "fabric" {xx, yy, xy}, "fabric_anisotropy", "fabric_angle"
// (NaN -> null). state_json calls it; self-contained so other JSON builders can reuse it.
void add_stress_json(nlohmann::ordered_json& j, const network::StressFabric& s);

// One CSV row per object: columns are the union of scalar keys in first-seen order, nested
// objects flattened as `a.b`, null -> NaN, strings quoted when needed. Header line first.
std::string csv_table(const std::vector<nlohmann::ordered_json>& states);

// HDF5 group of a state's histograms: /analysis/states/<k> (state < 0: /analysis/lammps).
std::string histogram_base(std::int64_t state);

// A state's rigidity (network::analyze_rigidity) as the compact, CSV-flat object stored under
// "rigidity" in its analysis JSON: the non-rattlers and contacts it counts, the frictional variant's equations, unknowns, rank,
// indeterminacy, floppy modes, counting estimate, |Af|/|f| and rank seconds, the frictionless
// variant's rank, indeterminacy, floppy modes and counting estimate (prefix frictionless_),
// the rank tolerance and backend. Not computed -> null.
nlohmann::ordered_json rigidity_json(const network::RigidityReport& r);
// One line of it for the terminal ("" when the state JSON has no "rigidity").
std::string rigidity_text(const nlohmann::ordered_json& state);

// A state's rigid clusters (network::rigid_clusters; docs/rigidity.md, "Rigid clusters") as the
// object stored under "clusters": variant, n_clusters, n_nontrivial_clusters, largest_size,
// largest_fraction, floppy_modes, floppy_modes_total, independent_bonds, redundant_bonds, bonds,
// unbalanced_tight_events, seconds; with `per_contact` also the arrays contact_cluster (per
// stored contact, -1 outside the network), cluster_size and size_histogram. Self-contained.
nlohmann::ordered_json clusters_json(const network::ClusterReport& c, bool per_contact = false);
// One line of it for the terminal ("" when the state JSON has no "clusters").
std::string clusters_text(const nlohmann::ordered_json& state);

// Groups to write with core::write_named_arrays(path, groups): `base` itself (attributes only;
// writing it first replaces any older analysis of the state), then base/hist_fn_lin, ...,
// base/scatter. Histograms that are undefined for the state (f~t without tangential force,
// eta when frictionless, everything without contacts) are left out.
std::map<std::string, core::NamedArrays> histogram_groups(const network::AnalysisReport& r,
                                                          const std::string& base);

// Analyses `states` of a run file, as `jamkit analyze` and `jamkit report` both do: for each
// state, one network::ForceNetwork (network_options(net, mu_override, ...)), network::analyze
// of it (fits included when opt.fits), its JSON object (state_json) and, with `histograms`, its
// histogram groups. `on_state` (optional) sees each report as it is made (for terminal
// summaries). With `rigidity` (not null), each state also gets network::analyze_rigidity of the
// same network, stored under "rigidity" (rigidity_json); with `clusters` (not null), its rigid
// clusters by the pebble game, under "clusters" (clusters_json).
struct RunAnalysis {
  std::vector<nlohmann::ordered_json> states;
  std::map<std::string, core::NamedArrays> groups;
};
RunAnalysis analyze_run(const core::RunReader& run, const std::vector<std::size_t>& states,
                        const network::NetworkOptions& net, const network::AnalysisOptions& opt,
                        double mu_override, bool histograms,
                        apps::Verbosity verbosity,
                        const std::function<void(std::size_t, const network::AnalysisReport&)>& on_state = {},
                        const network::RigidityOptions* rigidity = nullptr,
                        const network::ClusterOptions* clusters = nullptr);

// One state as analyze_run analyses it: its network (network_options(net, mu_override, p,
// scene_text, where); `where` names the state in messages), network::analyze, state_json(r,
// source, state, info), with `rigidity` (not null) "rigidity" of the same network and with
// `clusters` (not null) its rigid clusters, "clusters" (clusters_json). `report` and
// `cluster_report` (optional) receive the reports. The Python module (python/module.cpp)
// calls it for packings of numpy arrays, so that both give the same object.
nlohmann::ordered_json analyze_state(const core::Packing& p, const core::StateInfo* info,
                                     const std::string& source, std::int64_t state,
                                     const std::string& where, const std::string& scene_text,
                                     const network::NetworkOptions& net,
                                     const network::AnalysisOptions& opt, double mu_override,
                                     const network::RigidityOptions* rigidity,
                                     network::AnalysisReport* report = nullptr,
                                     const network::ClusterOptions* clusters = nullptr,
                                     network::ClusterReport* cluster_report = nullptr);

// Jamming scaling over the states (network::fit_jamming_scaling of their packing_fraction,
// pressure, delta_z, mean_overlap; docs/analysis.md, "Jamming scaling"): the object stored as
// "scaling" beside "states" in the --all JSON: n_states, phi_J, phi_J_error, and the fits
// pressure, delta_z (against phi - phi_J), pressure_vs_overlap, delta_z_vs_overlap, each
// {fitted, n, exponent, exponent_error, prefactor, log_prefactor_error, rms_log_residual}.
nlohmann::ordered_json scaling_json(const std::vector<nlohmann::ordered_json>& states);
// One fit of it: {fitted, skipped_because (when not fitted), n, exponent, exponent_error,
// prefactor, log_prefactor_error, rms_log_residual}.
nlohmann::ordered_json power_law_json(const network::PowerLawFit& fit);
// Two lines of it for the terminal.
std::string scaling_text(const nlohmann::ordered_json& scaling);

// The --all JSON document: {"source": source, "states": [...]}.
nlohmann::ordered_json run_json(const std::string& source, const std::vector<nlohmann::ordered_json>& states);

// --fit-weights mighell|observed: the variance behind the fits' weights (docs/fits.md).
void add_fit_weights_option(CLI::App& cmd, network::BinVariance& variance);

// Writes a text file; a failure is an InputError naming `flag` and the path.
void write_text_file(const std::string& path, const std::string& text, const char* flag);

// Terminal output: a few lines for one state; `verbose` adds every number and the timings.
std::string summary_text(const network::AnalysisReport& r, const std::string& title, bool verbose);
// One table over states (state, <xi_n>, z, z_iso, delta_z, ...), header included.
std::string table_text(const std::vector<nlohmann::ordered_json>& states);

}  // namespace jamkit::apps
