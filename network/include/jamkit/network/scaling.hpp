// jamkit::network jamming scaling over the states of a run (docs/analysis.md, "Jamming
// scaling"): the jamming point phi_J and the exponents of the pressure and of the excess
// coordination against phi - phi_J and against <xi_n>.
//
//   network::ScalingInput in;            // one entry per state: phi, p, delta_z, <xi_n>
//   network::JammingScaling s = network::fit_jamming_scaling(in);
//   // s.phi_j +- s.phi_j_error, s.pressure.exponent, s.delta_z.exponent (phi_J fixed)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::network {

struct ScalingInput {
  std::vector<double> phi, pressure, delta_z, mean_overlap;  // same length; NaN entries are skipped
};

// y = a x^exponent, fitted as log y = log a + exponent log x (unweighted least squares in logs).
struct PowerLawFit {
  bool fitted = false;
  std::string skipped_because;
  std::int64_t n = 0;                      // points used (y > 0, x > 0)
  double exponent = core::kNaN, exponent_error = core::kNaN;
  double prefactor = core::kNaN;           // a
  double log_prefactor_error = core::kNaN; // standard error of log a
  double rms_log_residual = core::kNaN;    // sqrt(RSS / n) in log y
};

struct JammingScaling {
  std::int64_t n_states = 0;               // states with finite phi and p > 0
  // p = a (phi - phi_J)^alpha with phi_J free (3 parameters, n >= 4): phi_J and its error.
  double phi_j = core::kNaN, phi_j_error = core::kNaN;
  PowerLawFit pressure;                    // against phi - phi_J (errors from the 3-parameter fit)
  PowerLawFit delta_z;                     // delta_z > 0 against phi - phi_J, phi_J fixed
  PowerLawFit pressure_vs_overlap;         // p against <xi_n>
  PowerLawFit delta_z_vs_overlap;          // delta_z > 0 against <xi_n>
};

// Straight-line least squares of log y on log x over the points with x, y > 0 and finite
// (n >= 3 for errors; n = 2 gives the line without errors).
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y);

JammingScaling fit_jamming_scaling(const ScalingInput& in);

}  // namespace jamkit::network
