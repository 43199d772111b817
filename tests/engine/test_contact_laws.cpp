// Contact laws against closed-form two-body physics.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine_test_util.hpp"

using namespace jamkit;

namespace {

std::size_t internal_index(const engine::Simulation& s, int label) {
  for (std::size_t k = 0; k < s.size(); ++k)
    if (s.label[k] == label) return k;
  return s.size();
}

// Two unit disks on the line y = y0 of an lx x ly box, at x = xa and xb.
core::Packing disks_on_a_line(double lx, double ly, double xa, double xb, double y0) {
  core::Packing p;
  p.box = {lx, ly};
  p.x = {xa, xb};
  p.y = {y0, y0};
  p.radius = {1.0, 1.0};
  p.angle = {0.0, 0.0};
  return p;
}

struct Collision {
  double contact_time = 0.0;  // time with fn > 0
  double restitution = 0.0;   // |separation speed| / approach speed
};

// Head-on collision of two disks of radius r (mass r^2) touching at t = 0 with relative
// approach speed v0, integrated with dt until they separate.
Collision collide(core::ContactParams c, double r, double v0, double dt) {
  core::Packing p = test::two_disks(r, r, 2.0 * r);
  p.vx = {0.5 * v0, -0.5 * v0};
  p.vy = {0.0, 0.0};
  p.omega = {0.0, 0.0};
  engine::Simulation s(p, c);
  const std::size_t a = internal_index(s, 0), b = internal_index(s, 1);
  Collision out;
  long in_contact = 0;
  bool touched = false;
  // Velocity Verlet written out here (head-on: no torques), independent of the relaxers.
  s.compute_forces(0.0);
  for (long step = 0; step < 10000000; ++step) {
    for (std::size_t k = 0; k < 2; ++k) {
      s.vx[k] += 0.5 * dt * s.fx[k] * s.inv_mass[k];
      s.ux[k] += dt * s.vx[k];
    }
    s.maybe_rebuild();
    s.compute_forces(dt);
    for (std::size_t k = 0; k < 2; ++k) s.vx[k] += 0.5 * dt * s.fx[k] * s.inv_mass[k];
    if (s.sums().sum_fn > 0.0) {
      ++in_contact;
      touched = true;
    } else if (touched && s.sums().n_contacts == 0) {
      break;
    }
  }
  out.contact_time = static_cast<double>(in_contact) * dt;
  out.restitution = (s.vx[b] - s.vx[a]) / v0;
  return out;
}

}  // namespace

TEST_CASE("linear spring-dashpot head-on collision: contact time and restitution", "[engine][known-answer]") {
  // Relative coordinate xi: m_eff xi'' = -fn, fn = kn xi + m_eff gn xi' (LAMMPS: damping force
  // m_eff gn v_n with v_n = -xi'), so xi'' + gn xi' + w0^2 xi = 0, w0^2 = kn / m_eff, and
  // xi(t) = (v0 / wd) e^{-gn t/2} sin(wd t), wd = sqrt(w0^2 - gn^2/4).
  // Without the clamp fn >= 0 the contact would last pi / wd with e = exp(-gn pi / (2 wd)).
  // With the clamp it ends when fn = 0, i.e. (w0^2 - gn^2/2) sin(wd t) + gn wd cos(wd t) = 0:
  //   t* = (pi - atan(gn wd / (w0^2 - gn^2/2))) / wd,
  //   e  = -xi'(t*) / v0 = e^{-gn t*/2} (gn/2 sin(wd t*) - wd cos(wd t*)) / wd.
  const double r = 1.0, m_eff = 0.5 * r * r, v0 = 0.1, dt = 5e-5;
  for (double gn : {0.0, 0.2, 0.5}) {
    const double w0 = std::sqrt(1.0 / m_eff);
    const double wd = std::sqrt(w0 * w0 - 0.25 * gn * gn);
    const double ts = (std::numbers::pi - std::atan(gn * wd / (w0 * w0 - 0.5 * gn * gn))) / wd;
    const double e = std::exp(-0.5 * gn * ts) * (0.5 * gn * std::sin(wd * ts) - wd * std::cos(wd * ts)) / wd;
    for (double mu : {0.0, 0.5}) {  // head-on: friction must not matter
      const Collision c = collide(test::contact(core::ContactLaw::linear, mu, gn, 0.25), r, v0, dt);
      INFO("gn = " << gn << ", mu = " << mu);
      CHECK(c.contact_time == Approx(ts).epsilon(2e-4));
      CHECK(c.restitution == Approx(e).epsilon(1e-4));
    }
    if (gn == 0.0) {
      CHECK(ts == Approx(std::numbers::pi / w0));
      CHECK(e == Approx(1.0));
    } else {
      CHECK(ts < std::numbers::pi / wd);  // the clamp ends the contact early
      CHECK(e > std::exp(-0.5 * gn * std::numbers::pi / wd));
    }
  }
}

TEST_CASE("Hertz force scaling and contact time", "[engine][known-answer]") {
  // fn = kn sqrt(xi R_eff) xi (LAMMPS gran/hertz/history), R_eff = r1 r2 / (r1 + r2).
  const double r1 = 0.9, r2 = 1.1, reff = r1 * r2 / (r1 + r2);
  for (double xi : {1e-6, 1e-3, 2e-2}) {
    engine::Simulation s(test::two_disks(r1, r2, r1 + r2 - xi), test::contact(core::ContactLaw::hertz, 0.0, 0.0, 0.0));
    s.compute_forces(0.0);
    const double fn = std::sqrt(xi * reff) * xi;
    const std::size_t a = internal_index(s, 0);
    // xi = r1 + r2 - |d| loses about 1e-16 |x| / xi of relative precision to cancellation.
    const double eps = std::max(1e-12, 1e-14 / xi);
    CHECK(s.fx[a] == Approx(-fn).epsilon(eps));  // repulsive: disk 0 pushed in -x
    CHECK(s.fy[a] == Approx(0.0).margin(1e-18));
    const core::Packing out = s.to_packing();
    REQUIRE(out.contacts.size() == 1);
    CHECK(out.contacts[0].fn == Approx(fn).epsilon(eps));
    CHECK(out.contacts[0].overlap == Approx(xi).epsilon(eps));
  }
  // Undamped collision: m_eff xi'' = -K xi^{3/2}, K = kn sqrt(R_eff); energy gives
  // xi_max = (5 m_eff v0^2 / (4 K))^{2/5} and t_c = 2 (xi_max / v0) I with
  // I = int_0^1 (1 - u^{5/2})^{-1/2} du = Gamma(2/5) sqrt(pi) / (5/2 Gamma(9/10)).
  const double r = 1.0, m_eff = 0.5, K = std::sqrt(0.5 * r), v0 = 0.1;
  const double xi_max = std::pow(5.0 * m_eff * v0 * v0 / (4.0 * K), 0.4);
  const double I = std::tgamma(0.4) * std::sqrt(std::numbers::pi) / (2.5 * std::tgamma(0.9));
  const double tc = 2.0 * xi_max / v0 * I;
  const Collision c = collide(test::contact(core::ContactLaw::hertz, 0.5, 0.0, 0.0), r, v0, 1e-4);
  CHECK(c.contact_time == Approx(tc).epsilon(2e-4));
  CHECK(c.restitution == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("tangential spring sticks below mu fn and slides at mu fn", "[engine][known-answer]") {
  // Disk 0 at a fixed overlap xi with disk 1 (n = +x, t = z x n = +y) is driven along +y at
  // speed u. While kt |delta| < mu fn: ft = -kt delta (opposes the motion, force on disk 0
  // along -t); beyond, the spring is truncated and |ft| = mu fn exactly. Torque r ft on both.
  for (double kt_over_kn : {0.5, 1.0}) {
    for (double mu : {0.5, 1e6}) {
      const double xi = 1e-2, u = 1e-3, dt = 0.1;
      engine::Simulation s(test::two_disks(1.0, 1.0, 2.0 - xi),
                           test::contact(core::ContactLaw::linear, mu, 0.0, 0.0, kt_over_kn));
      const std::size_t a = internal_index(s, 0);
      const double kt = kt_over_kn;
      double delta = 0.0;
      bool slid = false;
      for (int step = 0; step < 300; ++step) {
        s.vy[a] = u;
        s.uy[a] += u * dt;
        delta += u * dt;
        s.compute_forces(dt);
        const core::Packing out = s.to_packing();
        REQUIRE(out.contacts.size() == 1);
        const core::Contact& c = out.contacts[0];
        const double ft = c.ft;
        CHECK(ft < 0.0);
        CHECK(s.torque[a] == Approx(1.0 * ft).epsilon(1e-12));
        if (kt * delta < mu * c.fn * (1.0 - 1e-3)) {
          CHECK(ft == Approx(-kt * delta).epsilon(2e-4));  // small rotation of n: O(delta^2)
          CHECK(c.spring == Approx(delta).epsilon(2e-4));
        } else if (kt * delta > mu * c.fn * (1.0 + 1e-3)) {
          slid = true;
          CHECK(std::abs(ft) == Approx(mu * c.fn).epsilon(1e-12));
        }
      }
      CHECK(slid == (mu < 1.0));  // very large mu never slides
    }
  }
}

TEST_CASE("frictionless scene: no tangential force and no rotation", "[engine][unit]") {
  core::Packing p = test::two_disks(1.0, 1.0, 1.99);
  p.vx = {0.0, 0.0};
  p.vy = {0.3, -0.3};
  p.omega = {1.0, 2.0};
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.0, 0.5, 0.25));
  CHECK_FALSE(s.frictional());
  CHECK(s.torque.empty());
  CHECK(s.omega.empty());
  s.compute_forces(0.1);
  const core::Packing out = s.to_packing();
  REQUIRE(out.contacts.size() == 1);
  CHECK(out.contacts[0].ft == 0.0);
  CHECK(out.contacts[0].spring == 0.0);
  CHECK(s.fy[0] == Approx(0.0).margin(1e-18));  // sliding contact, no friction: normal force only
}

TEST_CASE("contacts exactly at touching carry no force", "[engine][unit]") {
  for (auto law : {core::ContactLaw::linear, core::ContactLaw::hertz}) {
    core::Packing p = test::two_disks(1.0, 1.0, 2.0);
    p.vx = {1.0, -1.0};  // approaching: the dashpot must not act before the overlap
    p.vy = {0.0, 0.0};
    engine::Simulation s(p, test::contact(law, 0.5, 0.5, 0.25));
    s.compute_forces(0.1);
    CHECK(s.sums().n_contacts == 0);
    for (std::size_t k = 0; k < 2; ++k) {
      CHECK(s.fx[k] == 0.0);
      CHECK(s.fy[k] == 0.0);
      CHECK(s.torque[k] == 0.0);
    }
    CHECK(s.to_packing().contacts.empty());
  }
}

TEST_CASE("small box falls back to all pairs with the minimum image", "[engine][unit]") {
  // Box of 5 x 5 with r_max = 1: fewer than 3 cells. The pair straddles the boundary.
  const core::Packing p = disks_on_a_line(5.0, 5.0, 0.5, 4.4, 2.0);
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.5, 0.0, 0.0));
  s.compute_forces(0.0);
  const double xi = 2.0 - 1.1;  // minimum-image distance 1.1
  const std::size_t a = internal_index(s, 0);
  CHECK(s.fx[a] == Approx(xi));  // disk 0's neighbour is at -x through the boundary
  CHECK(s.sums().n_contacts == 1);
}

TEST_CASE("displacements far smaller than the ulp of the box coordinate are resolved", "[engine][unit]") {
  // Two disks at x ~ 900 in a 1000 x 1000 box: ulp(900) = 1.1e-13, so a move of 1e-14 stored
  // in an absolute coordinate would be lost. The engine integrates displacements from the
  // last build, so the normal force changes by kn * 1e-14 (to the ~4e-16 rounding of the
  // O(1) pair distance): near jamming (<xi_n> ~ 1e-6) this is what lets the relative residual
  // go below 1e-8 in a large box.
  const core::Packing p = disks_on_a_line(1000.0, 1000.0, 900.0, 901.999, 500.0);
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.5, 0.0, 0.0));
  s.compute_forces(0.0);
  const std::size_t a = internal_index(s, 0), b = internal_index(s, 1);
  const double f0 = s.fx[a];  // -fn: disk 0 pushed in -x
  const double delta = 1e-14;
  CHECK(900.0 + delta == 900.0);  // what an absolute coordinate would do
  s.ux[b] -= delta;               // disk 1 moves towards disk 0: overlap grows by delta
  s.compute_forces(0.0);
  CHECK(f0 - s.fx[a] == Approx(delta).epsilon(0.1));
}
