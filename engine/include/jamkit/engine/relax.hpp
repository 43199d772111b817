// jamkit::engine relaxation — brings a Simulation to static equilibrium (docs/engine.md, Relaxation):
//   max_i |F_i| <= tol <fn>  and  max_i |tau_i| / r_i <= tol <fn>,
// <fn> the mean normal force over contacts. A packing whose overlaps all fall below
// `unjammed_overlap` (or that has no contacts) is unjammed: relaxed, with no forces to balance.
//
//   engine::RelaxOptions o;  o.tol = 1e-8;  o.dt = engine::automatic_dt(sim, scene);
//   engine::RelaxReport r = engine::relax(sim, o);
//   if (r.termination == core::Termination::converged) ...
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
#include "jamkit/core/termination.hpp"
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
  // converged, unjammed, overshoot, max_steps, interrupted, or blown_up: a force or
  // kinetic-energy sum went non-finite or the kinetic energy exceeded kRunaway times the start's
  // energy (the state is then garbage: never store it). core::to_string gives the JSON name.
  core::Termination termination = core::Termination::not_run;
  std::int64_t steps = -1;             // MD steps taken
  std::int64_t rebuilds = -1;          // neighbour-list rebuilds during the relaxation
  double rebuild_s = core::kNaN;       // wall seconds of those rebuilds (part of wall_s)
  double max_dt = core::kNaN;          // the largest step taken (FIRE grows it; stiffness_overlap)
  double max_force_residual = core::kNaN;   // max_i |F_i| / <fn> at the end
  double max_torque_residual = core::kNaN;  // max_i |tau_i| / (r_i <fn>) at the end
  double mean_fn = core::kNaN;         // <fn> at the end
  double mean_overlap = core::kNaN;    // <xi_n> at the end
  double max_overlap = core::kNaN;
  std::int64_t n_contacts = -1;
  double wall_s = core::kNaN;
};

// Blow-up: a relaxation ends with "blown_up" when its kinetic energy exceeds this multiple of
// an upper bound of its starting energy (relaxation only dissipates; docs/engine.md).
inline constexpr double kRunaway = 1e6;

// Velocity Verlet's stability limit for the damped oscillator x'' + gamma x' + omega^2 x = 0
// with the damping force evaluated at the half-step velocity (as the engine's force loop sees
// it): the step is stable iff omega^2 dt^2 + 2 gamma dt < 4, i.e.
// dt < 4 / (gamma + sqrt(gamma^2 + 4 omega^2)) (docs/engine.md, Timestep).
double verlet_limit(double omega2, double gamma);

// The stiffest and most damped contact a scene can have, as two modes of one pair of the
// lightest disks (m_eff = m_min / 2) with the largest R_eff (r_max / 2):
//   normal:      omega^2 = k_n / m_eff,          gamma = gamma_n s  (+ drag)
//   tangential:  omega^2 = 3 kt s / m_eff,       gamma = 3 gamma_t s (+ drag)
// (slip couples translation and rotation: 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j = 3 / m_eff),
// k_n = kn (linear) or (3/2) kn s, s = sqrt(R_eff xi) at the overlap xi (Hertz; s = 1 linear).
struct ContactModes {
  double omega2_n = 0.0, gamma_n = 0.0;
  double omega2_t = 0.0, gamma_t = 0.0;  // 0 when frictionless
  // The pair's limit: min of verlet_limit over its modes; with scales, the modes of a packing
  // whose fastest normal (tangential) mode is scale_n (scale_t) times the pair's, in omega^2
  // and in gamma alike.
  double limit(double scale_n = 1.0, double scale_t = 1.0) const;
  // The scene key behind the mode that sets limit(): "contact.kn", "contact.kt_over_kn",
  // "contact.damping_normal" or "contact.damping_tangential" (damping when its term 2 gamma dt
  // exceeds omega^2 dt^2 at the limit).
  const char* dominant_key(double scale_n = 1.0, double scale_t = 1.0) const;
};
ContactModes contact_modes(const core::ContactParams& c, double min_mass, double max_radius, double overlap,
                           double drag);
// Packing factors of the automatic timestep: the fastest normal and tangential modes of a
// packing relative to one pair's, in omega^2 and gamma (docs/engine.md, Timestep: measured on
// jammed packings for the normal modes; the tangential one is the mode in which every disk
// turns the same way, 4 z kt / m against the pair's 6 kt / m, z = 4).
inline constexpr double kNormalModeFactor = 4.0;
inline constexpr double kTangentialModeFactor = 8.0 / 3.0;

// Timestep from the stiffest contact and the lightest disk: dt = 0.2 / omega_0 with
// omega_0 = sqrt(k_max / m_min); k_max = max(kn, 2 kt) (linear; 2 kt: rotation) or that times (3/2) sqrt(R_max xi_ref) (Hertz,
// the tangent stiffness at xi_ref = 4 x the target mean overlap), and at most
// ContactModes::limit(kNormalModeFactor, kTangentialModeFactor) / fire_dt_max, so that FIRE's largest step stays
// within velocity Verlet's bound for damping too (binds only for damping well above the
// bundled scenes': damping_normal >~ 1). A scene's protocol.dt wins.
double automatic_dt(const core::Scene& scene, double min_mass, double max_radius);
// The largest step the relaxer takes for a base step dt is dt_factor(scene) dt (FIRE:
// fire_dt_max; damped dynamics: 1); a scene's protocol.dt is refused when dt_factor dt reaches
// the pair limit (check_scene).
double dt_factor(const core::Scene& scene);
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
  std::int64_t steps = -1;  // steps run (fewer than asked when blown up)
  std::int64_t rebuilds = -1;
  double wall_s = core::kNaN;
  // completed, or blown_up: a position or velocity went non-finite or a disk moved more
  // than the smallest radius in one step (checked every kMdBlowUpCheck steps and after the
  // last; the run stops at the first check that fails).
  core::Termination termination = core::Termination::completed;
};
inline constexpr std::int64_t kMdBlowUpCheck = 64;
MdReport run_md(Simulation& sim, double dt, std::int64_t n_steps);

}  // namespace jamkit::engine
