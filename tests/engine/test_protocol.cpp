// The compression protocol end to end, resume, start files, relaxation criteria.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <fstream>
#include <string>
#include <tuple>

#include <fmt/format.h>

#include "engine_test_util.hpp"
#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/engine/threads.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/engine/protocol.hpp"

using namespace jamkit;

namespace {

std::string tiny_scene(double mu = 0.5, const char* law = "linear", double first = 1e-5, const char* relaxer = "fire") {
  return fmt::format(R"([system]
n_particles = 64
seed = 4
[contact]
law = "{}"
friction = {}
[protocol]
tol = 1e-8
first_mean_overlap = {}
target_mean_overlap = 1e-3
states_per_decade = 2
relaxer = "{}"
)",
                     law, mu, first, relaxer);
}

// Relaxation residual recomputed independently from a stored packing: sums of the stored
// (elastic) contact forces per disk, in the sign convention of docs/run-file.md.
std::pair<double, double> residuals(const core::Packing& p) {
  std::vector<double> fx(p.size(), 0.0), fy(p.size(), 0.0), tq(p.size(), 0.0);
  double fn_sum = 0.0;
  for (const auto& c : p.contacts) {
    const double d = std::hypot(c.branch_x, c.branch_y);
    const double nx = c.branch_x / d, ny = c.branch_y / d, tx = -ny, ty = nx;
    const double f_x = -c.fn * nx + c.ft * tx, f_y = -c.fn * ny + c.ft * ty;
    fx[c.i] += f_x, fy[c.i] += f_y, fx[c.j] -= f_x, fy[c.j] -= f_y;
    tq[c.i] += c.ft, tq[c.j] += c.ft;  // torque r ft; divided by r below
    fn_sum += c.fn;
  }
  const double mean_fn = fn_sum / static_cast<double>(p.contacts.size());
  double rf = 0.0, rt = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    rf = std::max(rf, std::hypot(fx[k], fy[k]) / mean_fn);
    rt = std::max(rt, std::abs(tq[k]) / mean_fn);
  }
  return {rf, rt};
}

engine::GenerateReport run(const core::Scene& s, const std::string& path, engine::GenerateOptions o = {}) {
  core::RunWriter w = core::RunWriter::create(path, s.text, core::Provenance::current(s.system.seed));
  return engine::generate(s, w, engine::GenerateStart::from_scene(s), o);
}

}  // namespace

TEST_CASE("generate a tiny scene: relaxed jammed states with increasing mean overlap", "[engine][protocol]") {
  test::TempDir dir;
  const auto [mu, law, relaxer] = GENERATE(std::tuple{0.5, "linear", "fire"}, std::tuple{0.0, "linear", "fire"},
                                            std::tuple{0.5, "hertz", "fire"}, std::tuple{0.5, "linear", "damped"});
  const core::Scene s = core::parse_scene(tiny_scene(mu, law, 1e-5, relaxer), "tiny.toml");
  const std::string path = dir.file("run.h5");
  const engine::GenerateReport r = run(s, path);
  INFO("mu = " << mu << ", law = " << law << ", relaxer = " << relaxer);
  CHECK(r.termination == core::Termination::target_reached);
  core::RunReader reader(path);
  REQUIRE(reader.n_states() == static_cast<std::size_t>(engine::expected_states(s)));
  double prev = 0.0;
  for (std::size_t k = 0; k < reader.n_states(); ++k) {
    const core::StoredState st = reader.read_state(k);
    CHECK(st.info.mean_overlap > prev);
    prev = st.info.mean_overlap;
    CHECK(st.info.termination == "converged");
    CHECK(st.info.max_residual <= s.protocol.tol);
    // Independent check from the stored contacts (elastic forces: damping vanishes at rest).
    const auto [rf, rt] = residuals(st.packing);
    CHECK(rf <= 10.0 * s.protocol.tol);
    if (mu > 0.0) CHECK(rt <= 10.0 * s.protocol.tol);
    // Stored states near their grid value: first * 10^(k / spd) within a quarter spacing.
    const double grid = s.protocol.first_mean_overlap * std::pow(10.0, static_cast<double>(k) / 2.0);
    CHECK(std::abs(std::log10(st.info.mean_overlap / grid)) <= 0.125 + 1e-9);
    for (const auto& c : st.packing.contacts) {
      CHECK(c.i < c.j);
      CHECK(std::abs(c.ft) <= mu * c.fn * (1.0 + 1e-9));
    }
  }
}

TEST_CASE("a resumed run equals an uninterrupted one", "[engine][protocol]") {
  test::TempDir dir;
  const core::Scene s = core::parse_scene(tiny_scene(0.5, "linear", 1e-5), "tiny.toml");
  const std::string full = dir.file("full.h5"), part = dir.file("part.h5");
  const engine::GenerateReport rf = run(s, full);
  // Interrupt after the second stored state, then resume from the file alone.
  std::atomic<bool> stop{false};
  engine::GenerateOptions o;
  o.stop = &stop;
  o.on_state = [&](std::size_t k, const core::Packing&, const core::StateInfo&) {
    if (k == 1) stop = true;
  };
  const engine::GenerateReport r1 = run(s, part, o);
  CHECK(r1.termination == core::Termination::interrupted);
  {
    core::RunReader reader(part);
    REQUIRE(reader.n_states() == 2);
    const core::Scene again = core::parse_scene(reader.scene_text(), part);
    core::RunWriter w = core::RunWriter::open_existing(part);
    const engine::GenerateReport r2 =
        engine::generate(again, w, engine::GenerateStart::resume(reader.read_state(reader.n_states() - 1)), {});
    CHECK(r2.termination == core::Termination::target_reached);
    // The cost below / above jamming is the whole run's, carried over from the file.
    CHECK(r2.search_md_steps == rf.search_md_steps);
    CHECK(r2.search_relaxations == rf.search_relaxations);
    CHECK(r2.above_md_steps == rf.above_md_steps);
    CHECK(r2.above_relaxations == rf.above_relaxations);
  }
  core::RunReader a(full), b(part);
  REQUIRE(a.n_states() == b.n_states());
  for (std::size_t k = 0; k < a.n_states(); ++k) {
    const core::StoredState x = a.read_state(k), y = b.read_state(k);
    CHECK(x.packing.x == y.packing.x);
    CHECK(x.packing.y == y.packing.y);
    CHECK(x.packing.angle == y.packing.angle);
    REQUIRE(x.packing.contacts.size() == y.packing.contacts.size());
    bool same = true;
    for (std::size_t q = 0; q < x.packing.contacts.size(); ++q)
      same = same && x.packing.contacts[q].fn == y.packing.contacts[q].fn &&
             x.packing.contacts[q].ft == y.packing.contacts[q].ft;
    CHECK(same);
    CHECK(x.info.steps == y.info.steps);
    CHECK(x.info.total_steps == y.info.total_steps);
    CHECK(x.info.mean_overlap == y.info.mean_overlap);
    CHECK(x.info.extra.at("search_md_steps") == y.info.extra.at("search_md_steps"));
    CHECK(x.info.extra.at("search_relaxations") == y.info.extra.at("search_relaxations"));
  }
  // Below jamming = up to and including the first stored state; above = the rest.
  const core::StoredState first = a.read_state(0), last = a.read_state(a.n_states() - 1);
  CHECK(rf.search_md_steps == first.info.total_steps);
  CHECK(rf.search_relaxations == static_cast<std::int64_t>(first.info.extra.at("relaxations")));
  CHECK(rf.search_md_steps + rf.above_md_steps == last.info.total_steps);
  CHECK(rf.search_md_steps + rf.above_md_steps == rf.md_steps);
  CHECK(rf.search_relaxations + rf.above_relaxations == rf.relaxations);
  CHECK(rf.above_md_steps > 0);
  CHECK(first.info.extra.at("search_wall_s") <= first.info.total_wall_s);
  CHECK(rf.search_s + rf.above_s == Approx(rf.wall_s).epsilon(1e-6));
}

TEST_CASE("near-jamming states: relative criteria at mean overlap 1e-6", "[engine][protocol]") {
  test::TempDir dir;
  core::Scene s = core::parse_scene(tiny_scene(0.5, "linear", 1e-6), "tiny.toml");
  s.protocol.target_mean_overlap = 1e-6;
  const std::string path = dir.file("run.h5");
  const engine::GenerateReport r = run(s, path);
  CHECK(r.termination == core::Termination::target_reached);
  core::RunReader reader(path);
  REQUIRE(reader.n_states() == 1);
  const core::StoredState st = reader.read_state(0);
  CHECK(st.info.mean_overlap < 2e-6);
  CHECK(st.info.mean_fn < 2e-6);
  CHECK(st.info.max_residual <= 1e-8);
  CHECK(residuals(st.packing).first <= 1e-7);
}

TEST_CASE("start from a LAMMPS data file (atom_style sphere)", "[engine][protocol]") {
  test::TempDir dir;
  // Four disks, ids out of order, one across the boundary via image flags.
  const std::string data = dir.file("init.data");
  test::write_text(data, R"(LAMMPS data file
4 atoms
1 atom types

-5 15 xlo xhi
0 20 ylo yhi
-0.5 0.5 zlo zhi

Atoms # sphere

3 1 2.0 1.0 5.0 5.0 0.0 0 0 0
1 1 1.6 1.0 -4.0 10.0 0.0 1 0 0
2 1 2.4 1.0 0.0 0.0 0.0
4 1 2.2 1.0 10.0 15.0 0.0

Velocities

1 0.1 0.2 0 0 0 0.5
2 0 0 0 0 0 0
3 0 0 0 0 0 0
4 0 0 0 0 0 0
)");
  const core::Packing p = core::read_lammps_data(data);
  REQUIRE(p.size() == 4);
  CHECK(p.box.lx == 20.0);
  CHECK(p.box.ly == 20.0);
  CHECK(p.radius[0] == 0.8);  // id 1 first
  CHECK(p.x[0] == Approx(21.0 - 20.0));  // -4 + 1 image, shifted by xlo = -5, wrapped
  CHECK(p.x[1] == Approx(5.0));
  CHECK(p.vx[0] == 0.1);
  CHECK(p.omega[0] == 0.5);

  test::write_text(dir.file("bad.data"), "title\n2 atoms\n0 10 xlo xhi\n0 10 ylo yhi\n\nAtoms # sphere\n\n1 1 2.0 1.0 1 1 0\n");
  CHECK_THROWS_AS(core::read_lammps_data(dir.file("bad.data")), core::InputError);
  test::write_text(dir.file("nan.data"), "title\n1 atoms\n0 10 xlo xhi\n0 10 ylo yhi\n\nAtoms # sphere\n\n1 1 nan 1.0 1 1 0\n");
  CHECK_THROWS_AS(core::read_lammps_data(dir.file("nan.data")), core::InputError);
}

TEST_CASE("random placement: deterministic and without overlaps", "[engine][unit]") {
  core::Scene s;
  s.system.n_particles = 500;
  s.system.initial_packing_fraction = 0.5;
  const core::Packing a = engine::random_placement(s), b = engine::random_placement(s);
  CHECK(a.x == b.x);
  CHECK(a.radius == b.radius);
  CHECK(a.packing_fraction() == Approx(0.5));
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      const core::Vec2 d = a.box.minimum_image(a.x[j] - a.x[i], a.y[j] - a.y[i]);
      REQUIRE(std::hypot(d.x, d.y) >= a.radius[i] + a.radius[j]);
    }
}

TEST_CASE("overshoot: a relaxation past the wanted overlap ends at the coarse residual", "[engine][unit]") {
  // A random placement compressed well past jamming (phi 0.86 > phi_J ~ 0.80 for these disks),
  // relaxed once to tol and once with an overshoot threshold below its final <xi_n>.
  core::Scene s = core::parse_scene(tiny_scene(0.5), "tiny.toml");
  engine::Simulation sim(engine::GenerateStart::from_scene(s).packing, s.contact);
  sim.compress_to(0.86);
  engine::RelaxOptions o;
  o.tol = 1e-8;
  o.dt = engine::automatic_dt(s, sim.min_mass(), sim.max_radius());
  engine::Simulation full = sim;
  const engine::RelaxReport rf = engine::relax(full, o);
  REQUIRE(rf.termination == core::Termination::converged);
  REQUIRE(rf.mean_overlap > 1e-3);

  o.overshoot_overlap = 0.5 * rf.mean_overlap;  // the state ends well above it: an overshoot
  const engine::RelaxReport ro = engine::relax(sim, o);
  CHECK(ro.termination == core::Termination::overshoot);
  CHECK(ro.max_force_residual <= o.overshoot_tol);
  CHECK(ro.max_force_residual > o.tol);  // it stopped early, not at tol
  CHECK(ro.steps < rf.steps);
  CHECK(ro.mean_overlap == Approx(rf.mean_overlap).epsilon(0.05));  // <xi_n> already close to its end value

  engine::Simulation again = full;  // a threshold above the end value changes nothing
  o.overshoot_overlap = 2.0 * rf.mean_overlap;
  CHECK(engine::relax(again, o).termination == core::Termination::converged);
}

TEST_CASE("first_state_max_overlap: the first jammed state is stored where it lands", "[engine][protocol]") {
  test::TempDir dir;
  core::Scene s = core::parse_scene(tiny_scene(0.5, "linear", 1e-6), "tiny.toml");
  s.protocol.first_state_max_overlap = 1e-3;  // the whole range: the first jammed state found
  s.protocol.target_mean_overlap = 1e-3;
  const std::string path = dir.file("run.h5");
  const engine::GenerateReport r = run(s, path);
  CHECK(r.termination == core::Termination::target_reached);
  core::RunReader reader(path);
  REQUIRE(reader.n_states() >= 1);
  const double window = std::pow(10.0, 0.25 / s.protocol.states_per_decade);
  double last = 0.0;
  for (std::size_t k = 0; k < reader.n_states(); ++k) {
    const core::StoredState st = reader.read_state(k);
    CHECK(st.info.max_residual <= s.protocol.tol);
    CHECK(st.info.mean_overlap > last);
    if (k == 0) {
      CHECK(st.info.mean_overlap >= s.protocol.first_mean_overlap / window);
      CHECK(st.info.mean_overlap <= s.protocol.first_state_max_overlap);
    } else {  // later states on the grid first * 10^(g / states_per_decade)
      const double g = std::log10(st.info.mean_overlap / s.protocol.first_mean_overlap) * s.protocol.states_per_decade;
      CHECK(std::abs(g - std::round(g)) <= 0.25 + 1e-9);
    }
    last = st.info.mean_overlap;
  }
}

TEST_CASE("unjammed early by mean overlap and coordination; jammed packings are not", "[engine][unit]") {
  core::Scene s = core::parse_scene(tiny_scene(0.5), "tiny.toml");
  const core::Packing start = engine::GenerateStart::from_scene(s).packing;
  engine::RelaxOptions o;
  o.tol = 1e-8;
  o.unjammed_overlap = 1e-9;
  auto relax_at = [&](double phi, const engine::RelaxOptions& opt) {
    engine::Simulation sim(start, s.contact);
    sim.compress_to(phi);
    engine::RelaxOptions oo = opt;
    oo.dt = engine::automatic_dt(s, sim.min_mass(), sim.max_radius());
    return engine::relax(sim, oo);
  };
  // Below jamming (phi 0.72 < phi_J ~ 0.80): unjammed either way, earlier with the new test.
  const engine::RelaxReport strict = relax_at(0.72, o);
  engine::RelaxOptions early = o;
  early.unjammed_mean_overlap = 1e-7;
  early.unjammed_coordination = 2.4;
  const engine::RelaxReport fast = relax_at(0.72, early);
  REQUIRE(strict.termination == core::Termination::unjammed);
  CHECK(strict.max_overlap <= 1e-9);
  CHECK(fast.termination == core::Termination::unjammed);
  CHECK(fast.mean_overlap <= 1e-7);
  CHECK(2.0 * static_cast<double>(fast.n_contacts) < 2.4 * 64.0);
  CHECK(fast.steps <= strict.steps);
  // Above jamming the criterion must not fire: the packing relaxes to tol.
  const engine::RelaxReport jammed = relax_at(0.86, early);
  CHECK(jammed.termination == core::Termination::converged);
  CHECK(jammed.max_force_residual <= 1e-8);
}

TEST_CASE("the generate report says what was asked against what was used and where the seconds went",
          "[engine][protocol][report]") {
  test::TempDir dir;
  const core::Scene s = core::parse_scene(tiny_scene(0.5, "linear", 1e-5, "fire"), "tiny.toml");
  engine::GenerateOptions o;
  o.threads_given = 1;
  const engine::GenerateReport r = run(s, dir.file("run.h5"), o);
  REQUIRE(r.termination == core::Termination::target_reached);
  CHECK(r.tol_given == s.protocol.tol);
  CHECK(r.tol_used == s.protocol.tol);
  CHECK(r.relaxer == "fire");
  CHECK(r.threads_given == 1);
  CHECK(r.threads_max == engine::max_threads());
  CHECK_FALSE(r.threads_used.empty());
  // Per-phase seconds: neighbour lists are part of relaxation; relaxation and writing are part
  // of the wall time; the rebuilds are counted (the compressions of the tiny run move disks).
  CHECK(r.rebuilds > 0);
  CHECK(r.rebuild_s >= 0.0);
  CHECK(r.rebuild_s <= r.relax_s);
  CHECK(r.relax_s + r.write_s <= r.wall_s);
  CHECK(r.search_md_steps + r.above_md_steps == r.md_steps);
  // The two text forms carry the same numbers.
  const std::string brief = r.brief(), full = r.full();
  CHECK(brief.find(fmt::format("{} states ({} new)", r.states_total, r.states_stored)) != std::string::npos);
  CHECK(brief.find(fmt::format("{} MD steps", r.md_steps)) != std::string::npos);
  CHECK(full.find("termination: target_reached") != std::string::npos);
  CHECK(full.find("asked / used: tol 1e-08 / 1e-08; relaxer fire") != std::string::npos);
  CHECK(full.find(fmt::format("neighbour-list rebuilds {}", r.rebuilds)) != std::string::npos);
  CHECK(full.find(fmt::format("below jamming (to the first stored state): {} relaxations, {} MD steps",
                              r.search_relaxations, r.search_md_steps)) != std::string::npos);
}
