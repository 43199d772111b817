// Collective modes of a compressed ring of disks with closed-form frequencies: they test the
// tangential spring, the slip rate's spin terms, the torque lever arm, the moment of inertia
// I = m r^2 / 2, the tangential dashpot and the geometric (buckling) term of the normal force,
// through the public API only (Simulation from a Packing, run_md, to_packing).
#include <catch2/catch.hpp>

#include <cmath>

#include "engine_test_util.hpp"

using namespace jamkit;

namespace {

// Four equal disks (r = 1, m = r^2 = 1) on a line along x through a periodic box of length
// 4 a, a = 2r - xi: every disk overlaps both neighbours by xi, all normal forces are equal and
// the ring is in equilibrium. Contact (k, k+1) has n = +x, t = z x n = +y.
constexpr int kDisks = 4;
constexpr double kOverlap = 0.01;

core::Packing ring() {
  const double a = 2.0 - kOverlap;
  core::Packing p;
  p.box = {kDisks * a, 30.0};
  for (int k = 0; k < kDisks; ++k) {
    p.x.push_back(0.5 * a + k * a);
    p.y.push_back(15.0);
    p.radius.push_back(1.0);
    p.angle.push_back(0.0);
  }
  p.vx.assign(kDisks, 0.0), p.vy.assign(kDisks, 0.0), p.omega.assign(kDisks, 0.0);
  return p;
}

}  // namespace

TEST_CASE("rotational mode of a compressed ring: frequency from kt and I = m r^2 / 2", "[engine][known-answer]") {
  // Every disk spins with the same theta. Slip of contact (k, k+1): s = r theta_k + r theta_{k+1}
  // = 2 r theta, ft = -kt s - m_eff gt ds/dt, the same on every contact, so the y forces cancel
  // (ft_k - ft_{k-1} = 0) and the torque is tau = r (ft_k + ft_{k-1}) = -4 r^2 (kt theta +
  // m_eff gt theta'). With I = m r^2 / 2 and m_eff = m / 2:
  //   theta'' + 4 gt theta' + (8 kt / m) theta = 0,
  // so omega(t) = w0 e^{-2 gt t} (cos(W t) - (2 gt / W) sin(W t)), W = sqrt(8 kt / m - 4 gt^2).
  // (With I = m r^2, or the spin terms of the slip of opposite sign, W would differ by sqrt 2 or
  // there would be no oscillation at all.) Amplitude: |ft| <= 2 kt r w0 / W = 5e-4 < mu fn = 5e-3,
  // so the contacts stick.
  const double kt = GENERATE(0.5, 1.0);
  const double gt = GENERATE(0.0, 0.25);
  const double w0 = 1e-3, dt = 1e-3, m = 1.0;
  core::Packing p = ring();
  p.omega.assign(kDisks, w0);
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, 0.5, 0.5, gt, kt));
  const double W = std::sqrt(8.0 * kt / m - 4.0 * gt * gt);
  INFO("kt = " << kt << ", gt = " << gt);
  double worst = 0.0, worst_v = 0.0;
  const int chunk = 25;
  for (int c = 1; c <= 4000; ++c) {  // t up to 100: 30 periods or more
    engine::run_md(s, dt, chunk);
    const double t = c * chunk * dt;
    const double expect = w0 * std::exp(-2.0 * gt * t) * (std::cos(W * t) - 2.0 * gt / W * std::sin(W * t));
    const core::Packing q = s.to_packing();
    for (int k = 0; k < kDisks; ++k) {
      worst = std::max(worst, std::abs(q.omega[k] - expect));
      worst_v = std::max(worst_v, std::hypot(q.vx[k], q.vy[k]));
    }
  }
  // Velocity Verlet's phase error of an undamped oscillator: (W dt)^2 W t / 24 (3e-5 of w0 at
  // kt = 0.5, t = 100). With the dashpot the velocity-dependent force makes the scheme first
  // order in dt (4e-4 of w0 here, halving with dt).
  const double t_end = 4000 * chunk * dt;
  const double verlet = (W * dt) * (W * dt) * W * t_end / 24.0;
  CHECK(worst < (gt == 0.0 ? 2.0 * verlet : 1e-3) * w0);
  CHECK(worst_v < 1e-12);  // the mode moves no centre
}

TEST_CASE("transverse mode of a compressed ring: tangential stiffness minus the buckling term", "[engine][known-answer]") {
  // Disks displaced alternately along y, u_k = (-1)^k U (no spin). Contact (k, k+1): slip
  // s = -(u_{k+1} - u_k) = 2 (-1)^k U, ft = -kt s; its normal n = (a, u_{k+1} - u_k)/|d| turns,
  // so -fn n has a y part -fn (u_{k+1} - u_k)/a. Summing both contacts of disk k:
  //   m U'' = -4 (kt - fn / a) U,   fn = kn xi, a = 2r - xi,
  // torques cancel (r (ft_k + ft_{k-1}) = 0). The compressive force softens the mode (the
  // buckling term, here 1% of kt); without friction the ring is unstable with growth rate
  // L = sqrt(4 fn / (a m)): u'(t) = v0 cosh(L t). Amplitudes <= 6e-4: second-order terms < 1e-6.
  const double mu = GENERATE(0.5, 0.0);
  const double v0 = 1e-5, dt = 2e-3, m = 1.0, kt = 0.5;
  const double fn = kOverlap, a = 2.0 - kOverlap;
  core::Packing p = ring();
  for (int k = 0; k < kDisks; ++k) p.vy[k] = (k % 2 == 0 ? 1.0 : -1.0) * v0;
  engine::Simulation s(p, test::contact(core::ContactLaw::linear, mu, 0.0, 0.0, kt));
  INFO("mu = " << mu);
  const double W2 = mu > 0.0 ? 4.0 * (kt - fn / a) / m : -4.0 * fn / (a * m);
  const double W = std::sqrt(std::abs(W2));
  double worst = 0.0, worst_spin = 0.0, worst_vx = 0.0;
  const int chunk = 25;
  const int chunks = mu > 0.0 ? 600 : 400;  // t = 30 (about 7 periods) or t = 20 (cosh(2.84) = 8.6)
  for (int c = 1; c <= chunks; ++c) {
    engine::run_md(s, dt, chunk);
    const double t = c * chunk * dt;
    const double expect = v0 * (mu > 0.0 ? std::cos(W * t) : std::cosh(W * t));
    const core::Packing q = s.to_packing();
    for (int k = 0; k < kDisks; ++k) {
      worst = std::max(worst, std::abs((k % 2 == 0 ? 1.0 : -1.0) * q.vy[k] - expect));
      worst_vx = std::max(worst_vx, std::abs(q.vx[k]));
      if (mu > 0.0) worst_spin = std::max(worst_spin, std::abs(q.omega[k]));
    }
  }
  // The buckling term shifts the friction mode's phase by 0.2 rad over the run, far above this.
  CHECK(worst < 2e-3 * v0 * (mu > 0.0 ? 1.0 : 8.6));
  CHECK(worst_vx < 1e-6 * v0);
  CHECK(worst_spin < 1e-9);
  if (mu > 0.0) {
    // Sanity of the test itself: without the buckling term the prediction is off by much more.
    const double t = chunks * chunk * dt;
    const double naive = v0 * std::cos(std::sqrt(4.0 * kt / m) * t);
    CHECK(std::abs(naive - v0 * std::cos(W * t)) > 20.0 * 2e-3 * v0);
  }
}
