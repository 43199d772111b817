// Stress and fabric tensors (docs/analysis.md, "Stress and fabric"): closed forms on lattices
// and a ring, and the pressure against the virial written out independently.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamkit/network/analysis.hpp"
#include "jamkit/network/stress.hpp"
#include "network/packings.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;

namespace {
network::StressFabric stress_of(const core::Packing& p, double mu, int rattler_min = 0) {
  network::NetworkOptions o;
  o.friction = mu;
  o.rattler_min_contacts = rattler_min;
  return network::stress_fabric(network::build_force_network(p, o));
}
}  // namespace

TEST_CASE("triangular lattice: isotropic stress p = sqrt(3) f / a, isotropic fabric", "[unit][known-answer]") {
  // Spacing a, every contact fn = f along one of three directions 60 degrees apart: 3N contacts,
  // sum of n n over the three directions = (3/2) I, area per disk (sqrt(3)/2) a^2, so
  // sigma = (N / A) a f (3/2) I = sqrt(3) f / a I.
  const double overlap = 1e-2, a = 2.0 - overlap, f = overlap;
  const auto p = test::triangular_lattice(6, 6, overlap);
  const auto s = stress_of(p, 0.5);
  CHECK(s.n_stress_contacts == 108);
  CHECK(s.xx == Approx(std::sqrt(3.0) * f / a).epsilon(1e-12));
  CHECK(s.yy == Approx(std::sqrt(3.0) * f / a).epsilon(1e-12));
  CHECK(s.xy == Approx(0.0).margin(1e-15));
  CHECK(s.yx == Approx(0.0).margin(1e-15));
  CHECK(s.pressure == Approx(std::sqrt(3.0) * f / a).epsilon(1e-12));
  CHECK(s.shear_stress == Approx(0.0).margin(1e-15));
  CHECK(s.fabric_xx == Approx(0.5).epsilon(1e-12));
  CHECK(s.fabric_yy == Approx(0.5).epsilon(1e-12));
  CHECK(s.fabric_xy == Approx(0.0).margin(1e-15));
  CHECK(s.fabric_anisotropy == Approx(0.0).margin(1e-12));
  // The analysis carries the same numbers.
  network::NetworkOptions o;
  o.friction = 0.5;
  const auto r = network::analyze(p, network::AnalysisOptions{}, o);
  CHECK(r.stress.pressure == s.pressure);
}

TEST_CASE("periodic ring along x: uniaxial stress and fabric anisotropy 2", "[unit][known-answer]") {
  // n disks spaced a along x in an (n a) x 10 box, each contact fn = f along x:
  // sigma_xx = n a f / (n a 10) = f / 10, everything else 0; fabric xx = 1, a = 2.
  const double overlap = 0.05, f = overlap;
  const auto p = test::periodic_ring(5, overlap, 0.0);
  const auto s = stress_of(p, 0.0, 2);  // each disk has 2 contacts: no rattler under rule 2
  CHECK(s.xx == Approx(f / 10.0).epsilon(1e-12));
  CHECK(s.yy == Approx(0.0).margin(1e-15));
  CHECK(s.pressure == Approx(f / 20.0).epsilon(1e-12));
  CHECK(s.shear_stress == Approx(f / 20.0).epsilon(1e-12));
  CHECK(s.fabric_xx == Approx(1.0));
  CHECK(s.fabric_yy == Approx(0.0).margin(1e-15));
  CHECK(s.fabric_anisotropy == Approx(2.0));
  CHECK(s.fabric_angle == Approx(0.0).margin(1e-15));
}

TEST_CASE("one contact: signs of the tangential force in the stress tensor", "[unit][known-answer]") {
  // Disks at (5, 5) and (6.9, 5) in a 20 x 20 box: d = (1.9, 0), n = (1, 0), t = (0, 1). Force on
  // j = fn n - ft t = (fn, -ft): sigma_xx = 1.9 fn / 400, sigma_xy = d_x F_y / A = -1.9 ft / 400,
  // sigma_yx = d_y F_x / A = 0, sigma_yy = 0.
  const auto p = test::touching_pair(0.1, 0.02);
  const auto s = stress_of(p, 0.5);
  CHECK(s.xx == Approx(1.9 * 0.1 / 400.0));
  CHECK(s.xy == Approx(-1.9 * 0.02 / 400.0));
  CHECK(s.yx == 0.0);
  CHECK(s.yy == 0.0);
  CHECK(std::isnan(s.fabric_xx));  // both disks are rattlers: no network contact, no fabric
}

TEST_CASE("pressure equals the virial computed independently, across the periodic boundary", "[property]") {
  // Virial: p = -(1 / 2A) sum_c r_ij . F_ij with r_ij = x_j - x_i (the stored branch vector,
  // minimum image) and F_ij = -fn n + ft t the force on i from j; only fn contributes
  // (r_ij is along n), so p = (1 / 2A) sum |r_ij| fn. The antisymmetric part:
  // sigma_xy - sigma_yx = (1/A) sum d x F = -(1/A) sum |d| ft.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto p = test::disordered_packing(8, 10, 0.5, seed);
    const double area = p.box.lx * p.box.ly;
    double virial = 0.0, torque_sum = 0.0, trace_check = 0.0;
    bool crosses = false;
    for (const auto& c : p.contacts) {
      const double len = std::hypot(c.branch_x, c.branch_y);
      const double nx = c.branch_x / len, ny = c.branch_y / len;
      const double fix = -c.fn * nx + c.ft * -ny, fiy = -c.fn * ny + c.ft * nx;  // force on i
      virial += c.branch_x * fix + c.branch_y * fiy;
      trace_check += len * c.fn;
      torque_sum += len * c.ft;
      const double dx = p.x[static_cast<std::size_t>(c.j)] - p.x[static_cast<std::size_t>(c.i)];
      crosses = crosses || std::abs(dx - c.branch_x) > 1.0;
    }
    REQUIRE(crosses);  // some contacts go through the boundary
    virial *= -1.0 / (2.0 * area);
    const auto s = stress_of(p, 0.5);
    CHECK(s.pressure > 0.0);
    CHECK(s.pressure == Approx(virial).epsilon(1e-12));
    CHECK(s.pressure == Approx(trace_check / (2.0 * area)).epsilon(1e-12));
    CHECK(s.xy - s.yx == Approx(-torque_sum / area).epsilon(1e-10));
    CHECK(s.fabric_xx + s.fabric_yy == Approx(1.0));
    CHECK(s.fabric_anisotropy >= 0.0);
  }
}
