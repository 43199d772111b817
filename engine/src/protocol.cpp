#include "jamkit/engine/protocol.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/engine/placement.hpp"

namespace jamkit::engine {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Names of the protocol attributes stored with each state (StateInfo::extra) for --resume.
constexpr const char* kGridIndex = "grid_index";          // k of this state on the <xi_n> grid
constexpr const char* kSlope = "slope_dxi_dphi";          // current estimate of d<xi_n>/dphi
constexpr const char* kCoarseStep = "coarse_phi_step";    // step in phi while unjammed
constexpr const char* kRelaxations = "relaxations";       // relaxations of the run so far
// The search for the first stored state ("below jamming"): its cost, stored with every state.
constexpr const char* kSearchRelaxations = "search_relaxations";
constexpr const char* kSearchSteps = "search_md_steps";
constexpr const char* kSearchWall = "search_wall_s";

}  // namespace

GenerateStart GenerateStart::from_scene(const core::Scene& scene) {
  GenerateStart s;
  const std::string& from = scene.start.from;
  if (from.empty()) {
    s.packing = random_placement(scene);
  } else if (ends_with(from, ".h5") || ends_with(from, ".hdf5")) {
    core::RunReader r(from);
    if (r.n_states() == 0) throw core::InputError(scene.source, 0, "start.from", from, "the run holds no state");
    const long k = scene.start.state < 0 ? static_cast<long>(r.n_states()) - 1 : scene.start.state;
    s.packing = r.read_state(static_cast<std::size_t>(k)).packing;
  } else {
    s.packing = core::read_lammps_data(from);
  }
  s.packing.friction = scene.contact.friction;
  if (scene.contact.friction == 0.0)  // a frictionless run carries no tangential history
    for (auto& c : s.packing.contacts) c.ft = 0.0, c.spring = 0.0;
  return s;
}

GenerateStart GenerateStart::resume(const core::StoredState& last) {
  GenerateStart s;
  s.packing = last.packing;
  s.resumed = last.info;
  return s;
}

std::int64_t expected_states(const core::Scene& scene) {
  const auto& pr = scene.protocol;
  const double decades = std::log10(pr.target_mean_overlap / pr.first_mean_overlap);
  // SPEC.md (Protocol 4): states are stored until <xi_n> exceeds the target, so the last grid
  // value is the first at or beyond it (ceil), not the last below it.
  return static_cast<std::int64_t>(std::ceil(decades * pr.states_per_decade - 1e-9)) + 1;
}

GenerateReport generate(const core::Scene& scene, core::RunWriter& writer, GenerateStart start,
                        const GenerateOptions& options) {
  const auto t0 = Clock::now();
  const core::ProtocolParams& pr = scene.protocol;
  GenerateReport rep;
  rep.states_stored = 0, rep.relaxations = 0, rep.rejected_steps = 0, rep.md_steps = 0;
  rep.max_steps_states = 0, rep.max_residual = 0.0, rep.relax_s = 0.0;
  const double write_s0 = writer.write_seconds();

  // Grid of stored <xi_n>: first * 10^(k / spd); a state is stored when it lands within a
  // quarter of the grid spacing (in log) of the next grid value.
  const double spd = pr.states_per_decade;
  auto grid = [&](std::int64_t k) { return pr.first_mean_overlap * std::pow(10.0, static_cast<double>(k) / spd); };
  const double window = std::pow(10.0, 0.25 / spd);
  const std::int64_t last_k = expected_states(scene) - 1;

  Simulation current(start.packing, scene.contact, options.simulation);
  RelaxOptions ro;
  ro.method = pr.relaxer;
  ro.tol = pr.tol;
  ro.dt = automatic_dt(scene, current.min_mass(), current.max_radius());
  ro.stiffness_overlap = automatic_dt_overlap(scene);
  ro.max_steps = pr.max_relax_steps;
  ro.unjammed_overlap = 1e-3 * pr.first_mean_overlap;
  // Earlier: overlaps a decade below the first stored state with fewer contacts than a rigid
  // packing (z_iso = 3 frictional, 4 frictionless) with up to 20% rattlers could carry.
  ro.unjammed_mean_overlap = 1e-1 * pr.first_mean_overlap;
  ro.unjammed_coordination = 0.8 * (scene.contact.friction > 0.0 ? 3.0 : 4.0);
  ro.stop = options.stop;
  rep.dt = ro.dt;

  // Protocol state: the current relaxed configuration and what the next step depends on.
  std::int64_t k_next = 0;
  double slope = core::kNaN;
  double coarse = options.coarse_phi_step;
  std::int64_t total_steps = 0, relaxations_total = 0;
  double wall_before = 0.0;
  bool jammed = false;
  double xi_c = 0.0;
  double phi_c = current.packing_fraction();
  // The search below jamming: up to and including the first stored state.
  std::int64_t search_relaxations = 0, search_steps = 0;
  double search_wall = 0.0;
  bool searching = writer.n_states() == 0;

  auto interrupted = [&] { return options.stop && options.stop->load(); };
  // Progress: the trial being relaxed (phi, its <xi_n> now, the MD steps it took so far).
  auto progress = [&](double phi, double xi, std::int64_t steps_now) {
    if (!options.on_progress) return;
    ProtocolProgress pg;
    pg.states = static_cast<std::int64_t>(writer.n_states());
    pg.searching = writer.n_states() == 0;
    pg.compression_step = relaxations_total + (steps_now >= 0 ? 1 : 0);
    pg.phi = phi;
    pg.mean_overlap = xi;
    pg.relaxations = relaxations_total;
    pg.md_steps = total_steps + std::max<std::int64_t>(steps_now, 0);
    pg.wall_s = wall_before + seconds_since(t0);
    options.on_progress(pg);
  };
  auto count = [&](const RelaxReport& r) {
    ++relaxations_total;
    ++rep.relaxations;
    rep.md_steps += r.steps;
    total_steps += r.steps;
    rep.relax_s += r.wall_s;
  };
  if (start.resumed) {
    const core::StateInfo& in = *start.resumed;
    auto get = [&](const char* key) {
      auto it = in.extra.find(key);
      if (it == in.extra.end())
        throw core::InputError(writer.path(), 0, key, "", "missing: the run was not written by jamkit generate");
      return it->second;
    };
    k_next = static_cast<std::int64_t>(get(kGridIndex)) + 1;
    slope = get(kSlope);
    coarse = get(kCoarseStep);
    relaxations_total = static_cast<std::int64_t>(get(kRelaxations));
    total_steps = in.total_steps;
    wall_before = in.total_wall_s;
    jammed = true;
    xi_c = in.mean_overlap;
    searching = false;
    // Runs written before the search's cost was recorded: unknown (NaN / -1).
    auto opt = [&](const char* key) {
      auto it = in.extra.find(key);
      return it == in.extra.end() ? core::kNaN : it->second;
    };
    search_wall = opt(kSearchWall);
    search_steps = std::isfinite(opt(kSearchSteps)) ? static_cast<std::int64_t>(opt(kSearchSteps)) : -1;
    search_relaxations = std::isfinite(opt(kSearchRelaxations)) ? static_cast<std::int64_t>(opt(kSearchRelaxations)) : -1;
    if (k_next > last_k || in.mean_overlap > pr.target_mean_overlap) {
      rep.termination = "target_reached";
      rep.states_total = static_cast<std::int64_t>(writer.n_states());
      rep.final_mean_overlap = in.mean_overlap;
      rep.wall_s = seconds_since(t0);
      rep.write_s = 0.0;
      rep.search_relaxations = search_relaxations, rep.search_md_steps = search_steps, rep.search_s = search_wall;
      rep.above_relaxations = search_relaxations >= 0 ? relaxations_total - search_relaxations : -1;
      rep.above_md_steps = search_steps >= 0 ? total_steps - search_steps : -1;
      rep.above_s = wall_before - search_wall;
      return rep;
    }
  } else {
    // Relax the start (a no-op for random placement) and classify it.
    RelaxReport r = relax(current, ro);
    count(r);
    ++search_relaxations, search_steps += r.steps;
    if (r.termination == "interrupted") {
      rep.termination = "interrupted";
    } else if (r.termination != "unjammed") {
      jammed = true;
      xi_c = r.mean_overlap;
      while (k_next < last_k && grid(k_next) * window < xi_c) ++k_next;
    }
    phi_c = current.packing_fraction();
  }

  while (rep.termination.empty()) {
    if (interrupted()) {
      rep.termination = "interrupted";
      break;
    }
    if (static_cast<long>(writer.n_states()) >= pr.max_states) {
      rep.termination = "max_states";
      break;
    }
    const double target = grid(k_next);
    const bool first_state = writer.n_states() == 0;
    const double cap = first_state ? pr.first_state_max_overlap : 0.0;
    const double upper = std::max(target * window, cap);  // the highest <xi_n> stored
    double dphi = coarse;
    if (jammed) {
      const double c = slope > 0.0 ? slope : 0.5;  // <xi_n> ~ 0.5 (phi - phi_J) for disks near r = 1
      dphi = std::max((target - xi_c) / c, 1e-14 * phi_c);
    }
    Simulation trial = current;
    const double phi_t = phi_c + dphi;
    trial.compress_to(phi_t);
    const bool tiny_step = dphi <= 1e-12 * phi_c;
    // A trial clearly past the target window (1.5x its upper edge, judged at a coarse residual)
    // is rejected without relaxing it to tol: near jamming that relaxation can take 10^5 steps
    // only to be thrown away. A tiny step is always relaxed fully: it is stored in any case.
    // The first state may be accepted anywhere up to first_state_max_overlap (if set): such a
    // trial must be relaxed fully.
    RelaxOptions rt = ro;
    if (!tiny_step) rt.overshoot_overlap = 1.5 * upper;
    if (options.on_progress)
      rt.on_tick = [&](std::int64_t steps_now, const ContactSums& cs) { progress(phi_t, cs.mean_overlap(), steps_now); };
    RelaxReport r = relax(trial, rt);
    count(r);
    if (searching) ++search_relaxations, search_steps += r.steps;
    if (r.termination == "interrupted") {
      rep.termination = "interrupted";
      break;
    }
    auto log = [&](const char* what) {
      if (options.on_relaxation) options.on_relaxation(phi_t, r, what);
      progress(phi_t, r.mean_overlap, -1);
    };
    if (r.termination == "unjammed") {
      log("unjammed");
      // Friction makes phi_J path dependent: a packing can unjam again under compression. Let
      // the step grow back geometrically so the search does not crawl after a small step.
      coarse = std::min(1.25 * coarse, options.coarse_phi_step);
      current = std::move(trial);
      phi_c = phi_t;
      jammed = false;
      slope = core::kNaN;
      continue;
    }
    const double xi = r.mean_overlap;
    const bool accept_first = cap > 0.0 && r.termination == "converged" && xi >= target / window && xi <= cap;
    if (accept_first)  // stored as it is; the grid continues above it
      while (k_next < last_k && grid(k_next + 1) <= xi * window) ++k_next;
    if ((r.termination == "overshoot" || xi > target * window) && !tiny_step && !accept_first) {
      // Overshoot: undo the step and take a smaller one.
      ++rep.rejected_steps;
      log("rejected");
      if (jammed) {
        slope = (xi - xi_c) / dphi;
      } else {
        // phi_J lies in (phi_c, phi_t); with <xi_n> ~ c (phi - phi_J) the step that reaches
        // the target is about dphi - (xi - target) / c. Trust it only within [1/16, 1/2] of
        // the failed step.
        const double c = slope > 0.0 ? slope : 1.0;
        coarse = std::clamp(dphi - (xi - target) / c, dphi / 16.0, dphi / 2.0);
      }
      continue;
    }
    const double new_slope = jammed ? (xi - xi_c) / dphi : xi / dphi;
    if (new_slope > 0.0) slope = new_slope;
    if (xi >= target / window || tiny_step || accept_first) {
      log("stored");
      core::Packing p = trial.to_packing();
      if (searching) {
        searching = false;
        search_wall = wall_before + seconds_since(t0);
      }
      core::StateInfo info;
      info.mean_overlap = xi;
      info.packing_fraction = trial.packing_fraction();
      info.max_residual = r.max_force_residual;
      info.max_torque_residual = r.max_torque_residual;
      info.tol = pr.tol;
      info.mean_fn = r.mean_fn;
      info.steps = r.steps;
      info.total_steps = total_steps;
      info.wall_s = r.wall_s;
      info.total_wall_s = wall_before + seconds_since(t0);
      info.termination = r.termination;
      info.extra[kGridIndex] = static_cast<double>(k_next);
      info.extra[kSlope] = slope;
      info.extra[kCoarseStep] = coarse;
      info.extra[kRelaxations] = static_cast<double>(relaxations_total);
      info.extra[kSearchRelaxations] = static_cast<double>(search_relaxations);
      info.extra[kSearchSteps] = static_cast<double>(search_steps);
      info.extra[kSearchWall] = search_wall;
      info.extra["rebuilds"] = static_cast<double>(r.rebuilds);
      info.extra["dt"] = ro.dt;
      writer.append_state(p, info);
      ++rep.states_stored;
      if (r.termination == "max_steps") ++rep.max_steps_states;
      double res = r.max_force_residual;
      if (std::isfinite(r.max_torque_residual)) res = std::max(res, r.max_torque_residual);
      rep.max_residual = std::max(rep.max_residual, res);
      rep.final_mean_overlap = xi;
      if (options.on_state) options.on_state(writer.n_states() - 1, p, info);
      // Continue from the stored state itself, exactly as a resumed run does.
      current = Simulation(p, scene.contact, options.simulation);
      phi_c = current.packing_fraction();
      xi_c = xi;
      jammed = true;
      if (k_next >= last_k || xi > pr.target_mean_overlap) {
        rep.termination = "target_reached";
        break;
      }
      ++k_next;
    } else {
      log("accepted");
      current = std::move(trial);
      phi_c = phi_t;
      xi_c = xi;
      jammed = true;
    }
  }
  rep.states_total = static_cast<std::int64_t>(writer.n_states());
  rep.wall_s = seconds_since(t0);
  rep.write_s = writer.write_seconds() - write_s0;
  const double wall_total = wall_before + rep.wall_s;
  if (searching) {  // no state stored yet: everything so far was the search
    search_wall = wall_total;
  }
  rep.search_relaxations = search_relaxations;
  rep.search_md_steps = search_steps;
  rep.search_s = search_wall;
  rep.above_relaxations = search_relaxations >= 0 ? relaxations_total - search_relaxations : -1;
  rep.above_md_steps = search_steps >= 0 ? total_steps - search_steps : -1;
  rep.above_s = wall_total - search_wall;
  return rep;
}

}  // namespace jamkit::engine
