// The JSON documents of `jamkit rigidity --json` and `jamkit indeterminacy --json`, without the
// input keys (source, state, the LAMMPS dump names: input_json of packing_input.hpp, which the
// commands add). Shared by the commands and the Python module (python/module.cpp), so that
// both give the same keys and values (docs/rigidity.md).
//
//   nlohmann::json j = apps::rigidity_report_json(network::analyze_rigidity(net, opt));
//   j.update(apps::input_json(input));
#pragma once

#include <nlohmann/json.hpp>

#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"

namespace jamkit::apps {

// Every variant in full (frictional, frictionless, mobilized); NaN -> null.
nlohmann::json rigidity_report_json(const network::RigidityReport& r);
// The observed state, the admissible set and one entry per sampled contact under "ranges".
nlohmann::json indeterminacy_report_json(const network::IndeterminacyReport& r);

}  // namespace jamkit::apps
