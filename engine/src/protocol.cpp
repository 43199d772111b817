#include "jamkit/engine/protocol.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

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

// <r^2> of the scene's radius distribution (the mean disk area is pi <r^2>).
double mean_r2(const core::SystemParams& sp) {
  const double a = sp.radius_min, b = sp.radius_max;
  return sp.radius_distribution == core::RadiusDistribution::bidisperse ? 0.5 * (a * a + b * b)
                                                                         : (a * a + a * b + b * b) / 3.0;
}

// A value as the scene writes it (else formatted).
std::string shown(const core::Scene& scene, const char* key, double v) {
  std::string t = scene.value_text(key);
  return t.empty() ? core::format_value(v) : t;
}

// Scale-free checks on a user's protocol.dt: fire_dt_max dt (FIRE) or dt (damped dynamics)
// must stay below the pair limit of the stiffest, most damped contact (Hertz: at the overlap
// automatic_dt would use). min_mass, max_radius: of the disks present.
void check_dt(const core::Scene& scene, double min_mass, double max_radius) {
  const double dt = scene.protocol.dt;
  if (!(dt > 0.0)) return;
  const double overlap = scene.contact.law == core::ContactLaw::hertz
                             ? 4.0 * std::max(scene.protocol.target_mean_overlap, 1e-4)
                             : 0.0;
  const double drag = scene.protocol.relaxer == core::Relaxer::damped ? RelaxOptions{}.drag : 0.0;
  const ContactModes m = contact_modes(scene.contact, min_mass, max_radius, overlap, drag);
  // The bound the automatic dt keeps: a packing's fastest modes, kNormalModeFactor and
  // kTangentialModeFactor times the pair's (between the two a FIRE run at dt = 0.25 on the
  // default physics neither blew up nor converged).
  const double limit = m.limit(kNormalModeFactor, kTangentialModeFactor);
  const double factor = dt_factor(scene);
  if (factor * dt < limit) return;
  throw core::InputError(
      scene.source, scene.line_of("protocol.dt"), "protocol.dt", shown(scene, "protocol.dt", dt),
      fmt::format("must be below {:.4g}{}: velocity Verlet's stability limit is {:.4g} for a packing's fastest "
                  "modes ({:.4g} for the stiffest, most damped contact alone; {} sets it; docs/engine.md, Timestep "
                  "and stability; 0 = automatic)",
                  limit / factor, factor > 1.0 ? " (FIRE grows dt up to 2.5x)" : "", limit, m.limit(),
                  m.dominant_key(kNormalModeFactor, kTangentialModeFactor)));
}

// The scene key most likely behind a blow-up at base step dt.
std::string likely_key(const core::Scene& scene, const Simulation& sim) {
  if (scene.protocol.dt > 0.0) return "protocol.dt";
  const double overlap = scene.contact.law == core::ContactLaw::hertz ? automatic_dt_overlap(scene) : 0.0;
  const ContactModes m = contact_modes(scene.contact, sim.min_mass(), sim.max_radius(), overlap, 0.0);
  return m.dominant_key(kNormalModeFactor, kTangentialModeFactor);
}

}  // namespace

double min_box_side(double max_radius, const SimulationOptions& sim) { return 2.0 * (2.0 * max_radius + sim.skin); }

double max_packing_fraction(const core::Scene& scene, double min_radius) {
  const double t = std::min(scene.protocol.target_mean_overlap / (2.0 * min_radius), 0.5);
  return 1.25 * (std::numbers::pi / (2.0 * std::sqrt(3.0))) / ((1.0 - t) * (1.0 - t));
}

double bytes_per_particle(const core::Scene& scene) {
  // Verlet-list pairs per particle at phi = 1 (number density 1 / (pi <r^2>), partners within
  // 2 r_max + skin, each pair once): 3.6 for the bundled radii.
  const double reach = 2.0 * scene.system.radius_max + SimulationOptions{}.skin;
  const double pairs = reach * reach / (2.0 * mean_r2(scene.system));
  // Measured (docs/engine.md, Limits): ~600 bytes per particle plus ~90 per Verlet pair (two
  // simulations: the current state and a trial; the stored packing and its contacts; the
  // placement grid; transient copies at a neighbour-list rebuild).
  return 600.0 + 90.0 * pairs;
}

double available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  for (std::string key; in >> key;) {
    double kb = 0.0;
    in >> kb;
    if (key == "MemAvailable:") return kb * 1024.0;
    std::string unit;
    std::getline(in, unit);
  }
  const long pages = ::sysconf(_SC_AVPHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : -1.0;
}

void check_scene(const core::Scene& scene) {
  const core::SystemParams& sp = scene.system;
  const core::ProtocolParams& pr = scene.protocol;
  const bool placed = scene.start.from.empty();
  // Rounding floor of the relative residual (docs/engine.md, Rounding floor): the overlap
  // xi = r_i + r_j - |d| is rounded to ~eps 2 r_max, a relative force error of ~eps 2 r_max /
  // <xi_n> per contact. Below that at the first stored state's overlap a relaxation cannot
  // converge and runs to max_relax_steps (measured: tol 1e-11 at <xi_n> = 1e-6, floor 5.3e-10,
  // stopped at 9e-10; tol 1e-10 at 1e-5, floor 5.3e-11, converged). Within ~2x above it a
  // relaxation may still end at the step cap (exit 3, the no-progress guard).
  constexpr double kTolFloorFactor = 1.0;
  const double floor = kTolFloorFactor * std::numeric_limits<double>::epsilon() * 2.0 * sp.radius_max /
                       pr.first_mean_overlap;
  if (pr.tol < floor)
    throw core::InputError(scene.source, scene.line_of("protocol.tol"), "protocol.tol", shown(scene, "protocol.tol", pr.tol),
                           fmt::format("must be at least {:.2g}: the rounding floor of the residual at <xi_n> = "
                                       "protocol.first_mean_overlap = {:.3g} (docs/engine.md, Rounding floor)",
                                       floor, pr.first_mean_overlap));
  if (!placed) return;  // the disks come from a file: check_start and generate check them
  check_dt(scene, sp.radius_min * sp.radius_min, sp.radius_max);
  // The box at phi = 1 (denser than any jammed state the protocol stores for targets <~ 0.04)
  // must hold the nearest-image rule.
  const double area = static_cast<double>(sp.n_particles) * std::numbers::pi * mean_r2(sp);
  const double lx = std::sqrt(area / sp.aspect_ratio), ly = sp.aspect_ratio * lx;
  const double need = min_box_side(sp.radius_max);
  if (!(std::min(lx, ly) >= need)) {
    const double n_min = std::ceil(need * need * std::max(sp.aspect_ratio, 1.0 / sp.aspect_ratio) /
                                   (std::numbers::pi * mean_r2(sp)));
    const bool by_aspect = sp.aspect_ratio != 1.0 && std::min(lx, ly) * std::sqrt(std::max(sp.aspect_ratio, 1.0 / sp.aspect_ratio)) >= need;
    const char* key = by_aspect ? "system.aspect_ratio" : "system.n_particles";
    std::string value = scene.value_text(key);
    if (value.empty()) value = by_aspect ? core::format_value(sp.aspect_ratio) : std::to_string(sp.n_particles);
    throw core::InputError(
        scene.source, scene.line_of(key), key, value,
        fmt::format("the box at packing fraction 1 would be {:.3g} x {:.3g}, narrower than {:.3g} = 2 (2 radius_max + "
                    "skin 0.3) that the nearest-image rule needs: n_particles must be at least {:.0f} at "
                    "aspect_ratio {} (docs/engine.md, Limits)",
                    lx, ly, need, n_min, fmt::format("{:g}", sp.aspect_ratio)));
  }
  const double need_bytes = bytes_per_particle(scene) * static_cast<double>(sp.n_particles);
  const double have = available_memory_bytes();
  if (have > 0.0 && need_bytes > have)
    throw core::InputError(scene.source, scene.line_of("system.n_particles"), "system.n_particles",
                           std::to_string(sp.n_particles),
                           fmt::format("needs about {:.3g} GB ({:.0f} bytes per particle, docs/engine.md, Limits); this "
                                       "machine has {:.3g} GB available",
                                       need_bytes / 1e9, bytes_per_particle(scene), have / 1e9));
}

void check_start(const core::Packing& p, const std::string& source, const SimulationOptions& sim) {
  const std::size_t n = p.size();
  auto bad = [&](const std::string& field, const std::string& value, const std::string& rule) {
    throw core::InputError(source, 0, field, value, rule);
  };
  if (n < 2) bad("n_particles", std::to_string(n), "a packing needs at least 2 disks");
  if (!(p.box.lx > 0.0) || !(p.box.ly > 0.0) || !std::isfinite(p.box.lx) || !std::isfinite(p.box.ly))
    bad("box", fmt::format("{} x {}", core::format_value(p.box.lx), core::format_value(p.box.ly)),
        "must be finite and > 0");
  double rmax = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(p.radius[k] > 0.0) || !std::isfinite(p.radius[k]))
      bad(fmt::format("radius[{}]", k), core::format_value(p.radius[k]), "must be finite and > 0");
    if (!std::isfinite(p.x[k]) || !std::isfinite(p.y[k]))
      bad(fmt::format("position[{}]", k), fmt::format("({}, {})", core::format_value(p.x[k]), core::format_value(p.y[k])),
          "must be finite");
    rmax = std::max(rmax, p.radius[k]);
  }
  const double need = min_box_side(rmax, sim);
  if (std::min(p.box.lx, p.box.ly) < need)
    bad("box", fmt::format("{} x {}", core::format_value(p.box.lx), core::format_value(p.box.ly)),
        fmt::format("narrower than {:.3g} = 2 (2 r_max + skin), which the nearest-image rule needs (r_max = {})", need,
                    core::format_value(rmax)));
  // Two disks at one point have no contact normal (the force loop treats them as apart): they
  // would never separate.
  std::vector<std::pair<double, double>> at(n);
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) {
    at[k] = {core::Box::wrap(p.x[k], p.box.lx), core::Box::wrap(p.y[k], p.box.ly)};
    order[k] = k;
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return at[a] < at[b]; });
  for (std::size_t q = 1; q < n; ++q)
    if (at[order[q]] == at[order[q - 1]])
      bad(fmt::format("position[{}]", std::max(order[q], order[q - 1])),
          fmt::format("({}, {})", core::format_value(at[order[q]].first), core::format_value(at[order[q]].second)),
          fmt::format("the same point as disk {}: two disks at one point never separate",
                      std::min(order[q], order[q - 1])));
}

GenerateStart GenerateStart::from_scene(const core::Scene& scene) {
  check_scene(scene);  // before placement: the memory estimate, the box, dt and tol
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
  if (!from.empty()) check_start(s.packing, from);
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
  // docs/engine.md (Protocol 3): states are stored until <xi_n> exceeds the target, so the last grid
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

  check_scene(scene);
  check_start(start.packing,
              start.resumed ? writer.path() : (scene.start.from.empty() ? scene.source : scene.start.from),
              options.simulation);
  Simulation current(start.packing, scene.contact, options.simulation);
  check_dt(scene, current.min_mass(), current.max_radius());
  const double phi_cap = max_packing_fraction(scene, std::sqrt(current.min_mass()));
  const double box_min = min_box_side(current.max_radius(), options.simulation);
  int stuck = 0;                     // relaxations in a row that hit max_relax_steps
  std::int64_t since_stored = 0;     // relaxations since the last stored state
  // A failure ends the run (exit 3); the stored states stay as they are.
  auto fail = [&](const char* termination, const std::string& why) {
    rep.termination = termination;
    rep.failure = fmt::format("{}; the {} stored states are intact", why, writer.n_states());
  };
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
    // The protocol's own state must be what generate writes: a NaN or fractional grid index
    // cast to an integer is undefined (a run resumed from one stored 380 states of 25).
    auto bad = [&](const char* key, double v, const char* rule) {
      throw core::InputError(writer.path(), 0, key, core::format_value(v), rule);
    };
    const double gi = get(kGridIndex), sl = get(kSlope), co = get(kCoarseStep), rx = get(kRelaxations);
    if (!(gi >= 0.0 && gi <= static_cast<double>(last_k) + 1.0 && gi == std::floor(gi)))
      bad(kGridIndex, gi, fmt::format("must be an integer in [0, {}] for this scene", last_k).c_str());
    if (std::isinf(sl)) bad(kSlope, sl, "must be finite (or NaN: unknown)");
    if (!(co > 0.0 && co <= 1.0)) bad(kCoarseStep, co, "must be in (0, 1]");
    if (!(rx >= 0.0 && rx < 9e15 && rx == std::floor(rx))) bad(kRelaxations, rx, "must be an integer >= 0");
    k_next = static_cast<std::int64_t>(gi) + 1;
    slope = sl;
    coarse = co;
    relaxations_total = static_cast<std::int64_t>(rx);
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
    } else if (r.termination == "blown_up") {
      fail("blown_up", fmt::format("the relaxation of the start blew up after {} MD steps (non-finite or runaway "
                                   "forces or kinetic energy) at dt = {:.4g}: check {}",
                                   r.steps, ro.dt, likely_key(scene, current)));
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
    const double phi_t = phi_c + dphi;
    // Guards (docs/engine.md, Limits): every way this loop could run away ends it.
    if (!(phi_t <= phi_cap)) {
      fail("phi_cap", fmt::format("the next compression step would reach packing fraction {:.4g}, above {:.4g} where no "
                                  "state with <xi_n> <= protocol.target_mean_overlap = {:.3g} can be: the packing "
                                  "does not jam (check contact.kn, protocol.dt and the start)",
                                  phi_t, phi_cap, pr.target_mean_overlap));
      break;
    }
    const double shrink = std::sqrt(phi_c / phi_t);
    if (std::min(current.box().lx, current.box().ly) * shrink < box_min) {
      fail("box_too_small", fmt::format("the next compression step (packing fraction {:.4g}) would make the box "
                                        "{:.4g} x {:.4g}, narrower than {:.4g} = 2 (2 r_max + skin) that the "
                                        "nearest-image rule needs: use more particles (system.n_particles) or an "
                                        "aspect ratio nearer 1",
                                        phi_t, current.box().lx * shrink, current.box().ly * shrink, box_min));
      break;
    }
    if (stuck >= kMaxStuckRelaxations || since_stored >= kMaxRelaxationsPerState) {
      fail("no_progress",
           stuck >= kMaxStuckRelaxations
               ? fmt::format("{} relaxations in a row hit protocol.max_relax_steps = {} without reaching "
                             "protocol.tol = {:.3g}: raise max_relax_steps or tol, or lower {} (dt = {:.4g})",
                             stuck, pr.max_relax_steps, pr.tol, likely_key(scene, current), ro.dt)
               : fmt::format("{} relaxations without a stored state (packing fraction {:.6g}, <xi_n> {:.3e})",
                             since_stored, phi_c, xi_c));
      break;
    }
    Simulation trial = current;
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
    ++since_stored;
    stuck = r.termination == "max_steps" ? stuck + 1 : 0;
    if (r.termination == "interrupted") {
      rep.termination = "interrupted";
      break;
    }
    // Never store, accept or step from a garbage state.
    if (r.termination == "blown_up" || !std::isfinite(r.mean_overlap) || !std::isfinite(r.mean_fn)) {
      fail("blown_up", fmt::format("the relaxation at packing fraction {:.6g} blew up after {} MD steps (non-finite or "
                                   "runaway forces or kinetic energy) at dt = {:.4g}: check {}",
                                   phi_t, r.steps, ro.dt, likely_key(scene, trial)));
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
    if ((xi >= target / window || tiny_step || accept_first) && !std::isfinite(r.max_force_residual)) {
      // A state to store must have a residual: never a "converged" state with residual inf/NaN.
      fail("blown_up", fmt::format("the relaxed state at packing fraction {:.6g} has no finite residual (<fn> = {:.3g}, "
                                   "{} contacts): check {}",
                                   phi_t, r.mean_fn, r.n_contacts, likely_key(scene, trial)));
      break;
    }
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
      since_stored = 0;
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
