// jamkit::core net loads of a packing: the contact force and torque on every disk from its
// stored contacts (docs/run-file.md conventions), and a contact's branch vector.
//
//   const core::NetLoads l = core::net_contact_loads(packing);   // l.force[k], l.torque[k]
#pragma once

#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::core {

// Branch vector d_ij of a contact: the stored one, or the minimum image from the positions when
// none is stored (a hand-built Packing with zero branch vectors).
Vec2 contact_branch(const Packing& p, const Contact& c);

// Net contact force and torque on every disk (docs/run-file.md): for a contact (i, j) with
// n = d_ij/|d_ij|, t = z x n, the force on i is -fn n + ft t and on j its opposite; the torque
// on each disk is r * ft with its own radius. Uses the stored branch vectors.
struct NetLoads {
  std::vector<Vec2> force;      // [kn rbar]
  std::vector<double> torque;   // [kn rbar^2]
  std::vector<int> coordination;  // contacts with fn > 0 per disk
};
NetLoads net_contact_loads(const Packing& p);

}  // namespace jamkit::core
