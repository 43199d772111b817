// jamkit::engine relaxation — brings a Simulation to static equilibrium (SPEC.md, Protocol 3):
//   max_i |F_i| <= tol <fn>  and  max_i |tau_i| / r_i <= tol <fn>,
// <fn> the mean normal force over contacts. A packing whose overlaps all fall below
// `unjammed_overlap` (or that has no contacts) is unjammed: relaxed, with no forces to balance.
//
//   engine::RelaxOptions o;  o.tol = 1e-8;  o.dt = engine::automatic_dt(sim, scene);
//   engine::RelaxReport r = engine::relax(sim, o);
//   if (r.termination == "converged") ...
//
// Methods (docs/engine.md): FIRE (Bitzek et al., PRL 97, 170201 (2006), with the FIRE 2.0
// modifications of Guenole et al., Comput. Mater. Sci. 175, 109584 (2020)) over translational
// and rotational degrees of freedom, power P = F.v + tau.omega; or damped dynamics (velocity
// Verlet with a background drag). Both keep the contact law's own damping.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>

#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/simulation.hpp"

namespace jamkit::engine {

struct RelaxOptions {
  core::Relaxer method = core::Relaxer::fire;  // path-dependent with friction: part of the physics
  double tol = 1e-8;             // relative residual; 10x smaller costs roughly a constant number of steps more
  double dt = 0.0;               // base MD timestep (required > 0; see automatic_dt)
  double fire_dt_max = 2.5;      // FIRE may grow dt up to this multiple of the base dt
  // Hertz: the overlap whose tangent stiffness dt was chosen for (automatic_dt_overlap). The
  // stiffness grows as sqrt(overlap), so near jamming, where every overlap is far smaller,
  // FIRE's cap follows the stiffest contact present: fire_dt_max dt (stiffness_overlap /
  // max overlap)^(1/4), at most kMaxStiffnessGain times fire_dt_max dt, never below it. The
  // same bound on omega dt as at the reference overlap. 0 = off (linear laws).
  double stiffness_overlap = 0.0;
  double drag = 0.1;             // damped dynamics: background drag per unit mass [1/time]
  long max_steps = 2000000;      // cap; a relaxation that hits it ends with "max_steps"
  double unjammed_overlap = 0.0; // max overlap below which the packing counts as unjammed [rbar]
  // Also unjammed, earlier: <xi_n> below unjammed_mean_overlap with a coordination 2 Nc / N
  // below unjammed_coordination (fewer contacts than any rigid packing with that many
  // rattlers has). 0 = off. Near phi_J the last decades of overlap drain slowly (10^5 steps).
  double unjammed_mean_overlap = 0.0;
  double unjammed_coordination = 0.0;
  // Early rejection for the protocol: once the residual is below overshoot_tol (coarse, relative
  // as tol) and <xi_n> is still above overshoot_overlap, the relaxation ends with "overshoot"
  // (the state is jammed well beyond where the protocol wants it: relaxing it to tol would be
  // wasted, and near jamming that can take 10^5 steps). Off by default (infinite).
  double overshoot_overlap = std::numeric_limits<double>::infinity();
  double overshoot_tol = 1e-4;
  const std::atomic<bool>* stop = nullptr;  // when set and true: end with "interrupted"
  // Called every 256 steps with the steps so far and the contact sums of the last force
  // evaluation (progress display); may be empty.
  std::function<void(std::int64_t, const ContactSums&)> on_tick;

  void validate() const;
};

struct RelaxReport {
  std::string termination;             // "converged", "unjammed", "overshoot", "max_steps", "interrupted"
  std::int64_t steps = -1;             // MD steps taken
  std::int64_t rebuilds = -1;          // neighbour-list rebuilds during the relaxation
  double max_dt = core::kNaN;          // the largest step taken (FIRE grows it; stiffness_overlap)
  double max_force_residual = core::kNaN;   // max_i |F_i| / <fn> at the end
  double max_torque_residual = core::kNaN;  // max_i |tau_i| / (r_i <fn>) at the end
  double mean_fn = core::kNaN;         // <fn> at the end
  double mean_overlap = core::kNaN;    // <xi_n> at the end
  double max_overlap = core::kNaN;
  std::int64_t n_contacts = -1;
  double wall_s = core::kNaN;
};

// Timestep from the stiffest contact and the lightest disk: dt = 0.2 / omega_0 with
// omega_0 = sqrt(k_max / m_min); k_max = max(kn, 2 kt) (linear; 2 kt: rotation) or that times (3/2) sqrt(R_max xi_ref) (Hertz,
// the tangent stiffness at xi_ref = 4 x the target mean overlap). A scene's protocol.dt wins.
double automatic_dt(const core::Scene& scene, double min_mass, double max_radius);
// The overlap automatic_dt's Hertz stiffness is taken at (4 x the target mean overlap, at least
// 4e-4); 0 for a linear law or a scene that sets protocol.dt (RelaxOptions::stiffness_overlap).
double automatic_dt_overlap(const core::Scene& scene);
// Largest factor by which stiffness_overlap lets FIRE's step cap grow (Verlet stays within the
// bound it has at the reference overlap; capped so a packing that compresses within a step
// cannot leave it).
inline constexpr double kMaxStiffnessGain = 4.0;

RelaxReport relax(Simulation& sim, const RelaxOptions& options);

// Plain velocity-Verlet dynamics (as LAMMPS fix nve/sphere with the disk inertia) under the
// contact law alone: n_steps steps of dt. Forces are evaluated once before the first step.
struct MdReport {
  std::int64_t steps = -1;
  std::int64_t rebuilds = -1;
  double wall_s = core::kNaN;
};
MdReport run_md(Simulation& sim, double dt, std::int64_t n_steps);

}  // namespace jamkit::engine
