#include "jamkit/engine/relax.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "jamkit/core/error.hpp"
#include "jamkit/engine/threads.hpp"

namespace jamkit::engine {

namespace {

constexpr std::size_t kBlock = 1024;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Below this many particles (pairs) a loop runs serially: a parallel region costs more.
constexpr std::size_t kParallelMin = 4096;  // fixed reduction blocks: thread-count independent sums

// Per-block partial sums of the post-force pass.
struct Sums {
  double power = 0.0;    // F.v + tau.omega
  double v2 = 0.0;       // |v|^2 + (omega r)^2
  double f2 = 0.0;       // |F|^2 + (tau / r)^2
  double max_f2 = 0.0;   // max |F_i|^2
  double max_t2 = 0.0;   // max (tau_i / r_i)^2
  double kinetic = 0.0;  // sum m v^2 + I omega^2 (twice the kinetic energy)
};

// The two halves of a velocity-Verlet step, fused with what the relaxer needs.
// pre: optional FIRE velocity reset / mixing v <- a v + b F, then the first half kick and the
// drift. post: the second half kick and the block reductions.
// Returns max_k |u_k|^2 (displacement since the last build) after the drift, for the
// neighbour-list check.
template <bool Rot>
double pre_step(Simulation& s, double dt, bool reset, double dt_prev, double a, double b, double drag) {
  const std::size_t n = s.size();
  double* x = s.ux.data();
  double* y = s.uy.data();
  double* vx = s.vx.data();
  double* vy = s.vy.data();
  const double* fx = s.fx.data();
  const double* fy = s.fy.data();
  const double* im = s.inv_mass.data();
  double* th = s.angle.data();
  double* om = s.omega.data();
  const double* tq = s.torque.data();
  const double* ii = s.inv_inertia.data();
  const double* r = s.radius.data();
  const double h = 0.5 * dt;
  double moved = 0.0;
#pragma omp parallel for schedule(static) reduction(max : moved) if (n > kParallelMin)
  for (std::ptrdiff_t kk = 0; kk < static_cast<std::ptrdiff_t>(n); ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    if (reset) {
      // FIRE 2.0: on uphill motion step back half a step and stop.
      x[k] -= 0.5 * dt_prev * vx[k];
      y[k] -= 0.5 * dt_prev * vy[k];
      vx[k] = 0.0;
      vy[k] = 0.0;
      if constexpr (Rot) {
        th[k] -= 0.5 * dt_prev * om[k];
        om[k] = 0.0;
      }
    } else if (b != 0.0 || a != 1.0) {
      vx[k] = a * vx[k] + b * fx[k];
      vy[k] = a * vy[k] + b * fy[k];
      if constexpr (Rot) om[k] = a * om[k] + b * tq[k] / (r[k] * r[k]);
    }
    vx[k] += h * (fx[k] * im[k] - drag * vx[k]);
    vy[k] += h * (fy[k] * im[k] - drag * vy[k]);
    x[k] += dt * vx[k];
    y[k] += dt * vy[k];
    if constexpr (Rot) {
      om[k] += h * (tq[k] * ii[k] - drag * om[k]);
      th[k] += dt * om[k];
    }
    moved = std::max(moved, x[k] * x[k] + y[k] * y[k]);
  }
  return moved;
}

// Assembles each particle's force and torque from the pair pass (Simulation::force_parts: A + B), then
// the second half kick and the block reductions, in one pass over the particles.
template <bool Rot>
Sums post_step(Simulation& s, double dt, double drag, std::vector<Sums>& blocks) {
  const std::size_t n = s.size();
  double* vx = s.vx.data();
  double* vy = s.vy.data();
  double* fx = s.fx.data();
  double* fy = s.fy.data();
  const double* im = s.inv_mass.data();
  double* om = s.omega.data();
  double* tq = s.torque.data();
  const double* ii = s.inv_inertia.data();
  const double* r = s.radius.data();
  const Simulation::ForceParts fp = s.force_parts();
  const double h = 0.5 * dt;
  const std::size_t nb = (n + kBlock - 1) / kBlock;
  blocks.resize(nb);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::ptrdiff_t b = 0; b < static_cast<std::ptrdiff_t>(nb); ++b) {
    Sums q;
    const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
    const std::size_t end = std::min(n, begin + kBlock);
    for (std::size_t k = begin; k < end; ++k) {
      fx[k] = fp.ax[k] + fp.ax[n + k];
      fy[k] = fp.ay[k] + fp.ay[n + k];
      if constexpr (Rot) tq[k] = r[k] * (fp.at[k] + fp.at[n + k]);
      vx[k] += h * (fx[k] * im[k] - drag * vx[k]);
      vy[k] += h * (fy[k] * im[k] - drag * vy[k]);
      const double f2 = fx[k] * fx[k] + fy[k] * fy[k];
      q.power += fx[k] * vx[k] + fy[k] * vy[k];
      q.v2 += vx[k] * vx[k] + vy[k] * vy[k];
      q.f2 += f2;
      q.max_f2 = std::max(q.max_f2, f2);
      q.kinetic += (vx[k] * vx[k] + vy[k] * vy[k]) / im[k];
      if constexpr (Rot) {
        om[k] += h * (tq[k] * ii[k] - drag * om[k]);
        const double tr = tq[k] / r[k];
        const double wr = om[k] * r[k];
        q.power += tq[k] * om[k];
        q.v2 += wr * wr;
        q.f2 += tr * tr;
        q.max_t2 = std::max(q.max_t2, tr * tr);
        q.kinetic += om[k] * om[k] / ii[k];
      }
    }
    blocks[static_cast<std::size_t>(b)] = q;
  }
  Sums t;
  for (const Sums& q : blocks) {
    t.power += q.power, t.v2 += q.v2, t.f2 += q.f2, t.kinetic += q.kinetic;
    t.max_f2 = std::max(t.max_f2, q.max_f2);
    t.max_t2 = std::max(t.max_t2, q.max_t2);
  }
  return t;
}

// Residuals of the current forces without moving anything (the relaxation's start).
Sums residual_sums(const Simulation& s) {
  Sums t;
  for (std::size_t k = 0; k < s.size(); ++k) {
    t.max_f2 = std::max(t.max_f2, s.fx[k] * s.fx[k] + s.fy[k] * s.fy[k]);
    if (s.frictional()) {
      const double tr = s.torque[k] / s.radius[k];
      t.max_t2 = std::max(t.max_t2, tr * tr);
    }
    t.kinetic += (s.vx[k] * s.vx[k] + s.vy[k] * s.vy[k]) / s.inv_mass[k];
  }
  return t;
}

template <bool Rot>
RelaxReport relax_impl(Simulation& sim, const RelaxOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t rebuilds0 = sim.rebuilds();
  const double rebuild_s0 = sim.rebuild_seconds();
  RelaxReport rep;
  const bool fire = o.method == core::Relaxer::fire;
  const double drag = fire ? 0.0 : o.drag;
  // FIRE parameters (Bitzek 2006; Guenole 2020): N_delay, f_inc, f_dec, alpha_0, f_alpha.
  constexpr int kDelay = 5;
  constexpr double kInc = 1.1, kDec = 0.5, kAlpha0 = 0.1, kFAlpha = 0.99;
  const double dt_max = fire ? o.fire_dt_max * o.dt : o.dt;
  const double dt_min = 0.02 * o.dt;
  // Hertz with the automatic dt: velocity Verlet's bound for a packing's fastest modes at the
  // largest overlap present (docs/engine.md, Timestep and stability). dt was chosen at the
  // reference overlap stiffness_overlap; a compression step can press contacts far deeper,
  // where both the stiffness and the damping grow as sqrt(overlap), and a damping-limited dt
  // would leave the bound. Infinite (never binding) for linear laws and a user's dt.
  const double m_min = o.stiffness_overlap > 0.0 ? sim.min_mass() : 0.0;
  const double r_max = o.stiffness_overlap > 0.0 ? sim.max_radius() : 0.0;
  auto stable = [&](double xm) {
    if (!(o.stiffness_overlap > 0.0) || !(xm > o.stiffness_overlap)) return kInfinity;
    return contact_modes(sim.contact(), m_min, r_max, xm, drag).limit(kNormalModeFactor, kTangentialModeFactor);
  };
  // FIRE's step cap now: dt_max, raised for Hertz as the stiffest contact softens and lowered
  // below Verlet's bound as it stiffens.
  auto cap = [&] {
    if (!(o.stiffness_overlap > 0.0)) return dt_max;
    const double xm = sim.sums().max_overlap;
    const double gain = xm > 0.0 ? std::sqrt(std::sqrt(o.stiffness_overlap / xm)) : kMaxStiffnessGain;
    return std::min(dt_max * std::clamp(gain, 1.0, kMaxStiffnessGain), stable(xm));
  };
  double dt = std::min(o.dt, stable(sim.sums().max_overlap)), alpha = kAlpha0, max_dt = dt;
  int n_pos = 0;
  bool reset = false;
  double dt_prev = dt, a = 1.0, b = 0.0;
  std::vector<Sums> blocks;

  sim.compute_forces(0.0);
  Sums q = residual_sums(sim);
  TeamGovernor gov(sim.size(), sim.n_pairs());
  std::int64_t step = 0;
  // Blow-up detection, every step at the cost of two comparisons on sums the step computes
  // anyway (docs/engine.md, Blow-up detection): a non-finite force or kinetic-energy sum, or a
  // kinetic energy above kRunaway times an upper bound of the start's energy (elastic normal
  // and tangential energy <= 1/2 xi_max sum fn (1 + mu^2 kn / kt), plus the kinetic energy).
  // Relaxation only dissipates (FIRE's mixing keeps |v|), so this never fires on a stable run.
  const core::ContactParams& cp = sim.contact();
  const double mu_term = sim.frictional() ? cp.friction * cp.friction / cp.kt_over_kn : 0.0;
  const double e0 = 0.5 * (sim.sums().max_overlap * sim.sums().sum_fn * (1.0 + mu_term) + q.kinetic);
  const double kinetic_max = 2.0 * kRunaway * e0;  // q.kinetic is twice the kinetic energy
  auto blown_up = [&] { return !(q.kinetic <= kinetic_max) || !(q.max_f2 < kInfinity) || !(q.max_t2 < kInfinity); };
  auto finish = [&](core::Termination why) {
    const ContactSums& c = sim.sums();
    rep.termination = why;
    rep.steps = step;
    rep.max_dt = max_dt;
    rep.rebuilds = sim.rebuilds() - rebuilds0;
    rep.rebuild_s = sim.rebuild_seconds() - rebuild_s0;
    rep.mean_fn = c.mean_fn();
    rep.mean_overlap = c.mean_overlap();
    rep.max_overlap = c.max_overlap;
    rep.n_contacts = c.n_contacts;
    const double fn = c.mean_fn();
    rep.max_force_residual = fn > 0.0 ? std::sqrt(q.max_f2) / fn : core::kNaN;
    rep.max_torque_residual = fn > 0.0 ? std::sqrt(q.max_t2) / fn : core::kNaN;
    rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  for (;;) {
    const ContactSums& c = sim.sums();
    const double fn = c.mean_fn();
    if (blown_up() || !std::isfinite(c.sum_fn) || !std::isfinite(c.sum_overlap)) return finish(core::Termination::blown_up);
    const bool few_contacts = 2.0 * static_cast<double>(c.n_contacts) <
                              o.unjammed_coordination * static_cast<double>(sim.size());
    if (c.n_contacts == 0 || c.max_overlap <= o.unjammed_overlap ||
        (few_contacts && c.mean_overlap() <= o.unjammed_mean_overlap)) {
      // Unjammed: no forces left to balance. Without contacts, wait for the motion to stop.
      if (c.n_contacts > 0 || q.kinetic <= 1e-30 * static_cast<double>(sim.size())) return finish(core::Termination::unjammed);
    } else if (fn > 0.0) {
      const double lim = o.tol * fn;
      // A squared limit below the smallest normal double cannot be resolved (kn or tol far
      // out of scale): never "converged" on an underflow, the relaxation runs to max_steps.
      const bool resolvable = lim * lim >= std::numeric_limits<double>::min();
      if (resolvable && q.max_f2 <= lim * lim && q.max_t2 <= lim * lim) return finish(core::Termination::converged);
      const double coarse = o.overshoot_tol * fn;
      if (c.mean_overlap() > o.overshoot_overlap && q.max_f2 <= coarse * coarse && q.max_t2 <= coarse * coarse)
        return finish(core::Termination::overshoot);
    }
    if (step >= o.max_steps) return finish(core::Termination::max_steps);
    if ((step & 255) == 0) {
      if (o.stop && o.stop->load(std::memory_order_relaxed)) return finish(core::Termination::interrupted);
      if (o.on_tick && step > 0) o.on_tick(step, sim.sums());
    }

    gov.begin_step();
    const bool rebuilt = sim.rebuild_if_moved(pre_step<Rot>(sim, dt, reset, dt_prev, a, b, drag));
    sim.pair_pass(dt);
    q = post_step<Rot>(sim, dt, drag, blocks);
    gov.end_step(rebuilt);
    max_dt = std::max(max_dt, dt);
    ++step;
    if (!fire) {
      dt = std::min(o.dt, stable(sim.sums().max_overlap));
      continue;
    }
    dt_prev = dt;
    const double dt_cap = cap();
    dt = std::min(dt, dt_cap);  // a contact got stiffer (Hertz); dt_max otherwise, a no-op
    if (q.power > 0.0) {
      reset = false;
      a = 1.0 - alpha;
      b = q.f2 > 0.0 ? alpha * std::sqrt(q.v2 / q.f2) : 0.0;
      if (++n_pos > kDelay) {
        dt = std::min(dt * kInc, dt_cap);
        alpha *= kFAlpha;
      }
    } else {
      reset = true;
      a = 1.0, b = 0.0;
      n_pos = 0;
      dt = std::max(dt * kDec, dt_min);
      alpha = kAlpha0;
    }
  }
}

}  // namespace

void RelaxOptions::validate() const {
  auto bad = [](const char* field, double v, const char* rule) {
    throw core::InputError("", 0, field, core::format_value(v), rule);
  };
  if (!(tol > 0.0)) bad("tol", tol, "must be > 0");
  if (!(dt > 0.0) || !std::isfinite(dt)) bad("dt", dt, "must be finite and > 0");
  if (!(fire_dt_max >= 1.0)) bad("fire_dt_max", fire_dt_max, "must be >= 1");
  if (!(stiffness_overlap >= 0.0) || !std::isfinite(stiffness_overlap)) bad("stiffness_overlap", stiffness_overlap, "must be finite and >= 0");
  if (!(drag >= 0.0)) bad("drag", drag, "must be >= 0");
  if (max_steps < 0) bad("max_steps", static_cast<double>(max_steps), "must be >= 0");
  if (!(unjammed_overlap >= 0.0)) bad("unjammed_overlap", unjammed_overlap, "must be >= 0");
  if (!(unjammed_mean_overlap >= 0.0)) bad("unjammed_mean_overlap", unjammed_mean_overlap, "must be >= 0");
  if (!(unjammed_coordination >= 0.0)) bad("unjammed_coordination", unjammed_coordination, "must be >= 0");
  if (!(overshoot_overlap > 0.0)) bad("overshoot_overlap", overshoot_overlap, "must be > 0");
  if (!(overshoot_tol > 0.0)) bad("overshoot_tol", overshoot_tol, "must be > 0");
}

double verlet_limit(double omega2, double gamma) {
  // omega^2 dt^2 + 2 gamma dt = 4, the positive root written without cancellation.
  return 4.0 / (gamma + std::sqrt(gamma * gamma + 4.0 * omega2));
}

ContactModes contact_modes(const core::ContactParams& c, double min_mass, double max_radius, double overlap,
                           double drag) {
  const double m_eff = 0.5 * min_mass;
  const bool hertz = c.law == core::ContactLaw::hertz;
  const double s = hertz ? std::sqrt(0.5 * max_radius * overlap) : 1.0;
  ContactModes m;
  m.omega2_n = (hertz ? 1.5 : 1.0) * c.kn * s / m_eff;
  m.gamma_n = c.damping_normal * s + drag;
  if (c.friction > 0.0) {
    m.omega2_t = 3.0 * c.kt_over_kn * c.kn * s / m_eff;
    m.gamma_t = 3.0 * c.damping_tangential * s + drag;
  }
  return m;
}

double ContactModes::limit(double scale_n, double scale_t) const {
  double l = verlet_limit(scale_n * omega2_n, scale_n * gamma_n);
  if (omega2_t > 0.0) l = std::min(l, verlet_limit(scale_t * omega2_t, scale_t * gamma_t));
  return l;
}

const char* ContactModes::dominant_key(double scale_n, double scale_t) const {
  const double ln = verlet_limit(scale_n * omega2_n, scale_n * gamma_n);
  const bool tangential = omega2_t > 0.0 && verlet_limit(scale_t * omega2_t, scale_t * gamma_t) < ln;
  const double w2 = tangential ? scale_t * omega2_t : scale_n * omega2_n;
  const double g = tangential ? scale_t * gamma_t : scale_n * gamma_n;
  const double dt = verlet_limit(w2, g);
  const bool damping = 2.0 * g * dt > w2 * dt * dt;
  if (tangential) return damping ? "contact.damping_tangential" : "contact.kt_over_kn";
  return damping ? "contact.damping_normal" : "contact.kn";
}

double dt_factor(const core::Scene& scene) {
  return scene.protocol.relaxer == core::Relaxer::fire ? RelaxOptions{}.fire_dt_max : 1.0;
}

double automatic_dt(const core::Scene& scene, double min_mass, double max_radius) {
  if (scene.protocol.dt > 0.0) return scene.protocol.dt;
  const core::ContactParams& c = scene.contact;
  // Rotation is stiffer than translation: a disk (I = m r^2 / 2) turning against a tangential
  // spring kt has omega^2 = 2 kt / m, so the stiffest mode has k = max(kn, 2 kt). (With
  // max(kn, kt) FIRE's grown step left Verlet's stability range at kt/kn = 1.)
  double k = c.kn * std::max(1.0, 2.0 * c.kt_over_kn);
  if (c.law == core::ContactLaw::hertz) k *= 1.5 * std::sqrt(0.5 * max_radius * automatic_dt_overlap(scene));
  const double dt_stiffness = 0.2 / std::sqrt(k / min_mass);
  // Damping: FIRE's largest step (dt_factor dt) within velocity Verlet's bound for the fastest
  // modes of a packing (kNormalModeFactor, kTangentialModeFactor times the stiffest, most
  // damped pair). For the bundled scenes (damping_normal 0.5) dt_stiffness is the smaller.
  const double drag = scene.protocol.relaxer == core::Relaxer::damped ? RelaxOptions{}.drag : 0.0;
  const double overlap = c.law == core::ContactLaw::hertz ? automatic_dt_overlap(scene) : 0.0;
  const ContactModes modes = contact_modes(c, min_mass, max_radius, overlap, drag);
  const double dt_damping = modes.limit(kNormalModeFactor, kTangentialModeFactor) / dt_factor(scene);
  return std::min(dt_stiffness, dt_damping);
}

double automatic_dt_overlap(const core::Scene& scene) {
  if (scene.contact.law != core::ContactLaw::hertz || scene.protocol.dt > 0.0) return 0.0;
  return 4.0 * std::max(scene.protocol.target_mean_overlap, 1e-4);
}

// One pass over the particles between two pair passes of plain velocity Verlet: assemble the
// force, the second half kick of this step, the first half kick and the drift of the next
// (the two kicks are kept as two additions: the same bits as separate passes).
template <bool Rot>
double md_pass(Simulation& s, double dt) {
  const std::size_t n = s.size();
  double* __restrict x = s.ux.data();
  double* __restrict y = s.uy.data();
  double* __restrict vx = s.vx.data();
  double* __restrict vy = s.vy.data();
  const double* __restrict im = s.inv_mass.data();
  double* __restrict th = s.angle.data();
  double* __restrict om = s.omega.data();
  const double* __restrict ii = s.inv_inertia.data();
  const double* __restrict r = s.radius.data();
  const Simulation::ForceParts fp = s.force_parts();
  const double* __restrict pax = fp.ax;
  const double* __restrict pay = fp.ay;
  const double* __restrict pat = fp.at;
  const double h = 0.5 * dt;
  double moved = 0.0;
#pragma omp parallel for simd schedule(static) reduction(max : moved) if (n > kParallelMin)
  for (std::ptrdiff_t kk = 0; kk < static_cast<std::ptrdiff_t>(n); ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    // fx, fy and the torque are not stored here (run_md's last step stores them): fewer bytes
    // per step, which is what the large-N throughput is bound by.
    const double ax = (pax[k] + pax[n + k]) * im[k], ay = (pay[k] + pay[n + k]) * im[k];
    vx[k] += h * ax;
    vy[k] += h * ay;
    vx[k] += h * ax;
    vy[k] += h * ay;
    x[k] += dt * vx[k];
    y[k] += dt * vy[k];
    if constexpr (Rot) {
      const double al = r[k] * (pat[k] + pat[n + k]) * ii[k];
      om[k] += h * al;
      om[k] += h * al;
      th[k] += dt * om[k];
    }
    moved = std::max(moved, x[k] * x[k] + y[k] * y[k]);
  }
  return moved;
}

// run_md's blow-up check, one pass over 4 arrays every kMdBlowUpCheck steps (well under 1% of
// the steps' cost): every position and velocity finite, and no disk moving more than the
// smallest radius in one step (|v| dt > r_min: it would pass through its neighbours, a state
// no quasi-static run comes near; docs/engine.md, Blow-up detection).
static bool md_state_ok(const Simulation& s, double dt) {
  const std::size_t n = s.size();
  const double r_min = *std::min_element(s.radius.begin(), s.radius.end());
  const double v2_max = (r_min / dt) * (r_min / dt);
  bool ok = true;
  for (std::size_t k = 0; k < n; ++k) {
    const double v2 = s.vx[k] * s.vx[k] + s.vy[k] * s.vy[k];
    ok &= std::isfinite(s.ux[k]) & std::isfinite(s.uy[k]) & (v2 <= v2_max);  // NaN v2 fails too
  }
  return ok;
}

template <bool Rot>
MdReport md_impl(Simulation& sim, double dt, std::int64_t n_steps) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t rebuilds0 = sim.rebuilds();
  std::vector<Sums> blocks;
  MdReport r;
  r.steps = n_steps;
  sim.compute_forces(0.0);
  if (n_steps > 0) {
    double moved = pre_step<Rot>(sim, dt, false, dt, 1.0, 0.0, 0.0);
    TeamGovernor gov(sim.size(), sim.n_pairs());
    for (std::int64_t k = 0; k < n_steps; ++k) {
      if (k % kMdBlowUpCheck == 0 && !md_state_ok(sim, dt)) {
        // a non-finite state would feed the neighbour list NaN positions (docs/engine.md, Limits)
        r.steps = k;
        r.termination = core::Termination::blown_up;
        break;
      }
      gov.begin_step();
      const bool rebuilt = sim.rebuild_if_moved(moved);
      sim.pair_pass(dt);
      if (k + 1 < n_steps) moved = md_pass<Rot>(sim, dt);
      gov.end_step(rebuilt);
    }
    if (r.termination == core::Termination::completed) {
      post_step<Rot>(sim, dt, 0.0, blocks);
      if (!md_state_ok(sim, dt)) r.termination = core::Termination::blown_up;
    }
  }
  r.rebuilds = sim.rebuilds() - rebuilds0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

MdReport run_md(Simulation& sim, double dt, std::int64_t n_steps) {
  if (!(dt > 0.0)) throw core::InputError("", 0, "dt", core::format_value(dt), "must be > 0");
  return sim.frictional() ? md_impl<true>(sim, dt, n_steps) : md_impl<false>(sim, dt, n_steps);
}

RelaxReport relax(Simulation& sim, const RelaxOptions& options) {
  options.validate();
  return sim.frictional() ? relax_impl<true>(sim, options) : relax_impl<false>(sim, options);
}

}  // namespace jamkit::engine
