// Property tests of the force loop and the integrators over seeded random packings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <numeric>
#include <thread>
#include <tuple>
#include <string>

#include <omp.h>

#include "engine_test_util.hpp"
#include "jamkit/engine/threads.hpp"

using namespace jamkit;

namespace {

double potential_energy(const core::Packing& p, core::ContactLaw law) {
  // linear: kn xi^2 / 2 = fn xi / 2; Hertz: (2/5) kn sqrt(R_eff) xi^{5/2} = (2/5) fn xi.
  double e = 0.0;
  for (const auto& c : p.contacts) e += (law == core::ContactLaw::linear ? 0.5 : 0.4) * c.fn * c.overlap;
  return e;
}

double kinetic_energy(const engine::Simulation& s) {
  double e = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) e += 0.5 * (s.vx[k] * s.vx[k] + s.vy[k] * s.vy[k]) / s.inv_mass[k];
  return e;
}

void check_same_forces(const test::Forces& a, const test::Forces& b, double margin) {
  REQUIRE(a.fx.size() == b.fx.size());
  for (std::size_t k = 0; k < a.fx.size(); ++k) {
    CHECK(a.fx[k] == Approx(b.fx[k]).margin(margin));
    CHECK(a.fy[k] == Approx(b.fy[k]).margin(margin));
    CHECK(a.tq[k] == Approx(b.tq[k]).margin(margin));
  }
}

}  // namespace

TEST_CASE("Newton's third law: zero total force", "[engine][property]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    core::Packing p = test::overlapping_packing(300, 0.88, seed);
    test::random_velocities(p, 0.05, seed + 10);
    engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25));
    engine::run_md(s, 0.05, 50);  // builds up tangential springs
    s.compute_forces(0.05);
    double sx = 0.0, sy = 0.0, ax = 0.0;
    for (std::size_t k = 0; k < s.size(); ++k) sx += s.fx[k], sy += s.fy[k], ax += std::abs(s.fx[k]);
    REQUIRE(s.sums().n_contacts > 100);
    CHECK(std::abs(sx) < 1e-13 * ax);
    CHECK(std::abs(sy) < 1e-13 * ax);
  }
}

TEST_CASE("forces invariant under translation, periodic image shift and relabelling", "[engine][property]") {
  const auto law = GENERATE(core::ContactLaw::linear, core::ContactLaw::hertz);
  core::Packing p = test::overlapping_packing(200, 0.87, 7);
  test::random_velocities(p, 0.05, 8);
  const core::ContactParams c = test::contact(law, 0.5, 0.5, 0.25);
  // Give the contacts a tangential history first, then compare single force evaluations.
  engine::Simulation base(p, c);
  engine::run_md(base, 0.05, 40);
  core::Packing q = base.to_packing();
  engine::Simulation ref(q, c);
  ref.compute_forces(0.0);
  const test::Forces f0 = test::forces_by_label(ref);
  const double scale = *std::max_element(f0.fx.begin(), f0.fx.end());
  const double margin = 1e-11 * scale;

  SECTION("translation") {
    core::Packing t = q;
    for (auto& v : t.x) v = core::Box::wrap(v + 3.3, t.box.lx);
    for (auto& v : t.y) v = core::Box::wrap(v - 7.1, t.box.ly);
    engine::Simulation s(t, c);
    s.compute_forces(0.0);
    check_same_forces(test::forces_by_label(s), f0, margin);
  }
  SECTION("periodic image shift") {
    core::Packing t = q;
    for (std::size_t k = 0; k < t.size(); k += 3) t.x[k] += t.box.lx * (k % 2 ? 1.0 : -2.0);
    for (std::size_t k = 1; k < t.size(); k += 4) t.y[k] -= t.box.ly;
    engine::Simulation s(t, c);
    s.compute_forces(0.0);
    check_same_forces(test::forces_by_label(s), f0, margin);
  }
  SECTION("relabelling") {
    const std::size_t n = q.size();
    std::vector<std::int32_t> perm(n);  // new label of old particle k
    for (std::size_t k = 0; k < n; ++k) perm[k] = static_cast<std::int32_t>((k * 37 + 11) % n);
    core::Packing t = q;
    for (std::size_t k = 0; k < n; ++k) {
      const auto o = static_cast<std::size_t>(perm[k]);
      t.x[o] = q.x[k], t.y[o] = q.y[k], t.radius[o] = q.radius[k], t.angle[o] = q.angle[k];
      t.vx[o] = q.vx[k], t.vy[o] = q.vy[k], t.omega[o] = q.omega[k];
    }
    for (auto& ct : t.contacts) ct.i = perm[static_cast<std::size_t>(ct.i)], ct.j = perm[static_cast<std::size_t>(ct.j)];
    t.canonicalize_contacts();
    engine::Simulation s(t, c);
    s.compute_forces(0.0);
    const test::Forces f = test::forces_by_label(s);
    test::Forces back = f0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto o = static_cast<std::size_t>(perm[k]);
      back.fx[o] = f0.fx[k], back.fy[o] = f0.fy[k], back.tq[o] = f0.tq[k];
    }
    check_same_forces(f, back, margin);
  }
}

TEST_CASE("energy is conserved without damping", "[engine][property]") {
  const auto law = GENERATE(core::ContactLaw::linear, core::ContactLaw::hertz);
  core::Packing p = test::overlapping_packing(64, 0.86, 5);
  test::random_velocities(p, 0.02, 6);
  const core::ContactParams c = test::contact(law, 0.0, 0.0, 0.0);
  engine::Simulation s(p, c);
  s.compute_forces(0.0);
  const double e0 = kinetic_energy(s) + potential_energy(s.to_packing(), law);
  double worst = 0.0;
  for (int block = 0; block < 100; ++block) {
    engine::run_md(s, 0.02, 200);
    const double e = kinetic_energy(s) + potential_energy(s.to_packing(), law);
    worst = std::max(worst, std::abs(e - e0) / e0);
  }
  // Velocity Verlet: O(dt^2) fluctuation, no secular drift (20,000 steps).
  CHECK(worst < 2e-3);
}

TEST_CASE("particles crossing the periodic boundary many times", "[engine][property]") {
  // Galilean invariance: a uniform drift carrying every disk across the box more than ten
  // times leaves the relative motion unchanged (damped frictional dynamics: dissipative, so
  // rounding differences do not grow).
  core::Packing p = test::overlapping_packing(36, 0.86, 9);
  test::random_velocities(p, 0.02, 10);
  const core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
  core::Packing moving = p;
  const double ux = 5.0, uy = -2.0, dt = 0.02;
  const long steps = 1200;
  for (auto& v : moving.vx) v += ux;
  for (auto& v : moving.vy) v += uy;
  engine::Simulation a(p, c), b(moving, c);
  engine::run_md(a, dt, steps);
  engine::run_md(b, dt, steps);
  const core::Packing pa = a.to_packing(), pb = b.to_packing();
  const double t = dt * static_cast<double>(steps);
  REQUIRE(ux * t > 10.0 * p.box.lx);
  double worst = 0.0;
  for (std::size_t k = 0; k < pa.size(); ++k) {
    const core::Vec2 d = pa.box.minimum_image(pb.x[k] - ux * t - pa.x[k], pb.y[k] - uy * t - pa.y[k]);
    worst = std::max(worst, std::hypot(d.x, d.y));
  }
  CHECK(worst < 1e-9);
  CHECK(b.rebuilds() > 100);
}

TEST_CASE("threaded equals serial bit for bit", "[engine][property]") {
  // Each cell-row block of pairs is summed by one thread in pair order into accumulators no
  // other block writes; reductions use fixed blocks. So the thread count cannot change any bit.
  // 3000 disks give ~7000 pairs: above the threshold where the pair loop runs in parallel.
  core::Packing p = test::overlapping_packing(3000, 0.86, 11);
  test::random_velocities(p, 0.02, 12);
  const core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    engine::Simulation s(p, c);
    engine::run_md(s, 0.05, 100);
    engine::RelaxOptions o;
    o.dt = 0.1;
    o.max_steps = 300;
    o.tol = 1e-12;
    const engine::RelaxReport r = engine::relax(s, o);
    return std::pair{s.to_packing(), r};
  };
  const auto [p1, r1] = run(1);
  const auto [p2, r2] = run(2);
  omp_set_num_threads(1);
  REQUIRE(p1.contacts.size() > 3000);
  CHECK(p1.x == p2.x);
  CHECK(p1.y == p2.y);
  CHECK(p1.angle == p2.angle);
  REQUIRE(p1.contacts.size() == p2.contacts.size());
  bool same = true;
  for (std::size_t k = 0; k < p1.contacts.size(); ++k)
    same = same && p1.contacts[k].fn == p2.contacts[k].fn && p1.contacts[k].ft == p2.contacts[k].ft;
  CHECK(same);
  CHECK(r1.max_force_residual == r2.max_force_residual);
}

TEST_CASE("the packed and the one-at-a-time force loop give the same bits for every law", "[engine][property]") {
  // The force loop exists twice (docs/engine.md, "The force loop"): packed (SIMD lanes) and
  // one pair at a time; the automatic choice times both on the first pair passes. Built without
  // FMA contraction and with the same arithmetic inlined into both, they must agree bit for bit,
  // so the choice (and an automatic run that alternates them) cannot change a run.
  core::Packing p = test::overlapping_packing(2500, 0.86, 31);
  test::random_velocities(p, 0.02, 32);
  for (core::ContactLaw law : {core::ContactLaw::linear, core::ContactLaw::hertz})
    for (double mu : {0.0, 0.5})
      for (double g : {0.0, 0.5}) {
        const core::ContactParams c = test::contact(law, mu, g, 0.5 * g);
        auto run = [&](engine::PairKernel k) {
          engine::SimulationOptions o;
          o.kernel = k;
          engine::Simulation s(p, c, o);
          engine::run_md(s, 0.05, 60);  // past the automatic choice's 26 timed passes
          engine::RelaxOptions ro;
          ro.dt = 0.1, ro.max_steps = 100, ro.tol = 1e-12;
          const engine::RelaxReport r = engine::relax(s, ro);
          return std::tuple{s.to_packing(), r, std::string(s.pair_kernel())};
        };
        const auto [pv, rv, kv] = run(engine::PairKernel::simd);
        const auto [ps, rs, ks] = run(engine::PairKernel::scalar);
        const auto [pa, ra, ka] = run(engine::PairKernel::automatic);
        INFO("law " << core::to_string(law) << ", mu " << mu << ", damping " << g << ", automatic chose " << ka);
        CHECK(kv == "simd");
        CHECK(ks == "scalar");
        CHECK((ka == "simd" || ka == "scalar"));
        REQUIRE(pv.contacts.size() > 2500);
        CHECK(pv.x == ps.x);
        CHECK(pv.y == ps.y);
        CHECK(pv.angle == ps.angle);
        CHECK(pv.x == pa.x);
        CHECK(pv.y == pa.y);
        REQUIRE(pv.contacts.size() == ps.contacts.size());
        bool same = true;
        for (std::size_t k = 0; k < pv.contacts.size(); ++k)
          same = same && pv.contacts[k].fn == ps.contacts[k].fn && pv.contacts[k].ft == ps.contacts[k].ft &&
                 pv.contacts[k].fn == pa.contacts[k].fn && pv.contacts[k].ft == pa.contacts[k].ft;
        CHECK(same);
        CHECK(rv.max_force_residual == rs.max_force_residual);
        CHECK(rv.mean_overlap == ra.mean_overlap);
      }
}

TEST_CASE("tangential histories survive neighbour rebuilds and reordering", "[engine][property]") {
  core::Packing p = test::overlapping_packing(300, 0.87, 13);
  test::random_velocities(p, 0.05, 14);
  const core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
  engine::Simulation s(p, c);
  engine::run_md(s, 0.05, 60);
  s.compute_forces(0.0);
  const test::Forces before = test::forces_by_label(s);
  s.rebuild();  // re-sorts particles and rebuilds the pair list
  s.compute_forces(0.0);
  const test::Forces after = test::forces_by_label(s);
  check_same_forces(after, before, 1e-14);
  double tq = 0.0;
  for (double t : after.tq) tq += std::abs(t);
  CHECK(tq > 0.0);
}

TEST_CASE("the team governor: every step counted, the same bits as one thread", "[engine][property]") {
  // 5000 disks: above the threshold where the particle and pair loops run in parallel, so the
  // governor times the steps and may switch between 1 and 2 threads at any step.
  core::Packing p = test::overlapping_packing(5000, 0.86, 21);
  test::random_velocities(p, 0.02, 22);
  const core::ContactParams c = test::contact(core::ContactLaw::linear, 0.5, 0.5, 0.25);
  auto run = [&](int threads) {
    REQUIRE(engine::set_max_threads(threads) == threads);
    const std::vector<std::int64_t> before = engine::team_steps();
    engine::Simulation s(p, c);
    engine::run_md(s, 0.05, 400);
    std::vector<std::int64_t> after = engine::team_steps();
    std::int64_t counted = 0;
    for (std::size_t t = 1; t < after.size(); ++t) counted += after[t] - (t < before.size() ? before[t] : 0);
    return std::pair{s.to_packing(), counted};
  };
  const auto [p1, n1] = run(1);
  const auto [p2, n2] = run(2);
  engine::set_max_threads(1);
  CHECK(n1 == 0);    // one thread: nothing to choose, nothing timed
  CHECK(n2 == 400);  // every step of the governed loop, whatever team ran it
  CHECK(p1.x == p2.x);
  CHECK(p1.y == p2.y);
  CHECK(p1.angle == p2.angle);
}

TEST_CASE("the thread governor ends a probe of a far slower team after its second step", "[engine][unit]") {
  // Steps whose cost depends on the team, as on a machine where another process keeps one core
  // busy: a two-thread step 20x a one-thread step (sleeps; only the ratio matters, and it stays
  // far above the abort factor 2 on a loaded machine). The first window (16 steps) runs at the
  // maximum, the governor switches to one thread after its first probe, then probes two threads
  // again after 1, 8 and 64 windows: each probe ends after 2 steps (before: 4 steps per probe and
  // waits of 1, 4, 16, 64 windows, 32 two-thread steps in these 2000).
  REQUIRE(engine::set_max_threads(2) == 2);
  const std::vector<std::int64_t> before = engine::team_steps();
  {
    engine::TeamGovernor gov(10000, 10000);
    for (int step = 0; step < 2000; ++step) {
      gov.begin_step();
      const bool two = omp_get_max_threads() == 2;
      std::this_thread::sleep_for(std::chrono::microseconds(two ? 10000 : 500));
      gov.end_step(false);
    }
  }
  const std::vector<std::int64_t> after = engine::team_steps();
  engine::set_max_threads(1);
  const std::int64_t one = after[1] - before[1], two = after[2] - before[2];
  INFO("one-thread steps " << one << ", two-thread steps " << two);
  CHECK(one + two == 2000);
  CHECK(two >= 16 + 2);        // the first window and at least one probe
  CHECK(two <= 16 + 2 * 4);    // every probe ended after 2 steps
  CHECK((two - 16) % 2 == 0);
}
