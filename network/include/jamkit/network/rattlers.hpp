// jamkit::network rattler removal — shared by the contact-graph analysis and the rigidity matrix.
//
// A rattler is a disk that carries too few force-bearing contacts to be mechanically stable.
// Removal is iterative: removing a rattler removes its contacts, which can turn its neighbours
// into rattlers (a cascade). The rule is a parameter and is reported.
//
//   network::RattlerOptions opt;            // frictional default: fewer than 2 contacts
//   auto r = network::find_rattlers(packing, opt);
//   if (!r.is_rattler[k]) { /* k is one of the N' non-rattlers */ }
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::network {

struct RattlerOptions {
  // A disk with fewer than this many force-bearing contacts (among non-rattlers) is a rattler.
  // Default (docs/analysis.md): 2 for frictional disks, 3 for frictionless (d + 1 in 2D).
  int min_contacts = 2;
  // A contact bears force when fn > force_threshold * <fn> (0: any fn > 0).
  double force_threshold = 0.0;
  std::string rule() const;  // e.g. "fewer than 2 force-bearing contacts (iterative)"
};

// The default rule (docs/analysis.md) for a packing with friction coefficient mu (NaN counts as frictional).
RattlerOptions default_rattler_options(double mu);

struct RattlerReport {
  std::vector<char> is_rattler;        // per particle (char, not vector<bool>, for spans)
  std::vector<char> contact_active;    // per contact: force-bearing and between non-rattlers
  std::int64_t n_rattlers = -1;
  std::int64_t n_active_contacts = -1;
  int cascade_rounds = -1;             // rounds of removal (0: no rattler)
};

RattlerReport find_rattlers(const core::Packing& p, const RattlerOptions& opt);

}  // namespace jamkit::network
