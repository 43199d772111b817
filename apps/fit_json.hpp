// JSON and table output of the distribution fits (docs/analysis-output.md, docs/fits.md).
//
// Adds the keys fit_fn, fit_fn_exp, fit_fn_gauss and fit_ft to a per-state JSON object. Every
// undefined number (a fit not applicable or not run, an undetermined error) is JSON null, never
// NaN. fit_ft is null as a whole when there are no tangential forces (frictionless).
//
//   auto fn = network::fit_normal_forces(fn_normalized, opt);
//   auto ft = network::fit_tangential_forces(ft_normalized, opt);
//   apps::add_fit_json(state_json, fn, ft);
//   for (auto& [name, v] : apps::fit_columns(fn, ft)) row[name] = v;   // --all table, NaN undefined
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "jamkit/network/fits.hpp"

namespace jamkit::apps {

void add_fit_json(nlohmann::ordered_json& state, const network::FnFitReport& fn, const network::FtFitReport& ft);
// The two halves of add_fit_json: fit_fn, fit_fn_exp, fit_fn_gauss; fit_ft (jamkit.fit_fn and
// jamkit.fit_ft of the Python module).
void add_fn_fit_json(nlohmann::ordered_json& state, const network::FnFitReport& fn);
void add_ft_fit_json(nlohmann::ordered_json& state, const network::FtFitReport& ft);

// Scalar columns for the --all table / CSV, flattened as in docs/analysis-output.md
// ("fit_fn.delta", "fit_fn.errors.delta", ..., "fit_ft.b"); NaN where undefined.
std::vector<std::pair<std::string, double>> fit_columns(const network::FnFitReport& fn,
                                                        const network::FtFitReport& ft);

// One line for the analyze brief, e.g.
// "P(fn): delta 1.71 +- 0.03, chi2_red 1.1, preferred free (dAIC exp 340, gauss 95); P(ft): b -0.42 +- 0.02"
std::string fit_brief(const network::FnFitReport& fn, const network::FtFitReport& ft);

}  // namespace jamkit::apps
