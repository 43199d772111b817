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
#include "jamkit/core/timer.hpp"
#include "jamkit/engine/placement.hpp"
#include "jamkit/engine/threads.hpp"

namespace jamkit::engine {

namespace {

using core::Clock;
using core::seconds_since;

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
  if (!from.empty()) {
    check_start(s.packing, from);
    // protocol.dt against the disks of the file, before any output exists (generate checks it
    // again): a refused dt must not leave an empty run behind.
    double r_min = s.packing.radius.front(), r_max = r_min;
    for (double r : s.packing.radius) r_min = std::min(r_min, r), r_max = std::max(r_max, r);
    check_dt(scene, r_min * r_min, r_max);
  }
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

namespace {

// The compression protocol of one generate() call (docs/engine.md, Protocol): the protocol's
// state between compression steps, and one method per phase of a step.
class Compression {
 public:
  Compression(const core::Scene& scene, core::RunWriter& writer, GenerateStart start, const GenerateOptions& options);
  GenerateReport run();

 private:
  double grid(std::int64_t k) const {
    return pr_.first_mean_overlap * std::pow(10.0, static_cast<double>(k) / pr_.states_per_decade);
  }
  bool interrupted() const { return options_.stop && options_.stop->load(); }
  // A failure ends the run (exit 3); the stored states stay as they are.
  void fail(core::Termination termination, const std::string& why) {
    rep_.termination = termination;
    rep_.failure = fmt::format("{}; the {} stored states are intact", why, writer_.n_states());
  }
  void progress(double phi, double xi, std::int64_t steps_now) const;
  void count(const RelaxReport& r);
  void set_relax_options();
  // Continue from the last stored state; true when that run is already complete.
  bool resume(const core::StateInfo& in);
  void relax_start();
  // Every way the loop could run away ends it: false (and the failure set) when one does.
  bool guards(double phi_t);
  // One compression step: false when the run ends.
  bool step();
  // Store the relaxed trial; false when the target is reached.
  bool store(const Simulation& trial, const RelaxReport& r);
  GenerateReport finish();

  const core::Scene& scene_;
  const core::ProtocolParams& pr_;
  core::RunWriter& writer_;
  const GenerateOptions& options_;
  GenerateStart start_;
  Clock::time_point t0_ = Clock::now();
  GenerateReport rep_;
  double write_s0_ = 0.0;
  PairKernelChoices kernels0_ = pair_kernel_choices();  // the force loops chosen before this run
  // Grid of stored <xi_n>: first * 10^(k / spd); a state is stored when it lands within a
  // quarter of the grid spacing (in log) of the next grid value.
  double window_ = 1.0;
  std::int64_t last_k_ = 0;
  Simulation current_;
  double phi_cap_ = 0.0, box_min_ = 0.0;
  int stuck_ = 0;                  // relaxations in a row that hit max_relax_steps
  std::int64_t since_stored_ = 0;  // relaxations since the last stored state
  RelaxOptions ro_;
  // Protocol state: the current relaxed configuration and what the next step depends on.
  std::int64_t k_next_ = 0;
  double slope_ = core::kNaN;
  double coarse_ = 0.0;
  std::int64_t total_steps_ = 0, relaxations_total_ = 0;
  double wall_before_ = 0.0;
  bool jammed_ = false;
  double xi_c_ = 0.0;
  double phi_c_ = 0.0;
  // The search below jamming: up to and including the first stored state.
  std::int64_t search_relaxations_ = 0, search_steps_ = 0;
  double search_wall_ = 0.0;
  bool searching_ = false;
};

// The start's Simulation, once the scene and the start configuration pass their checks.
Simulation checked_simulation(const core::Scene& scene, const core::RunWriter& writer, const GenerateStart& start,
                              const GenerateOptions& options) {
  check_scene(scene);
  check_start(start.packing,
              start.resumed ? writer.path() : (scene.start.from.empty() ? scene.source : scene.start.from),
              options.simulation);
  return Simulation(start.packing, scene.contact, options.simulation);
}

Compression::Compression(const core::Scene& scene, core::RunWriter& writer, GenerateStart start,
                         const GenerateOptions& options)
    : scene_(scene),
      pr_(scene.protocol),
      writer_(writer),
      options_(options),
      start_(std::move(start)),
      current_(checked_simulation(scene, writer, start_, options)) {
  rep_.states_stored = 0, rep_.relaxations = 0, rep_.rejected_steps = 0, rep_.md_steps = 0;
  rep_.max_steps_states = 0, rep_.max_residual = 0.0, rep_.relax_s = 0.0;
  rep_.rebuilds = 0, rep_.rebuild_s = 0.0;
  rep_.tol_given = pr_.tol;
  rep_.relaxer = core::to_string(pr_.relaxer);
  rep_.threads_given = options_.threads_given;
  write_s0_ = writer_.write_seconds();
  window_ = std::pow(10.0, 0.25 / pr_.states_per_decade);
  last_k_ = expected_states(scene_) - 1;
  check_dt(scene_, current_.min_mass(), current_.max_radius());
  phi_cap_ = max_packing_fraction(scene_, std::sqrt(current_.min_mass()));
  box_min_ = min_box_side(current_.max_radius(), options_.simulation);
  set_relax_options();
  coarse_ = options_.coarse_phi_step;
  phi_c_ = current_.packing_fraction();
  searching_ = writer_.n_states() == 0;
}

void Compression::set_relax_options() {
  ro_.method = pr_.relaxer;
  ro_.tol = pr_.tol;
  ro_.dt = automatic_dt(scene_, current_.min_mass(), current_.max_radius());
  ro_.stiffness_overlap = automatic_dt_overlap(scene_);
  ro_.max_steps = pr_.max_relax_steps;
  ro_.unjammed_overlap = 1e-3 * pr_.first_mean_overlap;
  // Earlier: overlaps a decade below the first stored state with fewer contacts than a rigid
  // packing (z_iso = 3 frictional, 4 frictionless) with up to 20% rattlers could carry.
  ro_.unjammed_mean_overlap = 1e-1 * pr_.first_mean_overlap;
  ro_.unjammed_coordination = 0.8 * (scene_.contact.friction > 0.0 ? 3.0 : 4.0);
  ro_.stop = options_.stop;
  rep_.dt = ro_.dt;
  rep_.tol_used = ro_.tol;
}

// Progress: the trial being relaxed (phi, its <xi_n> now, the MD steps it took so far).
void Compression::progress(double phi, double xi, std::int64_t steps_now) const {
  if (!options_.on_progress) return;
  ProtocolProgress pg;
  pg.states = static_cast<std::int64_t>(writer_.n_states());
  pg.searching = writer_.n_states() == 0;
  pg.compression_step = relaxations_total_ + (steps_now >= 0 ? 1 : 0);
  pg.phi = phi;
  pg.mean_overlap = xi;
  pg.relaxations = relaxations_total_;
  pg.md_steps = total_steps_ + std::max<std::int64_t>(steps_now, 0);
  pg.wall_s = wall_before_ + seconds_since(t0_);
  options_.on_progress(pg);
}

void Compression::count(const RelaxReport& r) {
  ++relaxations_total_;
  ++rep_.relaxations;
  rep_.md_steps += r.steps;
  total_steps_ += r.steps;
  rep_.relax_s += r.wall_s;
  rep_.rebuilds += r.rebuilds;
  rep_.rebuild_s += r.rebuild_s;
}

bool Compression::resume(const core::StateInfo& in) {
  auto get = [&](const char* key) {
    auto it = in.extra.find(key);
    if (it == in.extra.end())
      throw core::InputError(writer_.path(), 0, key, "", "missing: the run was not written by jamkit generate");
    return it->second;
  };
  // The protocol's own state must be what generate writes: a NaN or fractional grid index
  // cast to an integer is undefined (a run resumed from one stored 380 states of 25).
  auto bad = [&](const char* key, double v, const char* rule) {
    throw core::InputError(writer_.path(), 0, key, core::format_value(v), rule);
  };
  const double gi = get(kGridIndex), sl = get(kSlope), co = get(kCoarseStep), rx = get(kRelaxations);
  if (!(gi >= 0.0 && gi <= static_cast<double>(last_k_) + 1.0 && gi == std::floor(gi)))
    bad(kGridIndex, gi, fmt::format("must be an integer in [0, {}] for this scene", last_k_).c_str());
  if (std::isinf(sl)) bad(kSlope, sl, "must be finite (or NaN: unknown)");
  if (!(co > 0.0 && co <= 1.0)) bad(kCoarseStep, co, "must be in (0, 1]");
  if (!(rx >= 0.0 && rx < 9e15 && rx == std::floor(rx))) bad(kRelaxations, rx, "must be an integer >= 0");
  k_next_ = static_cast<std::int64_t>(gi) + 1;
  slope_ = sl;
  coarse_ = co;
  relaxations_total_ = static_cast<std::int64_t>(rx);
  total_steps_ = in.total_steps;
  wall_before_ = in.total_wall_s;
  jammed_ = true;
  xi_c_ = in.mean_overlap;
  searching_ = false;
  // Runs written before the search's cost was recorded: unknown (NaN / -1).
  auto opt = [&](const char* key) {
    auto it = in.extra.find(key);
    return it == in.extra.end() ? core::kNaN : it->second;
  };
  search_wall_ = opt(kSearchWall);
  search_steps_ = std::isfinite(opt(kSearchSteps)) ? static_cast<std::int64_t>(opt(kSearchSteps)) : -1;
  search_relaxations_ =
      std::isfinite(opt(kSearchRelaxations)) ? static_cast<std::int64_t>(opt(kSearchRelaxations)) : -1;
  return k_next_ > last_k_ || in.mean_overlap > pr_.target_mean_overlap;
}

// Relax the start (a no-op for random placement) and classify it.
void Compression::relax_start() {
  RelaxReport r = relax(current_, ro_);
  count(r);
  ++search_relaxations_, search_steps_ += r.steps;
  if (r.termination == core::Termination::interrupted) {
    rep_.termination = core::Termination::interrupted;
  } else if (r.termination == core::Termination::blown_up) {
    fail(core::Termination::blown_up,
         fmt::format("the relaxation of the start blew up after {} MD steps (non-finite or runaway "
                     "forces or kinetic energy) at dt = {:.4g}: check {}",
                     r.steps, ro_.dt, likely_key(scene_, current_)));
  } else if (r.termination != core::Termination::unjammed) {
    jammed_ = true;
    xi_c_ = r.mean_overlap;
    while (k_next_ < last_k_ && grid(k_next_) * window_ < xi_c_) ++k_next_;
  }
  phi_c_ = current_.packing_fraction();
}

bool Compression::guards(double phi_t) {
  if (!(phi_t <= phi_cap_)) {
    fail(core::Termination::phi_cap,
         fmt::format("the next compression step would reach packing fraction {:.4g}, above {:.4g} where no "
                     "state with <xi_n> <= protocol.target_mean_overlap = {:.3g} can be: the packing "
                     "does not jam (check contact.kn, protocol.dt and the start)",
                     phi_t, phi_cap_, pr_.target_mean_overlap));
    return false;
  }
  const double shrink = std::sqrt(phi_c_ / phi_t);
  if (std::min(current_.box().lx, current_.box().ly) * shrink < box_min_) {
    fail(core::Termination::box_too_small,
         fmt::format("the next compression step (packing fraction {:.4g}) would make the box "
                     "{:.4g} x {:.4g}, narrower than {:.4g} = 2 (2 r_max + skin) that the "
                     "nearest-image rule needs: use more particles (system.n_particles) or an "
                     "aspect ratio nearer 1",
                     phi_t, current_.box().lx * shrink, current_.box().ly * shrink, box_min_));
    return false;
  }
  if (stuck_ >= kMaxStuckRelaxations || since_stored_ >= kMaxRelaxationsPerState) {
    fail(core::Termination::no_progress,
         stuck_ >= kMaxStuckRelaxations
             ? fmt::format("{} relaxations in a row hit protocol.max_relax_steps = {} without reaching "
                           "protocol.tol = {:.3g}: raise max_relax_steps or tol, or lower {} (dt = {:.4g})",
                           stuck_, pr_.max_relax_steps, pr_.tol, likely_key(scene_, current_), ro_.dt)
             : fmt::format("{} relaxations without a stored state (packing fraction {:.6g}, <xi_n> {:.3e})",
                           since_stored_, phi_c_, xi_c_));
    return false;
  }
  return true;
}

bool Compression::step() {
  if (interrupted()) {
    rep_.termination = core::Termination::interrupted;
    return false;
  }
  if (static_cast<long>(writer_.n_states()) >= pr_.max_states) {
    rep_.termination = core::Termination::max_states;
    return false;
  }
  const double target = grid(k_next_);
  const bool first_state = writer_.n_states() == 0;
  const double cap = first_state ? pr_.first_state_max_overlap : 0.0;
  const double upper = std::max(target * window_, cap);  // the highest <xi_n> stored
  double dphi = coarse_;
  if (jammed_) {
    const double c = slope_ > 0.0 ? slope_ : 0.5;  // <xi_n> ~ 0.5 (phi - phi_J) for disks near r = 1
    dphi = std::max((target - xi_c_) / c, 1e-14 * phi_c_);
  }
  const double phi_t = phi_c_ + dphi;
  if (!guards(phi_t)) return false;
  Simulation trial = current_;
  trial.compress_to(phi_t);
  const bool tiny_step = dphi <= 1e-12 * phi_c_;
  // A trial clearly past the target window (1.5x its upper edge, judged at a coarse residual)
  // is rejected without relaxing it to tol: near jamming that relaxation can take 10^5 steps
  // only to be thrown away. A tiny step is always relaxed fully: it is stored in any case.
  // The first state may be accepted anywhere up to first_state_max_overlap (if set): such a
  // trial must be relaxed fully.
  RelaxOptions rt = ro_;
  if (!tiny_step) rt.overshoot_overlap = 1.5 * upper;
  if (options_.on_progress)
    rt.on_tick = [&](std::int64_t steps_now, const ContactSums& cs) { progress(phi_t, cs.mean_overlap(), steps_now); };
  RelaxReport r = relax(trial, rt);
  count(r);
  if (searching_) ++search_relaxations_, search_steps_ += r.steps;
  ++since_stored_;
  stuck_ = r.termination == core::Termination::max_steps ? stuck_ + 1 : 0;
  if (r.termination == core::Termination::interrupted) {
    rep_.termination = core::Termination::interrupted;
    return false;
  }
  // Never store, accept or step from a garbage state.
  if (r.termination == core::Termination::blown_up || !std::isfinite(r.mean_overlap) || !std::isfinite(r.mean_fn)) {
    fail(core::Termination::blown_up,
         fmt::format("the relaxation at packing fraction {:.6g} blew up after {} MD steps (non-finite or "
                     "runaway forces or kinetic energy) at dt = {:.4g}: check {}",
                     phi_t, r.steps, ro_.dt, likely_key(scene_, trial)));
    return false;
  }
  auto log = [&](const char* what) {
    if (options_.on_relaxation) options_.on_relaxation(phi_t, r, what);
    progress(phi_t, r.mean_overlap, -1);
  };
  if (r.termination == core::Termination::unjammed) {
    log("unjammed");
    // Friction makes phi_J path dependent: a packing can unjam again under compression. Let
    // the step grow back geometrically so the search does not crawl after a small step.
    coarse_ = std::min(1.25 * coarse_, options_.coarse_phi_step);
    current_ = std::move(trial);
    phi_c_ = phi_t;
    jammed_ = false;
    slope_ = core::kNaN;
    return true;
  }
  const double xi = r.mean_overlap;
  const bool accept_first =
      cap > 0.0 && r.termination == core::Termination::converged && xi >= target / window_ && xi <= cap;
  if (accept_first)  // stored as it is; the grid continues above it
    while (k_next_ < last_k_ && grid(k_next_ + 1) <= xi * window_) ++k_next_;
  if ((r.termination == core::Termination::overshoot || xi > target * window_) && !tiny_step && !accept_first) {
    // Overshoot: undo the step and take a smaller one.
    ++rep_.rejected_steps;
    log("rejected");
    if (jammed_) {
      slope_ = (xi - xi_c_) / dphi;
    } else {
      // phi_J lies in (phi_c, phi_t); with <xi_n> ~ c (phi - phi_J) the step that reaches
      // the target is about dphi - (xi - target) / c. Trust it only within [1/16, 1/2] of
      // the failed step.
      const double c = slope_ > 0.0 ? slope_ : 1.0;
      coarse_ = std::clamp(dphi - (xi - target) / c, dphi / 16.0, dphi / 2.0);
    }
    return true;
  }
  const double new_slope = jammed_ ? (xi - xi_c_) / dphi : xi / dphi;
  if (new_slope > 0.0) slope_ = new_slope;
  const bool to_store = xi >= target / window_ || tiny_step || accept_first;
  if (to_store && !std::isfinite(r.max_force_residual)) {
    // A state to store must have a residual: never a "converged" state with residual inf/NaN.
    fail(core::Termination::blown_up,
         fmt::format("the relaxed state at packing fraction {:.6g} has no finite residual (<fn> = {:.3g}, "
                     "{} contacts): check {}",
                     phi_t, r.mean_fn, r.n_contacts, likely_key(scene_, trial)));
    return false;
  }
  if (to_store) {
    log("stored");
    return store(trial, r);
  }
  log("accepted");
  current_ = std::move(trial);
  phi_c_ = phi_t;
  xi_c_ = xi;
  jammed_ = true;
  return true;
}

bool Compression::store(const Simulation& trial, const RelaxReport& r) {
  const double xi = r.mean_overlap;
  core::Packing p = trial.to_packing();
  if (searching_) {
    searching_ = false;
    search_wall_ = wall_before_ + seconds_since(t0_);
  }
  core::StateInfo info;
  info.mean_overlap = xi;
  info.packing_fraction = trial.packing_fraction();
  info.max_residual = r.max_force_residual;
  info.max_torque_residual = r.max_torque_residual;
  info.tol = pr_.tol;
  info.mean_fn = r.mean_fn;
  info.steps = r.steps;
  info.total_steps = total_steps_;
  info.wall_s = r.wall_s;
  info.total_wall_s = wall_before_ + seconds_since(t0_);
  info.termination = core::to_string(r.termination);
  info.extra[kGridIndex] = static_cast<double>(k_next_);
  info.extra[kSlope] = slope_;
  info.extra[kCoarseStep] = coarse_;
  info.extra[kRelaxations] = static_cast<double>(relaxations_total_);
  info.extra[kSearchRelaxations] = static_cast<double>(search_relaxations_);
  info.extra[kSearchSteps] = static_cast<double>(search_steps_);
  info.extra[kSearchWall] = search_wall_;
  info.extra["rebuilds"] = static_cast<double>(r.rebuilds);
  info.extra["dt"] = ro_.dt;
  writer_.append_state(p, info);
  ++rep_.states_stored;
  since_stored_ = 0;
  if (r.termination == core::Termination::max_steps) ++rep_.max_steps_states;
  double res = r.max_force_residual;
  if (std::isfinite(r.max_torque_residual)) res = std::max(res, r.max_torque_residual);
  rep_.max_residual = std::max(rep_.max_residual, res);
  rep_.final_mean_overlap = xi;
  if (options_.on_state) options_.on_state(writer_.n_states() - 1, p, info);
  // Continue from the stored state itself, exactly as a resumed run does.
  current_ = Simulation(p, scene_.contact, options_.simulation);
  phi_c_ = current_.packing_fraction();
  xi_c_ = xi;
  jammed_ = true;
  if (k_next_ >= last_k_ || xi > pr_.target_mean_overlap) {
    rep_.termination = core::Termination::target_reached;
    return false;
  }
  ++k_next_;
  return true;
}

GenerateReport Compression::finish() {
  rep_.threads_max = max_threads();
  rep_.threads_used = describe_team_steps();
  rep_.pair_kernel = describe_pair_kernels(kernels0_);
  rep_.states_total = static_cast<std::int64_t>(writer_.n_states());
  rep_.wall_s = seconds_since(t0_);
  rep_.write_s = writer_.write_seconds() - write_s0_;
  const double wall_total = wall_before_ + rep_.wall_s;
  if (searching_) search_wall_ = wall_total;  // no state stored yet: everything so far was the search
  rep_.search_relaxations = search_relaxations_;
  rep_.search_md_steps = search_steps_;
  rep_.search_s = search_wall_;
  rep_.above_relaxations = search_relaxations_ >= 0 ? relaxations_total_ - search_relaxations_ : -1;
  rep_.above_md_steps = search_steps_ >= 0 ? total_steps_ - search_steps_ : -1;
  rep_.above_s = wall_total - search_wall_;
  return rep_;
}

GenerateReport Compression::run() {
  if (start_.resumed) {
    if (resume(*start_.resumed)) {  // the run was complete: nothing to do
      rep_.termination = core::Termination::target_reached;
      rep_.final_mean_overlap = start_.resumed->mean_overlap;
      return finish();
    }
  } else {
    relax_start();
  }
  while (rep_.termination == core::Termination::not_run && step()) {
  }
  return finish();
}

}  // namespace

std::string GenerateReport::brief() const {
  return fmt::format("{} states ({} new) to <xi_n> = {:.3e}, {} MD steps, {:.1f} s, max residual {:.2e} (tol {:.0e})",
                     states_total, states_stored, final_mean_overlap, md_steps, wall_s, max_residual, tol_used);
}

std::string GenerateReport::full() const {
  const double whole = search_s + above_s;
  const double other = wall_s - relax_s - write_s;
  std::string s = fmt::format("termination: {}{}\n", core::to_string(termination), failure.empty() ? "" : " (" + failure + ")");
  s += fmt::format("states: {} stored now, {} in the run; final <xi_n> {:.4e}; max residual {:.2e}; {} stored at the "
                   "step cap\n",
                   states_stored, states_total, final_mean_overlap, max_residual, max_steps_states);
  s += fmt::format("asked / used: tol {:.3g} / {:.3g}; relaxer {}; base dt {:.4g}; threads {} / up to {} ({}); force loop {}\n",
                   tol_given, tol_used, relaxer, dt, threads_given < 0 ? std::string("not given") : threads_given == 0 ? std::string("0 (automatic)") : std::to_string(threads_given),
                   threads_max, threads_used, pair_kernel.empty() ? std::string("-") : pair_kernel);
  s += fmt::format("relaxations {} (rejected steps {}), MD steps {}, neighbour-list rebuilds {}\n", relaxations,
                   rejected_steps, md_steps, rebuilds);
  s += fmt::format("below jamming (to the first stored state): {} relaxations, {} MD steps, {:.1f} s ({:.0f}% of the run); "
                   "above: {} relaxations, {} MD steps, {:.1f} s\n",
                   search_relaxations, search_md_steps, search_s, whole > 0.0 ? 100.0 * search_s / whole : 0.0,
                   above_relaxations, above_md_steps, above_s);
  s += fmt::format("seconds: {:.2f} wall = relaxation {:.2f} (neighbour lists {:.2f}) + writing states {:.2f} + other {:.2f}\n",
                   wall_s, relax_s, rebuild_s, write_s, other);
  return s;
}

GenerateReport generate(const core::Scene& scene, core::RunWriter& writer, GenerateStart start,
                        const GenerateOptions& options) {
  return Compression(scene, writer, std::move(start), options).run();
}

}  // namespace jamkit::engine
