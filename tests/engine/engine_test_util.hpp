// Small builders shared by the engine tests.
#pragma once

#include <cmath>
#include <vector>

#include "jamkit/core/random.hpp"
#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/placement.hpp"
#include "jamkit/engine/relax.hpp"
#include "jamkit/engine/simulation.hpp"

namespace jamkit::test {

// Two disks on the x axis in a large periodic box (>= 3 cells: the cell-list path).
inline core::Packing two_disks(double r1, double r2, double distance, double box = 30.0) {
  core::Packing p;
  p.box = {box, box};
  p.x = {10.0, 10.0 + distance};
  p.y = {12.0, 12.0};
  p.radius = {r1, r2};
  p.angle = {0.0, 0.0};
  return p;
}

inline core::ContactParams contact(core::ContactLaw law, double mu, double gn, double gt, double kt_over_kn = 0.5) {
  core::ContactParams c;
  c.law = law;
  c.kn = 1.0;
  c.kt_over_kn = kt_over_kn;
  c.friction = mu;
  c.damping_normal = gn;
  c.damping_tangential = gt;
  return c;
}

// A random packing of n disks compressed to phi with overlaps (not relaxed), seeded.
inline core::Packing overlapping_packing(int n, double phi, std::uint64_t seed, double rmin = 0.8, double rmax = 1.2) {
  core::Scene s;
  s.system.n_particles = n;
  s.system.seed = seed;
  s.system.radius_min = rmin;
  s.system.radius_max = rmax;
  s.system.initial_packing_fraction = 0.4;
  core::Packing p = engine::random_placement(s);
  const double f = std::sqrt(p.packing_fraction() / phi);
  p.box.lx *= f, p.box.ly *= f;
  for (auto& v : p.x) v *= f;
  for (auto& v : p.y) v *= f;
  return p;
}

// Random velocities and spins in [-a, a), seeded.
inline void random_velocities(core::Packing& p, double a, std::uint64_t seed) {
  core::SplitMix64 rng{seed};
  const std::size_t n = p.size();
  p.vx.resize(n), p.vy.resize(n), p.omega.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    p.vx[k] = a * (2.0 * rng.uniform() - 1.0);
    p.vy[k] = a * (2.0 * rng.uniform() - 1.0);
    p.omega[k] = a * (2.0 * rng.uniform() - 1.0);
  }
}

// Per-particle forces and torques in original labels.
struct Forces {
  std::vector<double> fx, fy, tq;
};
inline Forces forces_by_label(const engine::Simulation& s) {
  Forces f;
  const std::size_t n = s.size();
  f.fx.resize(n), f.fy.resize(n), f.tq.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto o = static_cast<std::size_t>(s.label[k]);
    f.fx[o] = s.fx[k];
    f.fy[o] = s.fy[k];
    if (s.frictional()) f.tq[o] = s.torque[k];
  }
  return f;
}

}  // namespace jamkit::test
