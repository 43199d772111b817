// Physics properties over every contact-law combination (linear / Hertz x friction /
// frictionless x damping on / off): the elastic force is minus the gradient of the elastic
// energy, damped dynamics never gains energy, and an oblique impact ends with the tangential
// restitution and spin of the closed form (docs/engine.md, Contact laws).
#include <catch2/catch.hpp>

#include <cmath>

#include "engine_test_util.hpp"

using namespace jamkit;

namespace {

struct Combination {
  core::ContactLaw law;
  double mu, gn, gt;
};

// The elastic energy of a packing's contacts: linear kn xi^2 / 2 = fn xi / 2; Hertz
// (2/5) kn sqrt(R_eff) xi^{5/2} = (2/5) fn xi, with fn the stored elastic part.
double elastic_energy(const core::Packing& p, core::ContactLaw law) {
  double e = 0.0;
  for (const auto& c : p.contacts) e += (law == core::ContactLaw::linear ? 0.5 : 0.4) * c.fn * c.overlap;
  return e;
}

double elastic_energy_at(core::Packing p, const core::ContactParams& c) {
  p.vx.clear(), p.vy.clear(), p.omega.clear();
  engine::Simulation s(p, c);
  s.compute_forces(0.0);
  return elastic_energy(s.to_packing(), c.law);
}

std::string name(const Combination& k) {
  return std::string(k.law == core::ContactLaw::linear ? "linear" : "hertz") + (k.mu > 0.0 ? " friction" : " frictionless") +
         (k.gn > 0.0 ? " damped" : " undamped");
}

std::vector<Combination> all_combinations() {
  std::vector<Combination> out;
  for (auto law : {core::ContactLaw::linear, core::ContactLaw::hertz})
    for (double mu : {0.0, 0.5})
      for (bool damped : {false, true}) out.push_back({law, mu, damped ? 0.5 : 0.0, damped ? 0.25 : 0.0});
  return out;
}

}  // namespace

TEST_CASE("every law: the force is minus the gradient of the elastic energy (central differences)", "[engine][property]") {
  // At rest and with fresh tangential histories the force of every combination is the elastic
  // normal force (the dashpot sees no velocity, the spring no slip): a potential force.
  const core::Packing p0 = test::overlapping_packing(24, 0.88, 11);
  for (const Combination& k : all_combinations()) {
    INFO(name(k));
    const core::ContactParams c = test::contact(k.law, k.mu, k.gn, k.gt);
    engine::Simulation s(p0, c);
    s.compute_forces(0.0);
    REQUIRE(s.sums().n_contacts > 10);
    const test::Forces f = test::forces_by_label(s);
    const double h = 1e-6;
    for (std::size_t d = 0; d < p0.size(); d += 3) {
      for (int axis = 0; axis < 2; ++axis) {
        core::Packing plus = p0, minus = p0;
        (axis == 0 ? plus.x : plus.y)[d] += h;
        (axis == 0 ? minus.x : minus.y)[d] -= h;
        const double grad = (elastic_energy_at(plus, c) - elastic_energy_at(minus, c)) / (2.0 * h);
        const double force = axis == 0 ? f.fx[d] : f.fy[d];
        CHECK(force == Approx(-grad).epsilon(1e-5).margin(1e-9));
      }
      CHECK(f.tq[d] == 0.0);
    }
  }
}

TEST_CASE("every damped law: the total energy never rises", "[engine][property]") {
  // Energy: kinetic (translation and rotation) + elastic normal + the linear tangential
  // spring kt s^2 / 2. The Hertz tangential spring is incremental (its stiffness follows the
  // overlap, docs/engine.md) and has no potential, so Hertz with friction is checked for the
  // part that has one only when frictionless. Velocity Verlet fluctuates by O(dt^2): the
  // tolerance is 1e-4 of the initial energy per block of 100 steps.
  for (const Combination& k : all_combinations()) {
    if (k.gn == 0.0) continue;
    if (k.law == core::ContactLaw::hertz && k.mu > 0.0) continue;  // no potential of the spring
    INFO(name(k));
    core::Packing p = test::overlapping_packing(64, 0.86, 5);
    test::random_velocities(p, 0.02, 6);
    const core::ContactParams c = test::contact(k.law, k.mu, k.gn, k.gt);
    engine::Simulation s(p, c);
    s.compute_forces(0.0);
    const double kt = c.kn * c.kt_over_kn;
    auto energy = [&] {
      double e = 0.0;
      for (std::size_t q = 0; q < s.size(); ++q) {
        e += 0.5 * (s.vx[q] * s.vx[q] + s.vy[q] * s.vy[q]) / s.inv_mass[q];
        if (s.frictional()) e += 0.5 * s.omega[q] * s.omega[q] / s.inv_inertia[q];
      }
      const core::Packing now = s.to_packing();
      e += elastic_energy(now, k.law);
      if (k.mu > 0.0)
        for (const auto& ct : now.contacts) e += 0.5 * kt * ct.spring * ct.spring;
      return e;
    };
    const double e0 = energy();
    double last = e0;
    for (int block = 0; block < 100; ++block) {
      engine::run_md(s, 0.005, 100);
      const double e = energy();
      CHECK(e <= last + 1e-4 * e0);
      last = e;
    }
    CHECK(last < 0.5 * e0);  // and it does dissipate
  }
}

TEST_CASE("oblique impact in gross sliding: tangential restitution and spin of the closed form", "[engine][known-answer]") {
  // Two unit disks (m = 1, I = 1/2) touching along x, approaching at v0 with opposite
  // tangential velocities: slip w0 = -(v_j - v_i).t = 1. If the contact slides throughout,
  // the tangential impulse is mu J_n with J_n = m_eff (1 + e_n) v0 (m_eff = 1/2), and each disk
  // gets dv_t = mu J_n / m and domega = mu J_n r / I; the slip changes by 2 mu J_n / m from the
  // translations and 2 mu J_n r^2 / I = 4 mu J_n / m from the spins:
  //   e_t = w_end / w0 = 1 - 6 mu J_n / (m w0),  |omega| = 2 mu J_n,  omega_i = omega_j.
  // Sliding throughout needs 6 mu J_n < w0 and kt w0 > mu kn v0 (the spring outruns the cap).
  // The closed form takes the contact normal as fixed: the disks slide past each other by
  // w0 t_c during the contact (t_c ~ 2 linear, ~ 12 Hertz at this v0), 0.2% and 1% of a radius
  // here, hence the tolerance.
  const double v0 = 4e-4, w0 = 1e-3, mu = 0.1;
  for (auto law : {core::ContactLaw::linear, core::ContactLaw::hertz}) {
    for (double gt : {0.0, 0.25}) {  // the tangential dashpot does not matter while sliding
      INFO((law == core::ContactLaw::linear ? "linear" : "hertz") << ", gt = " << gt);
      core::Packing p = test::two_disks(1.0, 1.0, 2.0);
      p.vx = {0.5 * v0, -0.5 * v0};
      p.vy = {0.5 * w0, -0.5 * w0};
      p.omega = {0.0, 0.0};
      engine::Simulation s(p, test::contact(law, mu, 0.0, gt));
      s.compute_forces(0.0);
      bool touched = false;
      for (int block = 0; block < 200000; ++block) {
        engine::run_md(s, 1e-3, 10);
        if (s.sums().n_contacts > 0) touched = true;
        else if (touched) break;
      }
      REQUIRE(touched);
      const core::Packing out = s.to_packing();
      REQUIRE(out.contacts.empty());
      // Labels 0 and 1 by position (to_packing restores the original order).
      const double jn = 0.5 * 2.0 * v0;  // e_n = 1 without normal damping
      const double slip_end = -(out.vy[1] - out.vy[0]) + out.omega[0] + out.omega[1];
      CHECK(out.vx[1] - out.vx[0] == Approx(v0).epsilon(2e-2));  // normal restitution 1 (x is the normal to 1-2%)
      CHECK(slip_end / w0 == Approx(1.0 - 6.0 * mu * jn / w0).epsilon(1e-2));
      CHECK(std::abs(out.omega[0]) == Approx(2.0 * mu * jn).epsilon(2e-2));
      CHECK(out.omega[0] == Approx(out.omega[1]).epsilon(1e-6));
      CHECK(std::abs(out.vy[0]) == Approx(0.5 * w0 - mu * jn).epsilon(1e-2));
    }
  }
}
