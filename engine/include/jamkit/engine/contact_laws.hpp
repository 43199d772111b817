// jamkit::engine contact laws — small value types composed by role (normal x tangential x
// damping) and evaluated in one templated force loop (engine/src/simulation.cpp): no virtual
// call per contact, no header per combination. Physics in docs/engine.md.
//
//   using Law = PairLaw<LinearNormal, CoulombSpring, ViscousDamping>;
//   Law law{{kn}, {kt, mu}, {gamma_n, gamma_t}};
//   // the loop asks Law::needs_history, Law::damped at compile time
//
// Conventions (docs/run-file.md): for a pair (i, j), d = x_j - x_i (minimum image), n = d/|d|,
// t = z x n = (-n_y, n_x), overlap xi = r_i + r_j - |d|. The normal separation rate is
// v_n = (v_j - v_i).n (positive when the disks move apart), so d(xi)/dt = -v_n. The tangential
// slip rate of i's contact point relative to j's, along t, is
//   w_t = -(v_j - v_i).t + omega_i r_i + omega_j r_j.
// The force on i is -fn n + ft t; on j the opposite; the torque on each disk is r ft.
#pragma once

#include <cmath>

namespace jamkit::engine {

// --- normal role: elastic normal force and the stiffness scale shared by all roles ---------

// Linear spring: fn_el = kn xi. Stiffness scale 1.
struct LinearNormal {
  double kn = 1.0;
  static constexpr bool hertz = false;
  static double scale(double /*xi*/, double /*r_eff*/) { return 1.0; }
  double elastic(double xi, double /*scale*/) const { return kn * xi; }
};

// Hertz in the convention of LAMMPS pair gran/hertz/history: every stiffness and damping
// coefficient is multiplied by sqrt(xi R_eff), R_eff = r_i r_j / (r_i + r_j), so
// fn_el = kn sqrt(xi R_eff) xi (force ~ xi^{3/2}).
struct HertzNormal {
  double kn = 1.0;
  static constexpr bool hertz = true;
  static double scale(double xi, double r_eff) { return std::sqrt(xi * r_eff); }
  double elastic(double xi, double scale) const { return kn * scale * xi; }
};

// --- tangential role ----------------------------------------------------------------------

// No friction: no history, no tangential force, no torque, no rotation integrated.
struct Frictionless {
  static constexpr bool needs_history = false;
};

// Tangential spring with a Coulomb limit. The history stored per pair is the elastic
// tangential force F_t (a 2D vector), accumulated incrementally:
//   F_t <- P(F_t) - kt * scale * w_t dt * t,
// P = projection into the current tangent line (F_t <- (F_t.t) t; LAMMPS gran/*/history
// projects likewise, without rescaling). For the linear law scale = 1 and this is exactly
// F_t = -kt s_t with the spring s_t = integral of w_t dt; for Hertz the stiffness depends on
// the overlap and the incremental form is what LAMMPS PR #2196 introduced, so unloading at
// fixed tangential displacement creates no force. Coulomb (as LAMMPS): the total
// ft = F_t - m_eff gamma_t scale w_t is capped at |ft| <= mu fn; when capped, the spring is
// reset to F_t = ft + m_eff gamma_t scale w_t, so a sliding contact carries exactly
// |ft| = mu fn and at rest |kt s_t| = mu fn. The force is continuous in the state.
struct CoulombSpring {
  double kt = 0.5;
  double mu = 0.5;
  static constexpr bool needs_history = true;
};

// --- damping role -------------------------------------------------------------------------

struct NoDamping {
  static constexpr bool active = false;
};

// Viscous damping per unit effective mass (LAMMPS convention): normal -m_eff gamma_n v_n,
// tangential -m_eff gamma_t w_t, both times the stiffness scale (1 linear, sqrt(xi R_eff)
// Hertz). The total normal force is clamped at >= 0 (no attraction from the dashpot).
struct ViscousDamping {
  double gamma_n = 0.0;
  double gamma_t = 0.0;
  static constexpr bool active = true;
};

template <class Normal, class Tangential, class Damping>
struct PairLaw {
  Normal normal;
  Tangential tangential;
  Damping damping;
  static constexpr bool needs_history = Tangential::needs_history;
  static constexpr bool damped = Damping::active;
  // Relative velocities are needed by the dashpot or by the tangential spring.
  static constexpr bool needs_velocity = needs_history || damped;
};

}  // namespace jamkit::engine
