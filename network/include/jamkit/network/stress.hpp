// jamkit::network stress and fabric of one packing (definitions and signs: docs/analysis.md,
// "Stress and fabric").
//
//   const network::ForceNetwork net = network::build_force_network(packing, {});
//   network::StressFabric s = network::stress_fabric(net);
//   // s.pressure, s.xx, s.xy, s.fabric_xx, s.fabric_anisotropy
//
// Stress: sigma_ab = (1 / (Lx Ly)) sum over every stored contact of d_a F_b, d = x_j - x_i by
// minimum image (from i to j across the periodic boundary), F = fn n - ft t the force on j
// (n = d / |d|, t = z x n): repulsive contacts give a positive pressure p = tr sigma / 2.
// Fabric: R_ab = (1 / Nc) sum over the Nc network contacts (fn > 0 between non-rattlers) of
// n_a n_b (trace 1); anisotropy a = 2 (lambda_1 - lambda_2), so that a contact-angle density
// (1 + a cos 2(theta - theta_0)) / (2 pi) has R's eigenvalues 1/2 +- a/4.
#pragma once

#include <cstdint>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/force_network.hpp"

namespace jamkit::network {

struct StressFabric {
  // Stress tensor [kn rbar / rbar^2 = kn / rbar in 2D]; xy = (1/A) sum d_x F_y, yx = (1/A) sum d_y F_x.
  double xx = core::kNaN, xy = core::kNaN, yx = core::kNaN, yy = core::kNaN;
  double pressure = core::kNaN;      // (xx + yy) / 2
  double shear_stress = core::kNaN;  // sqrt(((xx - yy)/2)^2 + ((xy + yx)/2)^2): max shear of the symmetric part
  std::int64_t n_stress_contacts = -1;  // contacts summed (every stored contact)
  // Fabric of the Nc network contacts (NaN without contacts).
  double fabric_xx = core::kNaN, fabric_yy = core::kNaN, fabric_xy = core::kNaN;
  double fabric_anisotropy = core::kNaN;  // 2 (lambda_1 - lambda_2) = 2 sqrt((xx - yy)^2 + 4 xy^2)
  double fabric_angle = core::kNaN;       // direction of lambda_1, in (-pi/2, pi/2]
};

// Stress over every stored contact of the network's packing, fabric over its Nc contacts.
StressFabric stress_fabric(const ForceNetwork& net);

}  // namespace jamkit::network
