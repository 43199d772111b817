// Hard cases that concern the engine and were not covered elsewhere: strong
// polydispersity (neighbour lists against an all-pairs search written here), an unreachable
// initial packing fraction (a clear error, not a hang) and a very large friction coefficient
// through the whole protocol.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <string>
#include <utility>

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

// All pairs with the minimum image: (i, j) -> overlap, i < j, for xi > 0.
std::map<std::pair<int, int>, double> brute_force_overlaps(const core::Packing& p) {
  std::map<std::pair<int, int>, double> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const core::Vec2 d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
      const double xi = p.radius[i] + p.radius[j] - std::hypot(d.x, d.y);
      if (xi > 0.0) out[{static_cast<int>(i), static_cast<int>(j)}] = xi;
    }
  return out;
}

// Every contact of the engine's output is one of the brute-force list with the same overlap
// and the closed-form elastic normal force, and none is missing.
void check_contacts(const core::Packing& q, core::ContactLaw law) {
  const auto ref = brute_force_overlaps(q);
  REQUIRE(q.contacts.size() == ref.size());
  for (const core::Contact& c : q.contacts) {
    const auto it = ref.find({c.i, c.j});
    REQUIRE(it != ref.end());
    const double xi = it->second;
    const double ri = q.radius[static_cast<std::size_t>(c.i)], rj = q.radius[static_cast<std::size_t>(c.j)];
    const double fn = law == core::ContactLaw::linear ? xi : std::sqrt(xi * ri * rj / (ri + rj)) * xi;  // kn = 1
    CHECK(c.overlap == Approx(xi).margin(1e-12));
    CHECK(c.fn == Approx(fn).margin(1e-12));
  }
}

}  // namespace

TEST_CASE("strong polydispersity: neighbour lists find every contact of an all-pairs search", "[engine][hard-case][property]") {
  // Radii spread over a factor 20 (cells sized by the largest disk hold many small ones), in a
  // box with a grid of cells (N = 400) and in a box too small for one (N = 12: all pairs).
  const auto law = GENERATE(core::ContactLaw::linear, core::ContactLaw::hertz);
  const int n = GENERATE(400, 12);
  core::Packing p = test::overlapping_packing(n, 0.86, 21, 0.15, 3.0);
  test::random_velocities(p, 0.05, 22);
  const core::ContactParams c = test::contact(law, 0.5, 0.5, 0.25);
  engine::Simulation s(p, c);
  s.compute_forces(0.0);
  INFO("N = " << n << ", law = " << core::to_string(law));
  const core::Packing q0 = s.to_packing();
  REQUIRE(q0.contacts.size() > static_cast<std::size_t>(n / 2));
  check_contacts(q0, law);
  // After motion (many Verlet-list rebuilds, particles reordered), the list must still be complete.
  for (int block = 0; block < 4; ++block) {
    engine::run_md(s, 0.02, 250);
    check_contacts(s.to_packing(), law);
  }
  CHECK(s.rebuilds() > 2);
}

TEST_CASE("unreachable initial packing fraction: InputError naming the field, exit code 2", "[engine][cli]") {
  // Bidisperse radii 0.1 and 1: the large disks carry 99% of the area, so they alone must reach
  // phi ~ 0.495, while every small disk placed before them keeps the centres of large disks out
  // of a circle of radius 1.1. Random sequential addition of the large disks then saturates
  // (equal disks in 2D: phi ~ 0.547 without obstacles) before all are placed.
  test::TempDir dir;
  const std::string scene = dir.file("dense.toml");
  const auto text = [](double phi) {
    return fmt::format(R"([system]
n_particles = 1000
radius_distribution = "bidisperse"
radius_min = 0.1
radius_max = 1.0
initial_packing_fraction = {}
)",
                       phi);
  };
  test::write_text(scene, text(0.5));
  const test::CommandResult r =
      test::run_command(std::string(JAMKIT_BINARY) + " generate " + scene + " -o " + dir.file("run.h5"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("dense.toml") != std::string::npos);
  CHECK(r.output.find("system.initial_packing_fraction = 0.5") != std::string::npos);
  CHECK(r.output.find("could not place") != std::string::npos);
  // The library call raises the same InputError, with the field.
  const core::Scene s = core::parse_scene(text(0.5), "dense.toml");
  try {
    engine::random_placement(s);
    FAIL("random_placement placed every disk at phi0 = 0.5");
  } catch (const core::InputError& e) {
    CHECK(e.field() == "system.initial_packing_fraction");
    CHECK(e.value() == "0.5");
  }
  // The same radii at phi0 = 0.3 are placed without overlap.
  const core::Packing p = engine::random_placement(core::parse_scene(text(0.3), "dilute.toml"));
  CHECK(p.packing_fraction() == Approx(0.3));
  CHECK(brute_force_overlaps(p).empty());
}

// Residuals recomputed from stored elastic forces (docs/run-file.md sign convention: force on i is
// -fn n + ft t, t = (-n_y, n_x); torque r ft on both disks, so |tau_i| / r_i = |sum ft|),
// relative to <fn>; and the largest mobilization |ft| / (mu fn).
namespace {
struct Balance {
  double force = 0.0, torque = 0.0, eta_max = 0.0, ft_abs = 0.0;
};
Balance balance(const core::Packing& p, double mu) {
  std::vector<double> fx(p.size(), 0.0), fy(p.size(), 0.0), tq(p.size(), 0.0);
  Balance b;
  double fn_sum = 0.0;
  for (const auto& c : p.contacts) {
    const double d = std::hypot(c.branch_x, c.branch_y);
    const double nx = c.branch_x / d, ny = c.branch_y / d;
    const double f_x = -c.fn * nx - c.ft * ny, f_y = -c.fn * ny + c.ft * nx;
    fx[c.i] += f_x, fy[c.i] += f_y, fx[c.j] -= f_x, fy[c.j] -= f_y;
    tq[c.i] += c.ft, tq[c.j] += c.ft;
    fn_sum += c.fn;
    b.eta_max = std::max(b.eta_max, std::abs(c.ft) / (mu * c.fn));
    b.ft_abs += std::abs(c.ft);
  }
  const double mean_fn = fn_sum / static_cast<double>(p.contacts.size());
  for (std::size_t q = 0; q < p.size(); ++q) {
    b.force = std::max(b.force, std::hypot(fx[q], fy[q]) / mean_fn);
    b.torque = std::max(b.torque, std::abs(tq[q]) / mean_fn);
  }
  return b;
}
}  // namespace

TEST_CASE("very large friction and kt/kn = 1: relaxation balances forces and torques", "[engine][hard-case][property]") {
  // mu = 1e6: no contact can slide. A packing well above jamming relaxes to a state whose
  // stored forces balance (recomputed here) with friction carrying load far below the limit.
  const auto method = GENERATE(core::Relaxer::fire, core::Relaxer::damped);
  core::Packing p = test::overlapping_packing(100, 0.86, 31);
  test::random_velocities(p, 0.02, 32);
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 1e6, 0.5, 0.25, 1.0));
  engine::run_md(s, 0.05, 200);  // load the tangential springs
  engine::RelaxOptions o;
  o.method = method;
  o.dt = 0.1;
  o.tol = 1e-8;
  o.max_steps = 400000;
  const engine::RelaxReport r = engine::relax(s, o);
  INFO("relaxer " << core::to_string(method) << ": " << r.termination << " after " << r.steps << " steps");
  REQUIRE(r.termination == core::Termination::converged);
  const Balance b = balance(s.to_packing(), 1e6);
  CHECK(b.force <= 10.0 * o.tol);
  CHECK(b.torque <= 10.0 * o.tol);
  CHECK(b.eta_max < 1e-3);
  CHECK(b.ft_abs > 0.0);
}

namespace {

// A 64-disk scene through the protocol; every stored state converged and balanced (recomputed
// from the stored contacts), with friction carrying load.
// protocol_extra: more [protocol] keys ("dt = 0.1").
void check_protocol(const std::string& contact, double mu, const std::string& protocol_extra = "") {
  test::TempDir dir;
  const core::Scene s = core::parse_scene(fmt::format(R"([system]
n_particles = 64
seed = 6
[contact]
{}
[protocol]
tol = 1e-8
first_mean_overlap = 1e-4
target_mean_overlap = 1e-3
states_per_decade = 2
{}
)",
                                                      contact, protocol_extra),
                                          "hard.toml");
  const std::string path = dir.file("run.h5");
  core::RunWriter w = core::RunWriter::create(path, s.text, core::Provenance::current(s.system.seed));
  const engine::GenerateReport r = engine::generate(s, w, engine::GenerateStart::from_scene(s), {});
  INFO(contact << " " << protocol_extra << ": " << r.md_steps << " MD steps");
  CHECK(r.termination == core::Termination::target_reached);
  CHECK(r.max_steps_states == 0);
  core::RunReader reader(path);
  REQUIRE(reader.n_states() == 3);
  for (std::size_t k = 0; k < reader.n_states(); ++k) {
    const core::StoredState st = reader.read_state(k);
    CHECK(st.info.termination == "converged");
    const Balance b = balance(st.packing, mu);
    CHECK(b.force <= 10.0 * s.protocol.tol);
    CHECK(b.torque <= 10.0 * s.protocol.tol);
    CHECK(b.eta_max <= 1.0 + 1e-9);
    CHECK(b.ft_abs > 0.0);
  }
}

}  // namespace

TEST_CASE("very large friction through the protocol", "[engine][hard-case][protocol]") {
  // mu = 1e6: no contact slides (0.7 s, 49k MD steps at kt/kn = 0.5).
  check_protocol("friction = 1e6", 1e6);
}

TEST_CASE("kt/kn = 1 through the protocol with a stable timestep", "[engine][protocol]") {
  // protocol.dt = 0.1 set by the scene (the automatic dt is 0.113 here, see the next case).
  check_protocol("friction = 0.5\nkt_over_kn = 1.0", 0.5, "dt = 0.1");
}

TEST_CASE("kt/kn = 1 through the protocol with the automatic timestep", "[engine][hard-case][protocol]") {
  // With k_max = kn max(1, kt/kn) this case took 27.7 M MD steps (322 s) and stored its 3 states
  // at max_relax_steps with residual 2e-2: a disk's rotation is stiffer than its translation
  // (I = m r^2 / 2; the ring mode of test_modes.cpp has W^2 = 8 kt / m against 4 kt / m for
  // translation), so FIRE's dt_max = 2.5 dt crossed velocity Verlet's limit W dt < 2.
  // automatic_dt now takes k_max = max(kn, 2 kt): 0.4 s.
  check_protocol("friction = 0.5\nkt_over_kn = 1.0", 0.5);
}

TEST_CASE("Hertz near jamming: FIRE's step cap follows the softened contacts and the relaxation converges",
          "[engine][property]") {
  // Hertz stiffness grows as sqrt(overlap): with a timestep chosen for overlap xi_ref and every
  // overlap far smaller, FIRE may take steps up to kMaxStiffnessGain times its usual cap. As in
  // the protocol: a relaxed packing near jamming, compressed by a small step, relaxed again
  // with and without the adaptive cap. Both must reach the tolerance, and end alike.
  const auto mu = GENERATE(0.0, 0.5);
  const core::ContactParams c = test::contact(core::ContactLaw::hertz, mu, 0.5, 0.25);
  const double xi_ref = 64.0;  // far above the overlaps here: the gain saturates
  engine::Simulation start(test::overlapping_packing(300, 0.845, 31), c);
  const double k = c.kn * std::max(1.0, 2.0 * c.kt_over_kn) * 1.5 * std::sqrt(0.5 * start.max_radius() * xi_ref);
  engine::RelaxOptions o;
  o.tol = 1e-8;
  o.dt = 0.2 / std::sqrt(k / start.min_mass());
  const engine::RelaxReport r0 = engine::relax(start, o);
  REQUIRE(r0.termination == core::Termination::converged);
  REQUIRE(r0.max_overlap < xi_ref / 256.0);  // so the gain is the full kMaxStiffnessGain
  start.compress_to(start.packing_fraction() * (1.0 + 2e-3));
  engine::RelaxReport r[2];
  for (int adaptive = 0; adaptive < 2; ++adaptive) {
    engine::Simulation s = start;
    engine::RelaxOptions oa = o;
    oa.stiffness_overlap = adaptive ? xi_ref : 0.0;
    r[adaptive] = engine::relax(s, oa);
    INFO("mu " << mu << " adaptive " << adaptive << ": " << r[adaptive].termination << " after " << r[adaptive].steps
               << " steps, <xi_n> " << r[adaptive].mean_overlap << ", Nc " << r[adaptive].n_contacts);
    REQUIRE(r[adaptive].termination == core::Termination::converged);
    CHECK(r[adaptive].max_force_residual <= o.tol);
  }
  const double usual = o.fire_dt_max * o.dt;
  CHECK(r[0].max_dt <= usual * (1.0 + 1e-12));
  CHECK(r[1].max_dt > 2.0 * usual);
  CHECK(r[1].max_dt <= engine::kMaxStiffnessGain * usual * (1.0 + 1e-12));
  CHECK(r[1].steps < r[0].steps);
  CHECK(r[1].mean_overlap == Approx(r[0].mean_overlap).epsilon(0.05));
  CHECK(static_cast<double>(r[1].n_contacts) == Approx(static_cast<double>(r[0].n_contacts)).epsilon(0.03));
}
