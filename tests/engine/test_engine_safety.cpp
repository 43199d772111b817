// The engine never corrupts memory and never runs away (docs/engine.md: Timestep, Blow-up
// detection, Limits): velocity Verlet's stability limit for the damped oscillator against the
// engine's own integrator, the automatic timestep under it, a user's dt refused above it,
// blow-ups stopped, index guards on garbage positions, scale limits on kn, radii, tol and the
// box, the protocol's guards, degenerate starts and resumes refused, and a property test over
// (kn, damping, dt, friction) with a bounded step budget.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "engine_test_util.hpp"
#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/relax.hpp"
#include "jamkit/engine/simulation.hpp"

using namespace jamkit;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A relaxed jammed packing of n disks (frictionless, linear), radii in [rmin, rmax].
core::Packing jammed(int n, double phi, std::uint64_t seed, double rmin, double rmax) {
  engine::Simulation s(test::overlapping_packing(n, phi, seed, rmin, rmax),
                       test::contact(core::ContactLaw::linear, 0.0, 0.5, 0.0));
  engine::RelaxOptions o;
  o.dt = 0.1;
  o.tol = 1e-10;
  o.max_steps = 400000;
  REQUIRE(engine::relax(s, o).termination == core::Termination::converged);
  return s.to_packing();
}

// Largest eigenvalue of M^-1 A for A = sum over contacts of w_c n n^T (x) (e_i - e_j)(e_i - e_j)^T
// (the normal stiffness matrix for w = kn, the dashpot matrix for w = m_eff gamma), by power
// iteration.
double largest_mode(const core::Packing& p, bool dashpot, std::vector<double>* mode = nullptr) {
  const std::size_t n = p.size();
  std::vector<double> x(2 * n), y(2 * n);
  for (std::size_t k = 0; k < 2 * n; ++k) x[k] = std::sin(1.0 + 7.3 * static_cast<double>(k));
  double lambda = 0.0;
  for (int it = 0; it < 4000; ++it) {
    std::fill(y.begin(), y.end(), 0.0);
    for (const auto& c : p.contacts) {
      const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
      const double d = std::hypot(c.branch_x, c.branch_y);
      const double nx = c.branch_x / d, ny = c.branch_y / d;
      const double mi = p.mass(i), mj = p.mass(j);
      const double w = dashpot ? mi * mj / (mi + mj) : 1.0;
      const double s = w * (nx * (x[2 * i] - x[2 * j]) + ny * (x[2 * i + 1] - x[2 * j + 1]));
      y[2 * i] += s * nx, y[2 * i + 1] += s * ny;
      y[2 * j] -= s * nx, y[2 * j + 1] -= s * ny;
    }
    double norm = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      y[2 * k] /= p.mass(k), y[2 * k + 1] /= p.mass(k);
    }
    for (double v : y) norm += v * v;
    norm = std::sqrt(norm);
    double xn = 0.0;
    for (double v : x) xn += v * v;
    lambda = norm / std::sqrt(xn);
    for (std::size_t k = 0; k < 2 * n; ++k) x[k] = y[k] / norm;
  }
  if (mode) *mode = x;
  return lambda;
}

double kinetic(const engine::Simulation& s) {
  double e = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) e += (s.vx[k] * s.vx[k] + s.vy[k] * s.vy[k]) / s.inv_mass[k];
  return e;
}

std::string jamkit_cmd(const std::string& args) {
  // A bounded wall clock only so that a regression fails instead of hanging the suite.
  return "timeout 120 " + std::string(JAMKIT_BINARY) + " " + args;
}

// A small scene: n disks, two stored states near 1e-4 (fast), extra keys per table.
std::string small_scene(int n, const std::string& contact, const std::string& protocol,
                        const std::string& system = "") {
  return fmt::format(R"([system]
n_particles = {}
seed = 3
{}
[contact]
{}
[protocol]
first_mean_overlap = 1e-4
target_mean_overlap = 1e-3
states_per_decade = 2
{}
)",
                     n, system, contact, protocol);
}

}  // namespace

TEST_CASE("run_md stops at a blow-up and says so instead of integrating NaN", "[engine][hard-case][unit]") {
  const core::Packing p = jammed(64, 0.87, 11, 1.0, 1.0);
  const core::ContactParams c = test::contact(core::ContactLaw::linear, 0.0, 0.0, 0.0);
  SECTION("a healthy run completes every step") {
    engine::Simulation s(p, c);
    const engine::MdReport r = engine::run_md(s, 0.05, 300);
    CHECK(r.termination == core::Termination::completed);
    CHECK(r.steps == 300);
  }
  SECTION("a non-finite velocity is caught before the first step") {
    engine::Simulation s(p, c);
    s.vx[7] = kNaN;
    const engine::MdReport r = engine::run_md(s, 0.05, 300);
    CHECK(r.termination == core::Termination::blown_up);
    CHECK(r.steps == 0);
  }
  SECTION("a runaway disk (moving more than its radius per step) is caught, and so is one that turns up later") {
    engine::Simulation s(p, c);
    REQUIRE(engine::run_md(s, 0.05, 100).termination == core::Termination::completed);
    s.vy[5] = 25.0;  // |v| dt = 1.25 > r = 1: finite, but it would pass through its neighbours
    const engine::MdReport r = engine::run_md(s, 0.05, 1000);
    CHECK(r.termination == core::Termination::blown_up);
    CHECK(r.steps == 0);
    s.vy[5] = 15.0;  // |v| dt = 0.75 < r: runs
    CHECK(engine::run_md(s, 0.05, 10).termination == core::Termination::completed);
  }
}

TEST_CASE("velocity Verlet with contact damping: stable 3% under the damped oscillator's limit, divergent 10% above",
          "[engine][hard-case][known-answer]") {
  // Equal disks, frictionless, linear: stiffness K = kn L and dashpot C = (m/2) gamma L share
  // the contact Laplacian L, so a mode of M^-1 K with eigenvalue W^2 has damping rate
  // gamma W^2 m / (2 kn) and the step is stable iff W^2 dt^2 + 2 Gamma dt < 4 for the fastest.
  const core::Packing p = jammed(64, 0.87, 11, 1.0, 1.0);
  std::vector<double> mode;
  const double w2 = largest_mode(p, false, &mode);  // kn = 1, m = 1
  INFO("fastest mode W^2 = " << w2 << " (a single pair: 2)");
  REQUIRE(w2 > 2.0);
  for (double gamma : {0.0, 5.0, 20.0}) {
    const double g = 0.5 * gamma * w2;
    const double limit = engine::verlet_limit(w2, g);
    CHECK(w2 * limit * limit + 2.0 * g * limit == Approx(4.0));
    for (double f : {0.97, 1.1}) {
      core::Packing q = p;
      // The fastest mode, excited (plus a little of every other).
      test::random_velocities(q, 1e-10, 5);
      for (std::size_t k = 0; k < q.size(); ++k) q.vx[k] += 1e-8 * mode[2 * k], q.vy[k] += 1e-8 * mode[2 * k + 1];
      engine::Simulation s(q, test::contact(core::ContactLaw::linear, 0.0, gamma, 0.0));
      // 1500 steps in one run (an unstable mode grows until the dashpot's clamp at fn >= 0
      // saturates it; a restart of run_md evaluates the dashpot once with the full-step velocity,
      // which damps the step-to-step oscillation of the mode at the limit).
      const double e0 = kinetic(s);
      engine::run_md(s, f * limit, 1500);
      const double ratio = kinetic(s) / e0;
      INFO("gamma " << gamma << ", dt = " << f << " x limit " << limit << ": kinetic energy x " << ratio);
      if (f < 1.0)
        CHECK(ratio < 10.0);
      else
        CHECK(!(ratio < 1e6));
    }
  }
}

TEST_CASE("the fastest modes of jammed packings against one pair's: within the automatic timestep's factors",
          "[engine][hard-case][known-answer]") {
  // The packing factor of the automatic dt (kNormalModeFactor): the largest eigenvalue of
  // M^-1 K (and of M^-1 C) relative to that of the lightest pair, 2 kn / m_min (2 gamma).
  for (const auto& [rmin, rmax] : {std::pair{0.8, 1.2}, std::pair{1.0, 1.0}}) {
    const core::Packing p = jammed(300, 0.9, 7, rmin, rmax);
    const double m_min = rmin * rmin;
    const double stiff = largest_mode(p, false) / (2.0 / m_min);
    const double damp = largest_mode(p, true) / 1.0;  // a pair of lightest disks: 1 (per unit gamma)
    INFO("radii [" << rmin << ", " << rmax << "]: stiffness factor " << stiff << ", dashpot factor " << damp);
    CHECK(stiff > 1.0);
    CHECK(stiff <= engine::kNormalModeFactor);
    CHECK(damp <= engine::kNormalModeFactor);
  }
}

TEST_CASE("automatic dt: FIRE's largest step under the stability limit for any damping and stiffness", "[engine][hard-case][unit]") {
  for (const auto law : {core::ContactLaw::linear, core::ContactLaw::hertz})
    for (double mu : {0.0, 0.5})
      for (double kn : {0.01, 1.0, 1e6})
        for (double gn : {0.0, 0.5, 5.0, 10.0, 20.0, 1e6}) {
          core::Scene s;
          s.contact = test::contact(law, mu, gn, 0.5 * gn);
          s.contact.kn = kn;
          s.protocol.target_mean_overlap = 1e-2;
          const double m_min = 0.64, r_max = 1.2;
          const double dt = engine::automatic_dt(s, m_min, r_max);
          const double xi = law == core::ContactLaw::hertz ? engine::automatic_dt_overlap(s) : 0.0;
          const engine::ContactModes m = engine::contact_modes(s.contact, m_min, r_max, xi, 0.0);
          const double fire = engine::RelaxOptions{}.fire_dt_max * dt;
          INFO(core::to_string(law) << " mu " << mu << " kn " << kn << " gamma_n " << gn << ": dt " << dt);
          CHECK(fire < m.limit());  // the pair
          CHECK(fire <= m.limit(engine::kNormalModeFactor, engine::kTangentialModeFactor) * (1.0 + 1e-12));
        }
  // The bundled scenes' damping (0.5, 0.25) leaves the stiffness rule in charge: same dt, bit for bit.
  core::Scene d;
  CHECK(engine::automatic_dt(d, 0.64, 1.2) == 0.2 / std::sqrt(1.0 / 0.64));
}

TEST_CASE("a user's protocol.dt above the stability limit is refused naming the key, the value and the limit",
          "[engine][cli]") {
  test::TempDir dir;
  for (const char* dt : {"3", "0.5", "0.25"}) {
    const std::string scene = dir.file("dt.toml"), out = dir.file("dt.h5");
    test::write_text(scene, small_scene(100, "", fmt::format("dt = {}", dt)));
    const test::CommandResult r = test::run_command(jamkit_cmd("generate " + scene + " -o " + out));
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(fmt::format("protocol.dt = {}: must be below 0.1712 (FIRE grows dt up to 2.5x)", dt)) != std::string::npos);
    CHECK(!std::filesystem::exists(out));
  }
  // Just under the bound is taken. (dt = 0.25, under the pair's bound 0.311 but over the
  // packing's, neither blew up nor converged in 10 s at N = 100.)
  const core::Scene ok = core::parse_scene(small_scene(100, "", "dt = 0.17"), "ok.toml");
  CHECK_NOTHROW(engine::check_scene(ok));
}

TEST_CASE("strong damping and soft contacts: the run completes (was heap corruption or a hang)", "[engine][cli]") {
  // data/scenes/default.toml with damping_normal = 5 crashed (exit 139 at N = 300; "double free
  // or corruption" here at N = 100): the automatic dt ignored damping, NaN positions reached
  // the neighbour-list build.
  test::TempDir dir;
  const std::string scene = dir.file("d5.toml"), out = dir.file("d5.h5");
  test::write_text(scene, small_scene(100, "damping_normal = 5", ""));
  const test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --threads 1"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(core::RunReader(out).n_states() == 3);
  // kn = 0.1 and damping_normal = 2 hung (FIRE's grown step beyond the limit): library runs.
  for (const char* c : {"kn = 0.1", "damping_normal = 2"}) {
    const core::Scene s = core::parse_scene(small_scene(100, c, ""), "soft.toml");
    core::RunWriter w = core::RunWriter::create(dir.file("soft.h5"), s.text, core::Provenance::current(3));
    const engine::GenerateReport g = engine::generate(s, w, engine::GenerateStart::from_scene(s), {});
    INFO(c << ": " << g.termination << " " << g.failure << ", " << g.md_steps << " MD steps");
    CHECK(g.termination == core::Termination::target_reached);
    CHECK(g.max_steps_states == 0);
    CHECK(g.max_residual <= 1e-8);
  }
}

TEST_CASE("a blow-up stops the relaxation at once with \"blown_up\"", "[engine][hard-case][unit]") {
  // dt far above the limit (no validation at this level): before, NaN positions went on into
  // the neighbour list.
  for (double dt : {3.0, 100.0}) {
    engine::Simulation s(test::overlapping_packing(200, 0.86, 4), test::contact(core::ContactLaw::linear, 0.5, 5.0, 2.5));
    engine::RelaxOptions o;
    o.dt = dt;
    o.max_steps = 100000;
    const engine::RelaxReport r = engine::relax(s, o);
    INFO("dt " << dt << ": " << r.termination << " after " << r.steps);
    CHECK(r.termination == core::Termination::blown_up);
    CHECK(r.steps < 1000);
  }
}

TEST_CASE("NaN and huge positions never index out of bounds in the neighbour list", "[engine][hard-case][unit]") {
  core::Packing p = test::overlapping_packing(400, 0.8, 9);
  p.x[3] = kNaN;
  p.y[7] = kNaN;
  p.x[11] = 1e300;
  p.y[12] = -1e300;
  p.x[13] = std::numeric_limits<double>::infinity();
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25));
  s.compute_forces(0.0);
  for (int k = 0; k < 3; ++k) s.rebuild();
  CHECK(s.size() == 400);
  CHECK(s.n_pairs() > 0);
  // A box of NaN or of 1e300 (far more cells than particles) builds without a cell array.
  core::Packing q = test::overlapping_packing(50, 0.5, 9);
  q.box.lx = q.box.ly = 1e300;
  engine::Simulation big(q, test::contact(core::ContactLaw::linear, 0.0, 0.5, 0.0));
  big.compute_forces(0.0);
  CHECK(big.memory_bytes() < 1000000);
  q.box.lx = kNaN;
  engine::Simulation nan_box(q, test::contact(core::ContactLaw::linear, 0.0, 0.5, 0.0));
  nan_box.compute_forces(0.0);
  CHECK(nan_box.size() == 50);
}

TEST_CASE("kn = 1e308 or 1e-308: never a converged state with a non-finite residual", "[engine][unit][cli]") {
  // Before: exit 0, "converged" states after 0 MD steps with max_residual inf.
  const core::Packing p = test::overlapping_packing(100, 0.86, 2);
  {
    core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
    c.kn = 1e308;
    engine::Simulation s(p, c);
    engine::RelaxOptions o;
    o.dt = 1e-155;
    const engine::RelaxReport r = engine::relax(s, o);
    CHECK(r.termination == core::Termination::blown_up);
  }
  {
    core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
    c.kn = 1e-308;
    engine::Simulation s(p, c);
    engine::RelaxOptions o;
    o.dt = 1e150;
    o.max_steps = 50;
    const engine::RelaxReport r = engine::relax(s, o);
    CHECK(r.termination != core::Termination::converged);
  }
  test::TempDir dir;
  for (const char* kn : {"1e308", "1e-308"}) {
    const std::string scene = dir.file("kn.toml"), out = dir.file("kn.h5");
    test::write_text(scene, small_scene(100, fmt::format("kn = {}", kn), ""));
    const test::CommandResult r = test::run_command(jamkit_cmd("generate " + scene + " -o " + out));
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(fmt::format("contact.kn = {}: must be in [1e-12, 1e+12]", kn)) != std::string::npos);
    CHECK(!std::filesystem::exists(out));
  }
}

TEST_CASE("scenes that hung or misreported are refused before any work, naming the key", "[engine][cli]") {
  test::TempDir dir;
  struct Case {
    std::string scene, expect;
  };
  const std::vector<Case> cases = {
      // Radii 1e200: "<input>: dt = inf" naming no key, an empty run file left.
      {small_scene(100, "", "", "radius_min = 1e200\nradius_max = 1e200"), "= 1e200: must be in [0.001, 1000]"},
      {small_scene(100, "", "", "radius_min = 1e-200\nradius_max = 1e-200"), "= 1e-200: must be in [0.001, 1000]"},
      // tol below the rounding floor: every relaxation ran to max_relax_steps.
      {small_scene(100, "", "tol = 1e-300"), "protocol.tol = 1e-300: must be at least 5.3e-12"},
      // Boxes too narrow for the nearest-image rule: hangs.
      {small_scene(300, "", "", "aspect_ratio = 100"), "system.aspect_ratio = 100: the box at packing fraction 1"},
      {small_scene(300, "", "", "aspect_ratio = 1e12"), "system.aspect_ratio = 1e12"},
      {small_scene(300, "", "", "aspect_ratio = 1e-12"), "system.aspect_ratio = 1e-12"},
      {small_scene(2, "", ""), "system.n_particles = 2: the box at packing fraction 1"},
  };
  for (const Case& c : cases) {
    const std::string scene = dir.file("s.toml"), out = dir.file("s.h5");
    test::write_text(scene, c.scene);
    const test::CommandResult r = test::run_command(jamkit_cmd("generate " + scene + " -o " + out));
    INFO(c.scene << "\n" << r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(c.expect) != std::string::npos);
    CHECK(r.output.find("s.toml:") != std::string::npos);
    CHECK(!std::filesystem::exists(out));
  }
}

TEST_CASE("n_particles = 1e8 is refused before placement with a memory estimate", "[engine][cli]") {
  // Before: placement ran silently past 8 GB RSS for minutes.
  const core::Scene s = core::parse_scene(small_scene(100000000, "", ""), "big.toml");
  const double need = engine::bytes_per_particle(s) * 1e8, have = engine::available_memory_bytes();
  INFO("estimate " << need / 1e9 << " GB, available " << have / 1e9 << " GB");
  CHECK(engine::bytes_per_particle(core::Scene{}) == Approx(923.7).epsilon(0.01));
  if (!(have > 0.0 && have < need)) {
    WARN("this machine has the memory: nothing to refuse");
    return;
  }
  test::TempDir dir;
  const std::string scene = dir.file("big.toml"), out = dir.file("big.h5");
  test::write_text(scene, s.text);
  const test::CommandResult r = test::run_command(jamkit_cmd("generate " + scene + " -o " + out));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("system.n_particles = 100000000: needs about") != std::string::npos);
  CHECK(r.output.find("GB available") != std::string::npos);
  CHECK(!std::filesystem::exists(out));
}

namespace {

// A run file holding one state `p` of the tiny scene, with the protocol attributes generate writes.
void write_run(const std::string& path, const core::Packing& p, double grid_index = 0.0) {
  const std::string scene = small_scene(100, "", "");
  core::RunWriter w = core::RunWriter::create(path, scene, core::Provenance::current(3));
  core::StateInfo info;
  info.mean_overlap = 1e-4;
  info.packing_fraction = 0.8;
  info.max_residual = 1e-9;
  info.tol = 1e-8;
  info.mean_fn = 1e-4;
  info.steps = 1, info.total_steps = 1, info.wall_s = 0.0, info.total_wall_s = 0.0;
  info.termination = "converged";
  info.extra["grid_index"] = grid_index;
  info.extra["slope_dxi_dphi"] = 0.5;
  info.extra["coarse_phi_step"] = 0.02;
  info.extra["relaxations"] = 3;
  w.append_state(p, info);
}

}  // namespace

TEST_CASE("degenerate starts and resumes are refused with exit 2 (were hangs)", "[engine][cli]") {
  test::TempDir dir;
  core::Packing good = test::overlapping_packing(100, 0.8, 3);
  core::Packing none = good;
  none.x.clear(), none.y.clear(), none.radius.clear(), none.angle.clear();
  core::Packing one = none;
  one.x = {1.0}, one.y = {1.0}, one.radius = {1.0}, one.angle = {0.0};
  core::Packing point = good;
  for (auto& v : point.x) v = 3.0;
  for (auto& v : point.y) v = 3.0;
  core::Packing tiny_box = good;
  tiny_box.box = {1.5, 1.5};
  for (auto& v : tiny_box.x) v = std::fmod(v, 1.5);
  for (auto& v : tiny_box.y) v = std::fmod(v, 1.5);
  struct Case {
    const char* name;
    core::Packing p;
    double grid_index;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"N = 0", none, 0.0, "n_particles = 0: a packing needs at least 2 disks"},
      {"N = 1", one, 0.0, "n_particles = 1: a packing needs at least 2 disks"},
      {"one point", point, 0.0, "two disks at one point never separate"},
      {"small box", tiny_box, 0.0, "nearest-image rule"},
      {"grid_index NaN", good, kNaN, "grid_index = nan: must be an integer"},
      {"grid_index 2.5", good, 2.5, "grid_index = 2.5: must be an integer"},
  };
  for (const Case& c : cases) {
    const std::string run = dir.file("run.h5");
    std::filesystem::remove(run);
    write_run(run, c.p, c.grid_index);
    const test::CommandResult r = test::run_command(jamkit_cmd("-q generate --resume " + run));
    INFO(c.name << ": " << r.output);
    CHECK(r.exit_code == 2);
    // --resume first checks the state against the stored scene (apps/resume_check.cpp), which
    // names a particle count that differs from system.n_particles before the engine's own check.
    const bool count_mismatch = r.output.find("particles: the scene has system.n_particles = 100") != std::string::npos;
    CHECK((r.output.find(c.expect) != std::string::npos || (c.p.x.size() < 2 && count_mismatch)));
    CHECK(core::RunReader(run).n_states() == 1);  // nothing written
    if (c.grid_index != 0.0) continue;
    // The same state as start.from of a new run.
    const std::string scene = dir.file("from.toml"), out = dir.file("from.h5");
    test::write_text(scene, small_scene(100, "", "") + fmt::format("[start]\nfrom = \"{}\"\n", run));
    const test::CommandResult f = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out));
    INFO("start.from " << c.name << ": " << f.output);
    CHECK(f.exit_code == 2);
    CHECK(f.output.find(c.expect) != std::string::npos);
    CHECK(!std::filesystem::exists(out));
  }
}

TEST_CASE("protocol guards: a box compressed below the nearest-image rule and relaxations that make no progress end the run",
          "[engine][protocol][cli]") {
  test::TempDir dir;
  {
    // Three disks in a 10 x 10 box can never jam: before, the compression ran on forever.
    const core::Scene s = core::parse_scene(small_scene(100, "", ""), "three.toml");
    engine::GenerateStart start;
    start.packing = test::two_disks(1.0, 1.0, 3.0, 10.0);
    start.packing.x.push_back(5.0), start.packing.y.push_back(5.0), start.packing.radius.push_back(1.0);
    start.packing.angle.push_back(0.0);
    core::RunWriter w = core::RunWriter::create(dir.file("three.h5"), s.text, core::Provenance::current(3));
    const engine::GenerateReport r = engine::generate(s, w, start, {});
    INFO(r.failure);
    CHECK(r.termination == core::Termination::box_too_small);
    CHECK(r.failure.find("nearest-image rule") != std::string::npos);
    CHECK(r.relaxations < 100);
  }
  {
    // damping_normal = 1e6: overdamped beyond use; three relaxations in a row at the step cap
    // stop the run with exit 3 naming the likely key. The stored states stay readable.
    const std::string scene = dir.file("d.toml"), out = dir.file("d.h5");
    test::write_text(scene, small_scene(100, "damping_normal = 1e6", "max_relax_steps = 20000"));
    const test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
    INFO(r.output);
    CHECK(r.exit_code == 3);
    CHECK(r.output.find("3 relaxations in a row hit protocol.max_relax_steps = 20000") != std::string::npos);
    CHECK(r.output.find("contact.damping_normal") != std::string::npos);
    CHECK(r.output.find("(no_progress)") != std::string::npos);
    core::RunReader reader(out);
    for (std::size_t k = 0; k < reader.n_states(); ++k) CHECK(std::isfinite(reader.read_state(k).info.max_residual));
  }
  // The phi cap lies above every state the protocol stores (here ~0.8) and below the absurd.
  const core::Scene d;
  CHECK(engine::max_packing_fraction(d, 0.8) > 1.1);
  CHECK(engine::max_packing_fraction(d, 0.8) < 1.2);
}

TEST_CASE("property: across (kn, damping, dt, friction) the engine ends every run as documented, in a bounded budget",
          "[engine][hard-case][property]") {
  // Small N, two states, a step cap per relaxation: no signal (in-process: a crash fails the
  // suite), no hang (bounded relaxations and MD steps, not a clock), and one of the documented
  // outcomes: refused (InputError naming protocol.dt: exit 2), completed with every stored state
  // converged within tol (exit 0) or at the step cap with a finite residual (exit 3), or a
  // failure termination (exit 3).
  test::TempDir dir;
  constexpr long kCap = 5000;
  int refused = 0, completed = 0, failed = 0;
  for (double kn : {0.01, 1.0, 1e6})
    for (double gn : {0.0, 0.5, 5.0, 1e6})
      for (double dt : {0.0, 0.5, 3.0})
        for (double mu : {0.0, 0.5}) {
          const std::string scene_text = fmt::format(R"([system]
n_particles = 16
seed = 5
[contact]
kn = {}
damping_normal = {}
damping_tangential = {}
friction = {}
[protocol]
first_mean_overlap = 1e-4
target_mean_overlap = 2e-4
states_per_decade = 1
dt = {}
max_relax_steps = {}
)",
                                                     kn, gn, 0.5 * gn, mu, dt, kCap);
          INFO(scene_text);
          const core::Scene s = core::parse_scene(scene_text, "grid.toml");
          engine::GenerateStart start;
          try {
            start = engine::GenerateStart::from_scene(s);
          } catch (const core::InputError& e) {
            CHECK(e.field() == "protocol.dt");
            CHECK(dt > 0.0);
            ++refused;
            continue;
          }
          const std::string path = dir.file("grid.h5");
          engine::GenerateReport r;
          {
            core::RunWriter w = core::RunWriter::create(path, s.text, core::Provenance::current(5));
            r = engine::generate(s, w, std::move(start), {});
          }
          INFO(r.termination << " " << r.failure << ": " << r.relaxations << " relaxations, " << r.md_steps
                             << " MD steps");
          CHECK(r.relaxations <= engine::kMaxRelaxationsPerState + 1);
          CHECK(r.md_steps <= (r.relaxations + 1) * kCap);
          core::RunReader reader(path);
          CHECK(reader.n_states() <= 2);
          for (std::size_t k = 0; k < reader.n_states(); ++k) {
            const core::StateInfo in = reader.read_state(k).info;
            CHECK(std::isfinite(in.max_residual));
            CHECK((in.termination == "converged" || in.termination == "max_steps"));
            if (in.termination == "converged") CHECK(in.max_residual <= s.protocol.tol);
          }
          if (r.termination == core::Termination::target_reached) {
            ++completed;
            CHECK(r.failure.empty());
          } else {
            ++failed;
            const bool known = r.termination == core::Termination::blown_up || r.termination == core::Termination::no_progress ||
                               r.termination == core::Termination::box_too_small || r.termination == core::Termination::phi_cap;
            CHECK(known);
            CHECK(!r.failure.empty());
          }
        }
  WARN("refused " << refused << ", completed " << completed << ", failed " << failed);
  CHECK(refused > 0);
  CHECK(completed > 0);
}

TEST_CASE("a run past the stability limit ends with exit 3 and readable states (was NaN positions, a crash)",
          "[engine][cli]") {
  // Hertz contacts stiffen as sqrt(overlap): a start with overlaps of ~0.2 r is far stiffer than
  // dt is checked for (xi_ref = 4 x target). With the automatic dt the margins absorb it (FIRE
  // and damped dynamics both store the state); a user's dt = 1.5 for damped dynamics passes the
  // check at xi_ref (bound 1.98) and is unstable on the start. The instability saturates (the
  // dashpot's clamp, contacts opening) below the runaway bound, so the relaxation ends at the
  // step cap: exit 3, every stored state finite and readable.
  test::TempDir dir;
  const std::string from = dir.file("from.h5");
  write_run(from, test::overlapping_packing(100, 1.05, 8));
  const std::string scene = dir.file("hertz.toml"), out = dir.file("hertz.h5");
  test::write_text(scene, small_scene(100, "law = \"hertz\"", "relaxer = \"damped\"\ndt = 1.5\nmax_relax_steps = 5000") +
                              fmt::format("[start]\nfrom = \"{}\"\n", from));
  const test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
  INFO(r.output);
  CHECK(r.exit_code == 3);
  CHECK(r.output.find("protocol.max_relax_steps = 5000") != std::string::npos);
  core::RunReader reader(out);
  for (std::size_t k = 0; k < reader.n_states(); ++k) CHECK(std::isfinite(reader.read_state(k).info.max_residual));
}

// A sweep for scenes that pass every input check and still run away (2026-12-17, N = 100,
// protocol.dt = 0.99 x the bound the check reports, max_relax_steps 20000; linear and Hertz,
// FIRE and damped, damping_normal 0 / 0.5 / 50 / 1e4, (mu, kt_over_kn) = (0, 0.5) / (0.5, 0.5) /
// (0.5, 100), random placement or a start compressed to <xi_n> = 0.33; 68 runs): every linear
// and every undamped Hertz run completed (exit 0) or ended by a guard with exit 3
// (protocol.max_relax_steps, the no-progress guard, the phi cap "does not jam (check
// contact.kn, protocol.dt and the start)"). Hertz with damping_normal = 50 ran away (5 of 8:
// the FIRE and damped relaxers, from placement and from the compressed start): the next test.
// (So did Hertz with the automatic dt and damping_normal >= 2 at target_mean_overlap = 1e-4,
// "blew up after 25 MD steps at dt = 1.056: check contact.kn": the test after the next.)
// Every state a failed or stopped run left in `out` (if any) reads back with finite values.
static void check_stored_states_finite(const std::string& out) {
  if (!std::filesystem::exists(out)) return;
  core::RunReader reader(out);
  for (std::size_t k = 0; k < reader.n_states(); ++k) {
    const core::StoredState s = reader.read_state(k);
    CHECK(std::isfinite(s.info.max_residual));
    for (double x : s.packing.x) REQUIRE(std::isfinite(x));
  }
}

TEST_CASE("scenes at 0.99 of the dt bound end as documented: exit 0 or 3 naming a protocol key", "[engine][cli]") {
  // The strongest cases of the sweep above that did not run away, through the CLI: just past
  // the bound the check reports is refused, 0.99 of it runs and ends as documented with every
  // stored state readable.
  test::TempDir dir;
  const std::string from = dir.file("from.h5");
  write_run(from, test::overlapping_packing(100, 1.05, 8));  // Hertz: far stiffer than xi_ref
  struct Case {
    const char* name;
    std::string contact, protocol, start;
  };
  const std::vector<Case> cases = {
      {"undamped linear, damped relaxer", "damping_normal = 0\ndamping_tangential = 0\nfriction = 0",
       "relaxer = \"damped\"", ""},
      {"tangential modes (kt = 100 kn), FIRE", "damping_normal = 0\ndamping_tangential = 0\nkt_over_kn = 100",
       "relaxer = \"fire\"", ""},
      {"dashpot-dominated (damping_normal = 1e4)", "damping_normal = 1e4\ndamping_tangential = 5e3",
       "relaxer = \"damped\"", ""},
      {"Hertz start at overlaps ~0.2, undamped", "law = \"hertz\"\ndamping_normal = 0\ndamping_tangential = 0",
       "relaxer = \"damped\"", fmt::format("[start]\nfrom = \"{}\"\n", from)},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const std::string scene = dir.file("s.toml"), out = dir.file("s.h5");
    std::filesystem::remove(out);
    const auto text = [&](const std::string& dt) {
      return small_scene(100, c.contact, c.protocol + "\nmax_relax_steps = 5000\ndt = " + dt) + c.start;
    };
    test::write_text(scene, text("1e6"));
    test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
    REQUIRE(r.exit_code == 2);
    // Refused before any work. (With start.from the check runs once the start is read, after the
    // run file was created: an empty run, 0 states, is left — reported, engine/apps side.)
    if (c.start.empty()) CHECK(!std::filesystem::exists(out));
    else if (std::filesystem::exists(out)) CHECK(core::RunReader(out).n_states() == 0);
    const auto at = r.output.find("must be below ");
    REQUIRE(at != std::string::npos);
    const double bound = std::stod(r.output.substr(at + 14));
    INFO("bound " << bound << ": " << r.output);
    // Just past the bound (printed to 4 digits) is refused ...
    test::write_text(scene, text(fmt::format("{:.6g}", bound * 1.001)));
    const test::CommandResult past = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
    CHECK(past.exit_code == 2);
    CHECK_THAT(past.output, Catch::Contains("protocol.dt = ") && Catch::Contains("must be below"));
    // ... 0.99 of it runs, and ends as documented.
    test::write_text(scene, text(fmt::format("{:.6g}", 0.99 * bound)));
    r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
    INFO(r.output);
    CHECK((r.exit_code == 0 || r.exit_code == 3));
    WARN(c.name << ": dt = 0.99 x " << bound << ", exit " << r.exit_code << ": "
                << r.output.substr(r.output.rfind("jamkit generate") == std::string::npos ? 0 : r.output.rfind("jamkit generate")));
    if (r.exit_code == 3) CHECK_THAT(r.output, Catch::Contains("protocol."));  // the key to change
    CHECK_THAT(r.output, !Catch::Contains("internal error"));
    check_stored_states_finite(out);
  }
}

TEST_CASE("a scene that passes every check and runs away: exit 3, \"blew up\" naming protocol.dt", "[engine][cli]") {
  // Hertz with strong contact damping (damping_normal = 50) and the user's protocol.dt at 0.99 of
  // the bound the check reports: the relaxation at packing fraction ~0.73 (below jamming) runs
  // away within ~700 MD steps. The blow-up detection stops it (docs/engine.md, Blow-up
  // detection): exit 3, one line naming the packing fraction, the MD steps, dt and the key, the
  // run file holding only intact states (none here: the run blew up before its first state).
  test::TempDir dir;
  const std::string scene = dir.file("h.toml"), out = dir.file("h.h5");
  const std::string contact = "law = \"hertz\"\ndamping_normal = 50\ndamping_tangential = 25";
  test::write_text(scene, small_scene(100, contact, "dt = 1e6"));
  test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --threads 1"));
  REQUIRE(r.exit_code == 2);
  const auto at = r.output.find("must be below ");
  REQUIRE(at != std::string::npos);
  const double bound = std::stod(r.output.substr(at + 14));
  const std::string dt = fmt::format("{:.6g}", 0.99 * bound);
  test::write_text(scene, small_scene(100, contact, "dt = " + dt));
  r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --threads 1"));
  INFO("bound " << bound << ": " << r.output);
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("blew up after") && Catch::Contains(fmt::format("at dt = {:.4g}", std::stod(dt))) &&
                           Catch::Contains("check protocol.dt") && Catch::Contains("(blown_up)"));
  CHECK_THAT(r.output, Catch::Contains("stored states are intact"));
  check_stored_states_finite(out);
}

TEST_CASE("Hertz with contact damping and the automatic dt completes (was a blow-up after ~20 MD steps)", "[engine][cli]") {
  // The automatic dt is chosen at the reference overlap 4 max(target, 1e-4); with damping_normal
  // >= 2 it is damping-limited with little margin, and a compression step pressing contacts far
  // deeper (stiffness and damping both grow as sqrt(overlap)) left velocity Verlet's bound: exit 3
  // after 20-25 MD steps at dt = 1.056 (damping 2 and 5), 0.558 (damping 20). The relaxers now
  // keep dt below the bound at the largest overlap present (docs/engine.md, Timestep and
  // stability): every run stores its states, converged.
  test::TempDir dir;
  for (const char* damping : {"damping_normal = 2\ndamping_tangential = 1", "damping_normal = 20\ndamping_tangential = 10"}) {
    INFO(damping);
    const std::string scene = dir.file("h.toml"), out = dir.file("h.h5");
    test::write_text(scene, fmt::format(R"([system]
n_particles = 100
seed = 3
[contact]
law = "hertz"
{}
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-4
states_per_decade = 2
)",
                                        damping));
    const test::CommandResult r =
        test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out + " --force --threads 1"));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    core::RunReader reader(out);
    CHECK(reader.n_states() == 3);
    for (std::size_t k = 0; k < reader.n_states(); ++k) {
      const core::StateInfo in = reader.read_state(k).info;
      CHECK(in.termination == "converged");
      CHECK(in.max_residual <= 1e-8);
    }
  }
}
