#include "study_ensemble.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "analysis_output.hpp"
#include "jamkit/network/analysis.hpp"
#include "jamkit/network/scaling.hpp"

namespace jamkit::apps {

using nlohmann::ordered_json;

namespace {

using core::kNaN;

ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

double state_overlap(const ordered_json& s) {
  for (const char* key : {"state_mean_overlap", "mean_overlap"}) {
    auto it = s.find(key);
    if (it != s.end() && it->is_number()) return it->get<double>();
  }
  return kNaN;
}

// A fit object that failed (or ended on a bound) contributes none of its numbers.
bool failed_fit(const ordered_json& o) {
  auto c = o.find("converged");
  if (c != o.end() && c->is_boolean() && !c->get<bool>()) return true;
  auto b = o.find("at_bound");
  return b != o.end() && b->is_array() && !b->empty();
}

// Timings (`seconds`, `*_s`) say what a run cost, not what the packing is: not averaged.
bool timing_key(const std::string& k) {
  return k == "seconds" || (k.size() > 2 && k.compare(k.size() - 2, 2, "_s") == 0);
}

// Numeric scalars flattened as `a.b`; failed fits recorded by their prefix in `failed`.
void numeric_scalars(const ordered_json& j, const std::string& prefix, std::vector<std::pair<std::string, double>>& out,
                     std::vector<std::string>& failed) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (timing_key(it.key())) continue;
    if (it->is_object()) {
      if (failed_fit(*it)) {
        failed.push_back(key);
        continue;
      }
      numeric_scalars(*it, key, out, failed);
    } else if (it->is_number() && !(prefix.empty() && it.key() == "state")) {
      out.emplace_back(key, it->get<double>());
    } else if (it->is_null() && !(prefix.empty() && it.key() == "state")) {
      out.emplace_back(key, kNaN);  // keeps the key in the table; not counted
    }
  }
}

}  // namespace

double EnsembleGrid::position(double mean_overlap) const {
  return states_per_decade * std::log10(mean_overlap / first_mean_overlap);
}

double EnsembleGrid::at(std::int64_t k) const {
  return first_mean_overlap * std::pow(10.0, static_cast<double>(k) / states_per_decade);
}

Matching match_states(const std::vector<SeedStates>& seeds, const EnsembleGrid& grid) {
  Matching m;
  // k -> per seed: (state index, |offset|)
  std::map<std::int64_t, std::map<std::size_t, std::pair<std::size_t, double>>> at;
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    for (std::size_t i = 0; i < seeds[s].states.size(); ++i) {
      const double xi = state_overlap(seeds[s].states[i]);
      if (!(xi > 0.0) || !std::isfinite(xi)) {
        ++m.unplaced;
        continue;
      }
      const double pos = grid.position(xi);
      const auto k = static_cast<std::int64_t>(std::llround(pos));
      const double off = std::abs(pos - static_cast<double>(k));
      auto& slot = at[k];
      auto it = slot.find(s);
      if (it == slot.end()) {
        slot[s] = {i, off};
      } else {
        ++m.dropped;
        if (off < it->second.second) it->second = {i, off};
      }
    }
  }
  for (const auto& [k, members] : at) {
    MatchedState ms;
    ms.grid_index = k;
    for (const auto& [s, entry] : members) {
      ms.seed_index.push_back(s);
      ms.state_index.push_back(entry.first);
      ms.max_abs_offset = std::max(ms.max_abs_offset, entry.second);
    }
    m.states.push_back(std::move(ms));
  }
  return m;
}

MeanSem mean_sem(const std::vector<double>& values) {
  double sum = 0.0;
  std::int64_t n = 0;
  for (double v : values)
    if (std::isfinite(v)) sum += v, ++n;
  if (n == 0) return {kNaN, kNaN, 0};
  const double mean = sum / static_cast<double>(n);
  if (n < 2) return {mean, kNaN, n};
  double ss = 0.0;
  for (double v : values)
    if (std::isfinite(v)) ss += (v - mean) * (v - mean);
  return {mean, std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n)), n};
}

ordered_json ensemble_states(const std::vector<SeedStates>& seeds, const EnsembleGrid& grid) {
  const Matching m = match_states(seeds, grid);
  ordered_json out = ordered_json::array();
  for (const MatchedState& ms : m.states) {
    std::vector<std::string> keys;  // first-seen order
    std::map<std::string, std::vector<double>> values;
    std::map<std::string, std::int64_t> excluded;
    ordered_json seed_list = ordered_json::array();
    for (std::size_t a = 0; a < ms.seed_index.size(); ++a) {
      const SeedStates& ss = seeds[ms.seed_index[a]];
      seed_list.push_back(ss.seed);
      std::vector<std::pair<std::string, double>> flat;
      std::vector<std::string> failed;
      numeric_scalars(ss.states[ms.state_index[a]], "", flat, failed);
      for (const auto& [k, v] : flat) {
        if (!values.count(k)) keys.push_back(k);
        values[k].push_back(v);
      }
      for (const auto& f : failed) ++excluded[f];
    }
    ordered_json row;
    row["grid_index"] = ms.grid_index;
    row["grid_mean_overlap"] = grid.at(ms.grid_index);
    row["n_seeds"] = ms.seed_index.size();
    row["seeds"] = seed_list;
    row["max_abs_offset"] = ms.max_abs_offset;
    ordered_json ex = ordered_json::object();
    for (const auto& [k, n] : excluded) ex[k] = n;
    row["excluded_fits"] = ex;
    ordered_json obs;
    for (const auto& k : keys) {
      const MeanSem r = mean_sem(values[k]);
      obs[k] = {{"mean", num(r.mean)}, {"sem", num(r.sem)}, {"n", r.n}};
    }
    row["observables"] = obs;
    out.push_back(std::move(row));
  }
  return out;
}

std::string ensemble_csv(const std::string& scene, const ordered_json& states, bool header) {
  std::vector<std::string> keys;
  for (const auto& s : states)
    for (auto it = s["observables"].begin(); it != s["observables"].end(); ++it)
      if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) keys.push_back(it.key());
  std::string out;
  if (header) {
    out += "scene,grid_index,grid_mean_overlap,n_seeds";
    for (const auto& k : keys) out += fmt::format(",{0}.mean,{0}.sem,{0}.n", k);
    out += "\n";
  }
  auto cell = [](const ordered_json& v) {
    return v.is_number() ? fmt::format("{}", v.get<double>()) : std::string("NaN");
  };
  for (const auto& s : states) {
    out += fmt::format("{},{},{},{}", scene, s["grid_index"].get<std::int64_t>(),
                       s["grid_mean_overlap"].get<double>(), s["n_seeds"].get<std::int64_t>());
    const auto& obs = s["observables"];
    for (const auto& k : keys) {
      auto it = obs.find(k);
      if (it == obs.end()) {
        out += ",NaN,NaN,0";
        continue;
      }
      out += "," + cell((*it)["mean"]) + "," + cell((*it)["sem"]) + "," + std::to_string((*it)["n"].get<std::int64_t>());
    }
    out += "\n";
  }
  return out;
}

namespace {

// The four fits of a run's `scaling` (docs/analysis.md, "Jamming scaling").
constexpr const char* kScalingFits[] = {"pressure", "delta_z", "pressure_vs_overlap", "delta_z_vs_overlap"};

// A number of a JSON object, NaN when absent or null.
double number_at(const ordered_json& j, const char* key) {
  if (!j.is_object()) return kNaN;
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : kNaN;
}

bool fitted(const ordered_json& fit) {
  if (!fit.is_object()) return false;
  const auto it = fit.find("fitted");
  return it != fit.end() && it->is_boolean() && it->get<bool>();
}

// One seed's entry of `scaling.seeds`: its run's fits, without the prefactors.
ordered_json seed_scaling(std::uint64_t seed, const ordered_json& run) {
  ordered_json j;
  j["seed"] = seed;
  const bool have = run.is_object() && run.contains("pressure");
  const auto n_states = have ? run.find("n_states") : run.end();
  j["n_states"] = have && n_states != run.end() ? *n_states : ordered_json(nullptr);
  j["phi_J"] = num(have ? number_at(run, "phi_J") : kNaN);
  j["phi_J_error"] = num(have ? number_at(run, "phi_J_error") : kNaN);
  for (const char* name : kScalingFits) {
    ordered_json f;
    const ordered_json& rf = have && run.contains(name) ? run[name] : ordered_json();
    f["fitted"] = fitted(rf);
    if (!fitted(rf))
      f["skipped_because"] = rf.is_object() && rf.contains("skipped_because")
                                 ? rf["skipped_because"]
                                 : ordered_json("the run's analysis has no scaling (jamkit analyze --all writes it)");
    f["exponent"] = num(fitted(rf) ? number_at(rf, "exponent") : kNaN);
    f["exponent_error"] = num(fitted(rf) ? number_at(rf, "exponent_error") : kNaN);
    j[name] = f;
  }
  return j;
}

}  // namespace

ordered_json ensemble_scaling(const std::vector<SeedStates>& seeds, const std::vector<ordered_json>& run_scaling,
                              const ordered_json& states) {
  ordered_json out;
  ordered_json per_seed = ordered_json::array();
  for (std::size_t a = 0; a < seeds.size(); ++a)
    per_seed.push_back(seed_scaling(seeds[a].seed, a < run_scaling.size() ? run_scaling[a] : ordered_json()));
  out["seeds"] = per_seed;
  // Over seeds: a quantity of a seed counts only where its fit is `fitted` and the value finite;
  // the other seeds are named.
  struct Quantity {
    const char* name;
    const char* fit;
    const char* key;  // in the seed's entry (phi_J) or in its fit (exponent)
  };
  const Quantity quantities[] = {{"phi_J", "pressure", nullptr},
                                 {"pressure.exponent", "pressure", "exponent"},
                                 {"delta_z.exponent", "delta_z", "exponent"},
                                 {"pressure_vs_overlap.exponent", "pressure_vs_overlap", "exponent"},
                                 {"delta_z_vs_overlap.exponent", "delta_z_vs_overlap", "exponent"}};
  ordered_json over = ordered_json::object();
  for (const Quantity& q : quantities) {
    std::vector<double> values;
    ordered_json excluded = ordered_json::array();
    for (const auto& s : per_seed) {
      const ordered_json& f = s[q.fit];
      const double v = q.key ? number_at(f, q.key) : number_at(s, "phi_J");
      if (fitted(f) && std::isfinite(v)) values.push_back(v);
      else excluded.push_back(s["seed"]);
    }
    const MeanSem r = mean_sem(values);
    over[q.name] = {{"mean", num(r.mean)}, {"sem", num(r.sem)}, {"n", r.n}, {"excluded_seeds", excluded}};
  }
  out["over_seeds"] = over;
  // The ensemble-averaged p and delta_z against the mean <xi_n>, at the matched states where every
  // seed with states is present (a mean over fewer seeds would move with who is missing).
  std::int64_t with_states = 0;
  for (const auto& s : seeds) with_states += s.states.empty() ? 0 : 1;
  ordered_json points = ordered_json::array();
  std::vector<double> xi, p, dz;
  for (const auto& st : states) {
    if (st["n_seeds"].get<std::int64_t>() != with_states) continue;
    const ordered_json& obs = st["observables"];
    const auto get = [&](const char* key) {
      const auto it = obs.find(key);
      return it != obs.end() ? *it : ordered_json{{"mean", nullptr}, {"sem", nullptr}, {"n", 0}};
    };
    const ordered_json x = get("mean_overlap"), pr = get("pressure"), d = get("delta_z");
    const auto all = [&](const ordered_json& o) {
      return o["n"].get<std::int64_t>() == with_states ? number_at(o, "mean") : kNaN;
    };
    xi.push_back(all(x)), p.push_back(all(pr)), dz.push_back(all(d));
    points.push_back({{"grid_index", st["grid_index"]}, {"mean_overlap", x}, {"pressure", pr}, {"delta_z", d}});
  }
  ordered_json fit;
  fit["n_seeds"] = with_states;
  fit["points"] = points;
  fit["pressure_vs_overlap"] = power_law_json(network::fit_power_law(xi, p));
  fit["delta_z_vs_overlap"] = power_law_json(network::fit_power_law(xi, dz));
  out["ensemble_fit"] = fit;
  return out;
}

std::string ensemble_scaling_csv(const std::string& scene, const ordered_json& scaling, bool header) {
  std::string out;
  if (header) {
    out += "scene,row,seed,n,phi_J,phi_J_error";
    for (const char* f : kScalingFits) out += fmt::format(",{0}.exponent,{0}.exponent_error", f);
    out += "\n";
  }
  const auto cell = [](double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string("NaN"); };
  for (const auto& s : scaling["seeds"]) {
    out += fmt::format("{},seed,{},{},{},{}", scene, s["seed"].get<std::uint64_t>(), cell(number_at(s, "n_states")),
                       cell(number_at(s, "phi_J")), cell(number_at(s, "phi_J_error")));
    for (const char* f : kScalingFits)
      out += "," + cell(number_at(s[f], "exponent")) + "," + cell(number_at(s[f], "exponent_error"));
    out += "\n";
  }
  const ordered_json& over = scaling["over_seeds"];
  for (const char* stat : {"mean", "sem", "n"}) {
    out += fmt::format("{},{},NaN,NaN,{},NaN", scene, stat, cell(number_at(over["phi_J"], stat)));
    for (const char* f : kScalingFits) out += "," + cell(number_at(over[std::string(f) + ".exponent"], stat)) + ",NaN";
    out += "\n";
  }
  const ordered_json& e = scaling["ensemble_fit"];
  out += fmt::format("{},ensemble_fit,NaN,{},NaN,NaN,NaN,NaN,NaN,NaN", scene, e["points"].size());
  for (const char* f : {"pressure_vs_overlap", "delta_z_vs_overlap"})
    out += "," + cell(number_at(e[f], "exponent")) + "," + cell(number_at(e[f], "exponent_error"));
  out += "\n";
  return out;
}

namespace {

std::vector<double> normalized(const std::vector<double>& fn, double mean) {
  std::vector<double> out;
  out.reserve(fn.size());
  for (double f : fn) out.push_back(f / mean);
  return out;
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s / static_cast<double>(v.size());
}

ordered_json one_binning(const std::vector<std::vector<double>>& per_seed, const std::vector<double>& pooled,
                         double lo, double hi, int bins, bool log) {
  ordered_json j;
  const network::Histogram pooled_h = network::make_histogram(pooled, lo, hi, bins, log);
  j["edges"] = pooled_h.edges;
  j["centers"] = pooled_h.centers();
  std::vector<std::vector<double>> dens;
  for (const auto& s : per_seed) dens.push_back(network::make_histogram(s, lo, hi, bins, log).density());
  std::vector<double> avg(static_cast<std::size_t>(bins)), sem(static_cast<std::size_t>(bins));
  for (std::size_t b = 0; b < avg.size(); ++b) {
    std::vector<double> col;
    for (const auto& d : dens) col.push_back(d[b]);
    const MeanSem r = mean_sem(col);
    avg[b] = r.mean, sem[b] = r.sem;
  }
  auto arr = [](const std::vector<double>& v) {
    ordered_json a = ordered_json::array();
    for (double x : v) a.push_back(num(x));
    return a;
  };
  j["averaged"] = arr(avg);
  j["averaged_sem"] = arr(sem);
  j["pooled"] = arr(pooled_h.density());
  return j;
}

}  // namespace

ordered_json fn_distribution(const std::vector<std::vector<double>>& fn_per_seed, int lin_bins, int log_bins,
                             double log_min) {
  std::vector<std::vector<double>> per_seed;
  std::vector<double> raw_pooled, means;
  for (const auto& fn : fn_per_seed) {
    std::vector<double> pos;
    for (double f : fn)
      if (f > 0.0 && std::isfinite(f)) pos.push_back(f);
    if (pos.empty()) continue;
    const double m = mean_of(pos);
    means.push_back(m);
    per_seed.push_back(normalized(pos, m));
    raw_pooled.insert(raw_pooled.end(), pos.begin(), pos.end());
  }
  ordered_json j;
  j["n_seeds"] = per_seed.size();
  if (per_seed.empty()) return j;
  const std::vector<double> pooled = normalized(raw_pooled, mean_of(raw_pooled));
  double hi = 0.0;
  for (const auto& s : per_seed)
    for (double x : s) hi = std::max(hi, x);
  for (double x : pooled) hi = std::max(hi, x);
  const MeanSem spread = mean_sem(means);
  j["mean_fn"] = {{"mean", num(spread.mean)}, {"sem", num(spread.sem)}, {"n", spread.n}};
  if (!(hi > 0.0)) return j;
  j["lin"] = one_binning(per_seed, pooled, 0.0, hi, lin_bins, false);
  if (hi > log_min) j["log"] = one_binning(per_seed, pooled, log_min, hi, log_bins, true);
  return j;
}

}  // namespace jamkit::apps
