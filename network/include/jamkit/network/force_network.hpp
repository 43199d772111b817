// jamkit::network::ForceNetwork — the contact network that every analysis of one packing works
// on, built once (docs/analysis.md, "The force network"): the friction coefficient used and where
// it came from, the rattler rule and its rattlers, the force-bearing contacts between
// non-rattlers, <fn>, z, z_iso and the mobilized contacts. `analyze`, `analyze_rigidity`,
// `analyze_indeterminacy` take it, so reports made from one network cannot disagree on any of
// these (jamkit analyze --rigidity builds one per state and hands it to every part).
//
//   network::NetworkOptions no;  no.friction = 0.5;  no.friction_source = "--mu";
//   const network::ForceNetwork net = network::build_force_network(packing, no);
//   auto a = network::analyze(net, network::AnalysisOptions{});
//   auto r = network::analyze_rigidity(net, network::RigidityOptions{});
//
// The network refers to the packing (positions, radii, contacts): the packing must outlive it.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/rattlers.hpp"

namespace jamkit::network {

struct NetworkOptions {
  // Friction coefficient mu; NaN = the packing's own (p.friction), which may be unknown too
  // (then the network is built without mobilization; analyze and the LPs refuse it).
  double friction = core::kNaN;
  // Where the caller found mu ("--mu", "state attribute", "scene text", ...); empty: "options"
  // when `friction` is given, else "packing" (or "unknown").
  std::string friction_source;
  // Rattler rule: fewer than this many force-bearing contacts; 0 = the default for the mu used
  // (2 frictional, 3 frictionless; docs/analysis.md).
  int rattler_min_contacts = 0;
  // A contact bears force (for the rattler rule) when fn > this * <fn>; 0 = any fn > 0.
  double rattler_force_threshold = 0.0;
  // eta = |ft| / (mu fn) above this counts as fully mobilized (docs/analysis.md: 0.99).
  double mobilized_threshold = 0.99;

  // Throws core::InputError (file "network options", the field, its value, the rule).
  void validate() const;
};

// eta = |ft| / (mu fn), the mobilization of a contact (mu > 0, fn > 0).
inline double mobilization(double fn, double ft, double mu) { return std::abs(ft) / (mu * fn); }

struct ForceNetwork {
  const core::Packing* packing = nullptr;  // not owned

  // What defines it.
  double friction = core::kNaN;      // mu used (NaN: unknown)
  std::string friction_source;       // where it came from
  bool frictional = false;           // mu > 0 (false when unknown)
  RattlerOptions rattler_options;    // the rule applied
  std::string rattler_rule;          // rattler_options.rule()
  double mobilized_threshold = core::kNaN;

  // What it holds.
  RattlerReport rattlers;            // is_rattler per disk, contact_active per contact, rounds
  std::vector<std::size_t> contacts; // the Nc active contacts (fn > 0, both ends non-rattlers), canonical order
  std::vector<char> mobilized;       // per packing contact: fn > 0 and eta > threshold (all 0 unless frictional)
  std::int64_t n_particles = -1;     // N
  std::int64_t n_rattlers = -1;
  std::int64_t n_nonrattlers = -1;   // N'
  std::int64_t n_contacts = -1;      // Nc
  std::int64_t n_force_contacts = -1;  // every contact with fn > 0 (rattlers' included)
  std::int64_t n_mobilized = -1;     // N_m among the Nc (-1 unless frictional)
  double mean_fn = core::kNaN;       // <fn> over the contacts with fn > 0 (NaN: none)
  double z = core::kNaN;             // 2 Nc / N' (NaN when N' = 0)
  double z_iso = core::kNaN;         // 3 + N_m / N' frictional, 4 frictionless, NaN for mu unknown
  double delta_z = core::kNaN;       // z - z_iso

  const core::Packing& p() const { return *packing; }
  bool friction_known() const { return !std::isnan(friction); }
};

// Validates `opt` (InputError) and builds the network of `p`: mu by opt.friction or p.friction,
// rattlers by find_rattlers under the rule, the counts above. The packing must satisfy
// core::validate_packing (checked by its readers).
ForceNetwork build_force_network(const core::Packing& p, const NetworkOptions& opt);

// Throws core::InputError (naming `what` and asking for --mu) when the network's mu is unknown.
void require_friction(const ForceNetwork& net, const char* what);

}  // namespace jamkit::network
