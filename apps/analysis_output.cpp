#include "analysis_output.hpp"
#include "output_path.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/scene.hpp"
#include "fit_json.hpp"

namespace jamkit::apps {

namespace {

using nlohmann::ordered_json;

ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }
ordered_json count(std::int64_t v) { return v >= 0 ? ordered_json(v) : ordered_json(nullptr); }

void flatten(const ordered_json& j, const std::string& prefix,
             std::vector<std::pair<std::string, const ordered_json*>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) flatten(*it, key, out);
    else if (!it->is_array()) out.emplace_back(key, &*it);
  }
}

std::string csv_cell(const ordered_json* v) {
  if (v == nullptr || v->is_null()) return "NaN";
  if (v->is_boolean()) return v->get<bool>() ? "true" : "false";
  if (v->is_number_integer()) return std::to_string(v->get<std::int64_t>());
  if (v->is_number()) return fmt::format("{}", v->get<double>());
  const std::string s = v->is_string() ? v->get<std::string>() : v->dump();
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q(1, '"');
  for (char ch : s) {
    q += ch;
    if (ch == '"') q += ch;  // a quote inside a cell is doubled
  }
  q += '"';
  return q;
}

core::NamedArrays histogram_arrays(const network::Histogram& h) {
  core::NamedArrays a;
  a.columns["edges"] = h.edges;
  a.columns["centers"] = h.centers();
  a.columns["counts"] = h.counts;
  a.columns["density"] = h.density();
  a.columns["density_error"] = h.density_error();
  a.attributes["n_samples"] = static_cast<double>(h.n_samples);
  a.attributes["underflow"] = static_cast<double>(h.underflow);
  a.attributes["overflow"] = static_cast<double>(h.overflow);
  a.text_attributes["binning"] = h.logarithmic ? "logarithmic" : "linear";
  return a;
}

std::string fmt_num(double v, const char* spec = "{:.4g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("n/a");
}
std::string fmt_count(std::int64_t v) { return v >= 0 ? std::to_string(v) : std::string("n/a"); }

}  // namespace

double resolve_friction(double override_mu, const core::Packing& p, const std::string& scene_text,
                        const std::string& source, std::string* used) {
  std::string dummy;
  std::string& where = used != nullptr ? *used : dummy;
  if (!std::isnan(override_mu)) {
    if (!(std::isfinite(override_mu) && override_mu >= 0.0))
      throw core::InputError("", 0, "--mu", core::format_value(override_mu), "must be finite and >= 0");
    where = "--mu";
    return override_mu;
  }
  if (std::isfinite(p.friction)) {
    where = "state attribute";
    return p.friction;
  }
  if (!scene_text.empty()) {
    try {
      where = "scene text";
      return core::parse_scene(scene_text, source + ": scene").contact.friction;
    } catch (const core::InputError& e) {
      throw core::InputError(source, 0, "friction", "",
                             fmt::format("not recorded, and the stored scene does not parse ({}): "
                                         "give --mu (0 for frictionless)", e.what()));
    }
  }
  throw core::InputError(source, 0, "friction", "",
                         "not recorded (no `friction` attribute, no scene text): give --mu "
                         "(0 for frictionless)");
}

network::NetworkOptions network_options(const network::NetworkOptions& base, double override_mu,
                                        const core::Packing& p, const std::string& scene_text,
                                        const std::string& source) {
  network::NetworkOptions o = base;
  o.friction = resolve_friction(override_mu, p, scene_text, source, &o.friction_source);
  return o;
}

ordered_json state_json(const network::AnalysisReport& r, const std::string& source,
                        std::int64_t state, const core::StateInfo* info) {
  ordered_json j;
  j["source"] = source;
  j["state"] = state >= 0 ? ordered_json(state) : ordered_json(nullptr);
  j["n_particles"] = count(r.n_particles);
  j["n_rattlers"] = count(r.n_rattlers);
  j["n_contacts"] = count(r.n_contacts);
  j["z"] = num(r.z);
  j["n_mobilized"] = count(r.n_mobilized);
  j["z_iso"] = num(r.z_iso);
  j["delta_z"] = num(r.delta_z);
  j["mean_overlap"] = num(r.mean_overlap);
  j["packing_fraction"] = num(r.packing_fraction);
  j["friction"] = num(r.friction);
  j["mean_fn"] = num(r.mean_fn);
  j["mean_ft"] = num(r.mean_ft);
  j["fn_sigma"] = num(r.fn_sigma);
  j["fn_skewness"] = num(r.fn_skewness);
  j["fn_excess_kurtosis"] = num(r.fn_excess_kurtosis);
  j["ft_sigma"] = num(r.ft_sigma);
  j["ft_skewness"] = num(r.ft_skewness);
  j["ft_excess_kurtosis"] = num(r.ft_excess_kurtosis);
  j["rf_weak"] = num(r.rf_weak);
  j["rf_strong"] = num(r.rf_strong);
  j["pearson_weak"] = num(r.pearson_weak);
  j["pearson_strong"] = num(r.pearson_strong);
  j["triangles"] = count(r.triangles);
  j["n_weak"] = count(r.n_weak);
  j["n_strong"] = count(r.n_strong);
  j["z_weak"] = num(r.z_weak);
  j["z_strong"] = num(r.z_strong);
  j["rattler_rule"] = r.rattler_rule;
  j["mobilized_threshold"] = num(r.mobilized_threshold);
  // Beyond the contract.
  j["frictional"] = r.frictional;
  j["friction_source"] = r.friction_source;
  j["n_nonrattlers"] = count(r.n_nonrattlers);
  j["n_force_contacts"] = count(r.n_force_contacts);
  j["z_all"] = num(r.z_all);
  j["rattler_min_contacts"] = count(r.rattler_min_contacts);
  j["rattler_cascade_rounds"] = count(r.rattler_cascade_rounds);
  j["mean_eta"] = num(r.mean_eta);
  j["n_eta_above_one"] = count(r.n_eta_above_one);
  j["max_overlap_mismatch"] = num(r.max_overlap_mismatch);
  add_stress_json(j, r.stress);
  if (info != nullptr) {
    // The generating run's record: its <xi_n> may differ from mean_overlap above when its
    // contact list holds pairs without force.
    j["state_mean_overlap"] = num(info->mean_overlap);
    j["max_residual"] = num(info->max_residual);
    j["max_torque_residual"] = num(info->max_torque_residual);
    j["tol"] = num(info->tol);
    j["termination"] = info->termination;
  }
  if (r.fitted) {
    j["fit_weights"] = network::to_string(r.fit_variance);
    add_fit_json(j, r.fit_fn, r.fit_ft);
  }
  j["seconds"] = {{"graph", num(r.graph_s)}, {"stats", num(r.stats_s)},
                  {"histograms", num(r.hist_s)}, {"fits", num(r.fit_s)}, {"total", num(r.total_s)}};
  return j;
}

void add_stress_json(ordered_json& j, const network::StressFabric& s) {
  j["stress"] = {{"xx", num(s.xx)}, {"yy", num(s.yy)}, {"xy", num(s.xy)}, {"yx", num(s.yx)}};
  j["pressure"] = num(s.pressure);
  j["shear_stress"] = num(s.shear_stress);
  j["fabric"] = {{"xx", num(s.fabric_xx)}, {"yy", num(s.fabric_yy)}, {"xy", num(s.fabric_xy)}};
  j["fabric_anisotropy"] = num(s.fabric_anisotropy);
  j["fabric_angle"] = num(s.fabric_angle);
}

std::string csv_table(const std::vector<ordered_json>& states) {
  std::vector<std::string> cols;
  std::vector<std::vector<std::pair<std::string, const ordered_json*>>> flat(states.size());
  for (std::size_t s = 0; s < states.size(); ++s) {
    flatten(states[s], "", flat[s]);
    for (const auto& [k, v] : flat[s])
      if (std::find(cols.begin(), cols.end(), k) == cols.end()) cols.push_back(k);
  }
  std::string out;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (c) out += ',';
    out += cols[c];
  }
  out += "\n";
  for (const auto& row : flat) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const ordered_json* v = nullptr;
      for (const auto& [k, val] : row)
        if (k == cols[c]) v = val;
      if (c) out += ',';
      out += csv_cell(v);
    }
    out += "\n";
  }
  return out;
}

std::string histogram_base(std::int64_t state) {
  return state >= 0 ? fmt::format("/analysis/states/{}", state) : std::string("/analysis/lammps");
}

std::map<std::string, core::NamedArrays> histogram_groups(const network::AnalysisReport& r,
                                                          const std::string& base) {
  std::map<std::string, core::NamedArrays> g;
  // The base group sorts before its children, so writing the map in order first replaces the
  // state's old analysis, then adds the new subgroups.
  core::NamedArrays& b = g[base];
  b.attributes["friction"] = r.friction;
  b.attributes["mobilized_threshold"] = r.mobilized_threshold;
  b.attributes["n_force_contacts"] = static_cast<double>(r.n_force_contacts);
  b.text_attributes["rattler_rule"] = r.rattler_rule;
  const std::pair<const char*, const network::Histogram*> hists[] = {
      {"hist_fn_lin", &r.hist_fn_lin},   {"hist_fn_log", &r.hist_fn_log},
      {"hist_ft_lin", &r.hist_ft_lin},   {"hist_ft_log", &r.hist_ft_log},
      {"hist_eta_lin", &r.hist_eta_lin}, {"hist_eta_weak", &r.hist_eta_weak},
      {"hist_eta_strong", &r.hist_eta_strong}};
  for (const auto& [name, h] : hists)
    if (!h->empty()) g[base + "/" + name] = histogram_arrays(*h);
  if (!r.scatter_fn_normalized.empty()) {
    core::NamedArrays& s = g[base + "/scatter"];
    s.columns["fn_normalized"] = r.scatter_fn_normalized;
    if (!r.scatter_eta.empty()) s.columns["eta"] = r.scatter_eta;
    s.attributes["n_samples"] = static_cast<double>(r.scatter_fn_normalized.size());
  }
  return g;
}

std::string summary_text(const network::AnalysisReport& r, const std::string& title, bool verbose) {
  std::string s = fmt::format("{}: N = {}, N' = {} ({} rattlers; {}), Nc = {}\n", title,
                              r.n_particles, r.n_nonrattlers, r.n_rattlers, r.rattler_rule, r.n_contacts);
  if (r.n_force_contacts == 0) return s + "  no force-bearing contact: an unjammed state\n";
  s += fmt::format("  <xi_n> = {}  phi = {}  mu = {}\n", fmt_num(r.mean_overlap), fmt_num(r.packing_fraction, "{:.5f}"),
                   fmt_num(r.friction));
  s += fmt::format("  z = {}  z_iso = {} (N_m = {}, eta > {})  delta_z = {}  triangles = {}\n",
                   fmt_num(r.z, "{:.4f}"), fmt_num(r.z_iso, "{:.4f}"), fmt_count(r.n_mobilized),
                   r.mobilized_threshold, fmt_num(r.delta_z, "{:.4f}"), fmt_count(r.triangles));
  s += fmt::format("  f~n: <fn> = {}  sigma = {}  skewness = {}  excess kurtosis = {}\n",
                   fmt_num(r.mean_fn), fmt_num(r.fn_sigma), fmt_num(r.fn_skewness), fmt_num(r.fn_excess_kurtosis));
  s += fmt::format("  f~t: <|ft|> = {}  sigma = {}  skewness = {}  excess kurtosis = {}\n",
                   fmt_num(r.mean_ft), fmt_num(r.ft_sigma), fmt_num(r.ft_skewness), fmt_num(r.ft_excess_kurtosis));
  s += fmt::format("  weak/strong: {} / {} contacts, z {} / {}, R_f {} / {}, pearson(fn, eta) {} / {}\n",
                   r.n_weak, r.n_strong, fmt_num(r.z_weak, "{:.4f}"), fmt_num(r.z_strong, "{:.4f}"),
                   fmt_num(r.rf_weak), fmt_num(r.rf_strong), fmt_num(r.pearson_weak), fmt_num(r.pearson_strong));
  if (r.fitted) s += "  " + fit_brief(r.fit_fn, r.fit_ft) + "\n";
  if (verbose) {
    s += fmt::format("  force sample (fn > 0, rattlers included) = {}, z_all = {}, cascade rounds = {}\n",
                     r.n_force_contacts, fmt_num(r.z_all, "{:.4f}"), r.rattler_cascade_rounds);
    s += fmt::format("  <eta> = {}, eta > 1 (Coulomb violations) = {}, max overlap mismatch = {}\n",
                     fmt_num(r.mean_eta), fmt_count(r.n_eta_above_one), fmt_num(r.max_overlap_mismatch, "{:.3g}"));
    s += fmt::format("  seconds: graph {:.2e}, stats {:.2e}, histograms {:.2e}, fits {:.2e}, total {:.2e}\n",
                     r.graph_s, r.stats_s, r.hist_s, r.fit_s, r.total_s);
  }
  if (r.n_eta_above_one > 0)
    s += fmt::format("  warning: {} contacts exceed the Coulomb limit (eta > 1): is mu = {} right?\n",
                     r.n_eta_above_one, r.friction);
  return s;
}

ordered_json rigidity_json(const network::RigidityReport& r) {
  const auto count = [](const network::VariantReport& v, std::int64_t x) { return v.computed ? ordered_json(x) : ordered_json(nullptr); };
  const auto real = [](const network::VariantReport& v, double x) {
    return v.computed && std::isfinite(x) ? ordered_json(x) : ordered_json(nullptr);
  };
  const network::VariantReport& f = r.frictional;
  const network::VariantReport& n = r.frictionless;
  ordered_json j;
  j["n_nonrattlers"] = r.n_nonrattlers;  // under the rigidity's rattler rule (rattler_rule)
  j["n_contacts"] = r.n_contacts;
  j["rattler_rule"] = r.rattler_rule;
  j["equations"] = count(f, f.equations);
  j["unknowns"] = count(f, f.unknowns);
  j["rank"] = count(f, f.rank);
  j["indeterminacy"] = count(f, f.indeterminacy);
  j["floppy_modes"] = count(f, f.floppy_modes);
  j["counting_estimate"] = count(f, f.counting_estimate);
  j["residual"] = real(f, f.residual);
  j["rank_s"] = real(f, f.rank_s);
  j["termination"] = f.computed ? f.termination : f.skipped_because;
  j["frictionless_rank"] = count(n, n.rank);
  j["frictionless_indeterminacy"] = count(n, n.indeterminacy);
  j["frictionless_floppy_modes"] = count(n, n.floppy_modes);
  j["frictionless_counting_estimate"] = count(n, n.counting_estimate);
  j["rank_tolerance"] = real(f, f.tolerance_used);
  j["rank_backend"] = r.rank_backend;
  return j;
}

ordered_json clusters_json(const network::ClusterReport& c, bool per_contact) {
  ordered_json j;
  j["variant"] = c.variant;
  j["n_clusters"] = count(c.n_clusters);
  j["n_nontrivial_clusters"] = count(c.n_nontrivial_clusters);
  j["largest_size"] = count(c.largest_size);
  j["largest_fraction"] = num(c.largest_fraction);
  j["floppy_modes"] = c.n_clusters >= 0 ? ordered_json(c.floppy_modes) : ordered_json(nullptr);
  j["floppy_modes_total"] = count(c.floppy_modes_total);
  j["independent_bonds"] = count(c.independent_bonds);
  j["redundant_bonds"] = count(c.redundant_bonds);
  j["bonds"] = count(c.bonds);
  j["unbalanced_tight_events"] = count(c.unbalanced_tight_events);
  j["seconds"] = num(c.total_s);
  if (per_contact) {
    j["size_histogram"] = c.size_histogram;  // [s]: clusters of s particles
    j["cluster_size"] = c.cluster_size;
    j["contact_cluster"] = c.contact_cluster;
  }
  return j;
}

std::string clusters_text(const ordered_json& state) {
  const auto it = state.find("clusters");
  if (it == state.end() || !it->is_object()) return "";
  const ordered_json& c = *it;
  const auto get = [&](const char* k) {
    const auto v = c.find(k);
    if (v == c.end() || v->is_null()) return std::string("n/a");
    return v->is_number_integer() ? std::to_string(v->get<std::int64_t>()) : fmt::format("{:.4g}", v->get<double>());
  };
  return fmt::format("  clusters ({} pebble game): {} clusters ({} of 3+ particles), largest {} particles ({} of N); "
                     "independent bonds {} of {}, floppy modes {}\n",
                     c.value("variant", std::string("?")), get("n_clusters"), get("n_nontrivial_clusters"),
                     get("largest_size"), get("largest_fraction"), get("independent_bonds"), get("bonds"),
                     get("floppy_modes"));
}

namespace {
std::string cell(const ordered_json& j, const char* key, const char* spec) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return std::string("n/a");
  if (it->is_number_integer()) return std::to_string(it->get<std::int64_t>());
  return fmt::format(fmt::runtime(spec), it->get<double>());
}
}  // namespace

std::string rigidity_text(const ordered_json& state) {
  const auto it = state.find("rigidity");
  if (it == state.end() || !it->is_object()) return "";
  const ordered_json& r = *it;
  return fmt::format("  rigidity: rank {} of {} equations, indeterminacy {} (counting {}), floppy modes {}; "
                     "frictionless: indeterminacy {} (counting {}); |Af|/|f| {}, {} s\n",
                     cell(r, "rank", "{}"), cell(r, "equations", "{}"), cell(r, "indeterminacy", "{}"),
                     cell(r, "counting_estimate", "{}"), cell(r, "floppy_modes", "{}"),
                     cell(r, "frictionless_indeterminacy", "{}"), cell(r, "frictionless_counting_estimate", "{}"),
                     cell(r, "residual", "{:.2e}"), cell(r, "rank_s", "{:.2f}"));
}

std::string table_text(const std::vector<ordered_json>& states) {
  const bool rigidity = std::any_of(states.begin(), states.end(), [](const ordered_json& j) { return j.contains("rigidity"); });
  std::string s = fmt::format("{:>5} {:>10} {:>7} {:>7} {:>7} {:>8} {:>8} {:>7} {:>7} {:>8} {:>8}", "state",
                              "<xi_n>", "z", "z_iso", "dz", "rattlers", "contacts", "sig_fn", "sig_ft",
                              "rf_weak", "rf_strong");
  s += rigidity ? fmt::format(" {:>8} {:>8} {:>7}\n", "indet", "counting", "floppy") : "\n";
  static const ordered_json none = ordered_json::object();
  for (const auto& j : states) {
    s += fmt::format("{:>5} {:>10} {:>7} {:>7} {:>7} {:>8} {:>8} {:>7} {:>7} {:>8} {:>8}",
                     cell(j, "state", "{}"), cell(j, "mean_overlap", "{:.3e}"), cell(j, "z", "{:.4f}"),
                     cell(j, "z_iso", "{:.4f}"), cell(j, "delta_z", "{:.4f}"), cell(j, "n_rattlers", "{}"),
                     cell(j, "n_contacts", "{}"), cell(j, "fn_sigma", "{:.4f}"), cell(j, "ft_sigma", "{:.4f}"),
                     cell(j, "rf_weak", "{:.4f}"), cell(j, "rf_strong", "{:.4f}"));
    if (rigidity) {
      const ordered_json& r = j.contains("rigidity") ? j["rigidity"] : none;
      s += fmt::format(" {:>8} {:>8} {:>7}", cell(r, "indeterminacy", "{}"), cell(r, "counting_estimate", "{}"),
                       cell(r, "floppy_modes", "{}"));
    }
    s += "\n";
  }
  return s;
}

nlohmann::ordered_json analyze_state(const core::Packing& p, const core::StateInfo* info,
                                     const std::string& source, std::int64_t state,
                                     const std::string& where, const std::string& scene_text,
                                     const network::NetworkOptions& net,
                                     const network::AnalysisOptions& opt, double mu_override,
                                     const network::RigidityOptions* rigidity,
                                     network::AnalysisReport* report,
                                     const network::ClusterOptions* clusters,
                                     network::ClusterReport* cluster_report) {
  // One network per state, shared by every part of its analysis.
  const network::ForceNetwork fnet =
      network::build_force_network(p, network_options(net, mu_override, p, scene_text, where));
  auto r = network::analyze(fnet, opt);
  ordered_json j = state_json(r, source, state, info);
  if (rigidity) j["rigidity"] = rigidity_json(network::analyze_rigidity(fnet, *rigidity));
  if (clusters) {
    network::ClusterReport cr = network::rigid_clusters(fnet, *clusters);
    j["clusters"] = clusters_json(cr);
    if (cluster_report) *cluster_report = std::move(cr);
  }
  if (report) *report = std::move(r);
  return j;
}

RunAnalysis analyze_run(const core::RunReader& run, const std::vector<std::size_t>& states,
                        const network::NetworkOptions& net, const network::AnalysisOptions& opt,
                        double mu_override, bool histograms,
                        apps::Verbosity verbosity,
                        const std::function<void(std::size_t, const network::AnalysisReport&)>& on_state,
                        const network::RigidityOptions* rigidity,
                        const network::ClusterOptions* clusters) {
  RunAnalysis out;
  const std::string scene_text = run.scene_text();
  apps::Progress bar("analyze", states.size(), states.size() > 1 ? verbosity : apps::Verbosity::quiet);
  for (std::size_t q = 0; q < states.size(); ++q) {
    const std::size_t k = states[q];
    const core::StoredState s = run.read_state(k);
    network::AnalysisReport r;
    network::ClusterReport cr;
    out.states.push_back(analyze_state(s.packing, &s.info, run.path(), static_cast<std::int64_t>(k),
                                       fmt::format("{}:/states/{}", run.path(), k), scene_text, net, opt,
                                       mu_override, rigidity, &r, clusters, &cr));
    if (histograms) out.groups.merge(histogram_groups(r, histogram_base(static_cast<std::int64_t>(k))));
    if (clusters) {
      if (histograms) {  // the cluster of every contact, for the report's picture
        core::NamedArrays& g = out.groups[histogram_base(static_cast<std::int64_t>(k)) + "/clusters"];
        g.columns["contact_cluster"].assign(cr.contact_cluster.begin(), cr.contact_cluster.end());
        g.columns["cluster_size"].assign(cr.cluster_size.begin(), cr.cluster_size.end());
        g.text_attributes["variant"] = cr.variant;
      }
    }
    if (on_state) on_state(k, r);
    bar.update(q + 1, fmt::format("state {}", k));
  }
  bar.finish(fmt::format("{} states", states.size()));
  return out;
}

ordered_json power_law_json(const network::PowerLawFit& f) {
  ordered_json j;
  j["fitted"] = f.fitted;
  if (!f.fitted) j["skipped_because"] = f.skipped_because;
  j["n"] = f.n;
  j["exponent"] = f.fitted ? num(f.exponent) : ordered_json(nullptr);
  j["exponent_error"] = f.fitted ? num(f.exponent_error) : ordered_json(nullptr);
  j["prefactor"] = f.fitted ? num(f.prefactor) : ordered_json(nullptr);
  j["log_prefactor_error"] = f.fitted ? num(f.log_prefactor_error) : ordered_json(nullptr);
  j["rms_log_residual"] = f.fitted ? num(f.rms_log_residual) : ordered_json(nullptr);
  return j;
}

ordered_json scaling_json(const std::vector<ordered_json>& states) {
  network::ScalingInput in;
  const auto value = [](const ordered_json& j, const char* k) {
    const auto it = j.find(k);
    return it != j.end() && it->is_number() ? it->get<double>() : core::kNaN;
  };
  for (const auto& j : states) {
    in.phi.push_back(value(j, "packing_fraction"));
    in.pressure.push_back(value(j, "pressure"));
    in.delta_z.push_back(value(j, "delta_z"));
    in.mean_overlap.push_back(value(j, "mean_overlap"));
  }
  const network::JammingScaling s = network::fit_jamming_scaling(in);
  ordered_json j;
  j["n_states"] = s.n_states;
  j["phi_J"] = s.pressure.fitted ? num(s.phi_j) : ordered_json(nullptr);
  j["phi_J_error"] = s.pressure.fitted ? num(s.phi_j_error) : ordered_json(nullptr);
  j["pressure"] = power_law_json(s.pressure);
  j["delta_z"] = s.pressure.fitted ? power_law_json(s.delta_z) : power_law_json(network::PowerLawFit{false, "no phi_J", 0});
  j["pressure_vs_overlap"] = power_law_json(s.pressure_vs_overlap);
  j["delta_z_vs_overlap"] = power_law_json(s.delta_z_vs_overlap);
  return j;
}

std::string scaling_text(const ordered_json& s) {
  const auto v = [](const ordered_json& j, const char* k, const char* spec) {
    const auto it = j.find(k);
    return it == j.end() || it->is_null() ? std::string("n/a") : fmt::format(fmt::runtime(spec), it->get<double>());
  };
  const auto fit = [&](const char* name) {
    const ordered_json& f = s.at(name);
    return fmt::format("{} +- {}", v(f, "exponent", "{:.3f}"), v(f, "exponent_error", "{:.3f}"));
  };
  return fmt::format("scaling: phi_J = {} +- {}; p ~ (phi - phi_J)^{}, delta_z ~ (phi - phi_J)^{}\n"
                     "         p ~ <xi_n>^{}, delta_z ~ <xi_n>^{}\n",
                     v(s, "phi_J", "{:.6f}"), v(s, "phi_J_error", "{:.2e}"), fit("pressure"), fit("delta_z"),
                     fit("pressure_vs_overlap"), fit("delta_z_vs_overlap"));
}

ordered_json run_json(const std::string& source, const std::vector<ordered_json>& states) {
  ordered_json out;
  out["source"] = source;
  out["states"] = states;
  return out;
}

void write_text_file(const std::string& path, const std::string& text, const char* flag) {
  write_output_file(path, text, flag);  // temporary + rename, regular files only
}

}  // namespace jamkit::apps
