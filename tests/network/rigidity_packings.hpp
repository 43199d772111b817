// Hand-made packings with known equilibrium matrices, shared by the rigidity tests and
// bench/bench_rigidity.cpp. Forces are in units of kn rbar (kn = 1): fn = overlap.
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::test {

// Periodic triangular lattice of nx x ny equal disks (radius 1, ny even) under isotropic
// compression: spacing a = 2 - overlap, every contact carries fn = overlap and ft = 0. Each
// disk's six neighbours sit at opposite pairs, so every force and torque cancels exactly.
// Contacts (i < j) sorted: 3 per disk, z = 6.
inline core::Packing triangular_lattice(int nx, int ny, double overlap, double mu = 0.5) {
  core::Packing p;
  const double a = 2.0 - overlap;
  p.box = {nx * a, ny * a * std::sqrt(3.0) / 2.0};
  const auto id = [&](int i, int j) { return ((j + ny) % ny) * nx + ((i + nx) % nx); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      p.x.push_back((i + 0.5 * (j % 2)) * a);
      p.y.push_back(j * a * std::sqrt(3.0) / 2.0);
    }
  p.radius.assign(p.x.size(), 1.0);
  p.angle.assign(p.x.size(), 0.0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int k = id(i, j);
      // Right neighbour and the two above (which two depends on the row's parity).
      const int up_left = j % 2 == 0 ? id(i - 1, j + 1) : id(i, j + 1);
      const int up_right = j % 2 == 0 ? id(i, j + 1) : id(i + 1, j + 1);
      for (int q : {id(i + 1, j), up_left, up_right})
        p.contacts.push_back({.i = std::min(k, q), .j = std::max(k, q), .fn = overlap, .ft = 0.0, .overlap = overlap});
    }
  p.friction = mu;
  p.update_contact_geometry();
  p.canonicalize_contacts();
  return p;
}

// Periodic kagome lattice (z = 4) of 3 nx ny equal disks (ny even), bond length 2 - overlap,
// every contact fn = overlap, ft = 0: each disk's four neighbours form two opposite pairs, so
// forces and torques cancel exactly. Unit cell origin (2b i + b (j mod 2), sqrt(3) b j), sites
// at 0, (b, 0), (b/2, sqrt(3) b/2); contacts found by distance (cell grid).
inline core::Packing kagome_lattice(int nx, int ny, double overlap, double mu = 0.5) {
  core::Packing p;
  const double b = 2.0 - overlap, h = std::sqrt(3.0) * b;
  p.box = {2.0 * b * nx, h * ny};
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double ox = 2.0 * b * i + b * (j % 2), oy = h * j;
      for (auto [sx, sy] : {std::pair{0.0, 0.0}, {b, 0.0}, {0.5 * b, 0.5 * h}}) {
        p.x.push_back(core::Box::wrap(ox + sx, p.box.lx));
        p.y.push_back(core::Box::wrap(oy + sy, p.box.ly));
      }
    }
  const std::size_t n = p.x.size();
  p.radius.assign(n, 1.0);
  p.angle.assign(n, 0.0);
  // Grid of cells of side >= b: neighbours are in the 3 x 3 block around a disk's cell.
  const int gx = std::max(1, static_cast<int>(p.box.lx / (1.01 * b))), gy = std::max(1, static_cast<int>(p.box.ly / (1.01 * b)));
  std::vector<std::vector<int>> cell(static_cast<std::size_t>(gx * gy));
  auto cell_of = [&](std::size_t k) {
    const int cx = std::min(gx - 1, static_cast<int>(p.x[k] / p.box.lx * gx));
    const int cy = std::min(gy - 1, static_cast<int>(p.y[k] / p.box.ly * gy));
    return std::pair{cx, cy};
  };
  for (std::size_t k = 0; k < n; ++k) {
    const auto [cx, cy] = cell_of(k);
    cell[static_cast<std::size_t>(cy * gx + cx)].push_back(static_cast<int>(k));
  }
  for (std::size_t k = 0; k < n; ++k) {
    const auto [cx, cy] = cell_of(k);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        for (int q : cell[static_cast<std::size_t>(((cy + dy + gy) % gy) * gx + (cx + dx + gx) % gx)]) {
          if (q <= static_cast<int>(k)) continue;
          const auto d = p.box.minimum_image(p.x[static_cast<std::size_t>(q)] - p.x[k], p.y[static_cast<std::size_t>(q)] - p.y[k]);
          if (std::abs(std::hypot(d.x, d.y) - b) < 1e-6 * b)
            p.contacts.push_back({.i = static_cast<std::int32_t>(k), .j = q, .fn = overlap, .ft = 0.0, .overlap = overlap});
        }
  }
  p.friction = mu;
  p.update_contact_geometry();
  p.canonicalize_contacts();
  return p;
}

// Two unit disks at (5, 5) and (6.9, 5) in a 20 x 20 box touching once (overlap 0.1, normal
// (1, 0)): the smallest contact network; both disks are rattlers under the default rules.
inline core::Packing touching_pair(double fn, double ft, double mu = 0.5) {
  core::Packing p;
  p.box = {20.0, 20.0};
  p.x = {5.0, 6.9};
  p.y = {5.0, 5.0};
  p.radius = {1.0, 1.0};
  p.angle = {0.0, 0.0};
  p.contacts.push_back({.i = 0, .j = 1, .fn = fn, .ft = ft});
  p.friction = mu;
  return p;
}

// n equal disks in a row along x that closes through the periodic boundary (a ring): each has
// two contacts, all carrying fn. The box is tall enough that nothing touches in y.
inline core::Packing periodic_ring(int n, double overlap, double mu = 0.0) {
  core::Packing p;
  const double a = 2.0 - overlap;
  p.box = {n * a, 10.0};
  for (int k = 0; k < n; ++k) {
    p.x.push_back(k * a + 0.5);
    p.y.push_back(5.0);
  }
  p.radius.assign(static_cast<std::size_t>(n), 1.0);
  p.angle.assign(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < n; ++k) {
    const int q = (k + 1) % n;
    p.contacts.push_back({.i = std::min(k, q), .j = std::max(k, q), .fn = overlap, .ft = 0.0, .overlap = overlap});
  }
  p.friction = mu;
  p.update_contact_geometry();
  p.canonicalize_contacts();
  return p;
}

// Random disks in a periodic box (seeded, deterministic): every overlapping pair is a contact
// with a random positive fn and a random ft; forces are not balanced (for rank tests only).
inline core::Packing random_packing(int n, std::uint64_t seed, double packing_fraction = 0.9) {
  std::uint64_t s = seed;
  auto next = [&s] {  // splitmix64 mapped to [0, 1)
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  core::Packing p;
  double area = 0.0;
  for (int k = 0; k < n; ++k) {
    p.radius.push_back(0.8 + 0.4 * next());
    area += M_PI * p.radius.back() * p.radius.back();
  }
  const double l = std::sqrt(area / packing_fraction);
  p.box = {l, l};
  for (int k = 0; k < n; ++k) {
    p.x.push_back(next() * l);
    p.y.push_back(next() * l);
  }
  p.angle.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const auto d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
      if (std::hypot(d.x, d.y) < p.radius[i] + p.radius[j])
        p.contacts.push_back({.i = i, .j = j, .fn = 0.1 + next(), .ft = 0.2 * (next() - 0.5)});
    }
  p.friction = 0.5;
  p.update_contact_geometry();
  return p;
}

}  // namespace jamkit::test

#include "jamkit/network/rattlers.hpp"
#include "jamkit/network/rigidity.hpp"
#include "jamkit/solvers/sparse_least_squares.hpp"

namespace jamkit::test {

// Replaces the packing's forces by their orthogonal projection onto the null space of the
// frictional equilibrium matrix, f = f0 - A^T y with y = argmin |A^T y - f0| (SPQR), so that
// A f = 0 to rounding: a balanced state close to the given one (fn stays positive when the
// given state is nearly balanced). Returns |f - f0| / |f0|.
inline double balance_forces(core::Packing& p) {
  network::RattlerOptions none;
  none.min_contacts = 0;
  const auto rat = network::find_rattlers(p, none);
  const auto m = network::build_equilibrium_matrix(p, rat, network::EquilibriumVariant::frictional);
  const auto ls = solvers::solve_sparse_least_squares(m.a.transpose(), m.forces, {});
  const std::vector<double> aty = m.a.multiply_transpose(ls.x);
  double change = 0.0, norm = 0.0;
  for (std::size_t col = 0; col < m.column_contact.size(); ++col) {
    auto& c = p.contacts[static_cast<std::size_t>(m.column_contact[col])];
    (m.column_kind[col] == 'n' ? c.fn : c.ft) -= aty[col];
    change += aty[col] * aty[col];
    norm += m.forces[col] * m.forces[col];
  }
  return std::sqrt(change / norm);
}

// A packing with each disk displaced by up to `amplitude` (seeded), forces then balanced.
inline core::Packing perturbed(core::Packing p, double overlap, double amplitude, std::uint64_t seed) {
  std::uint64_t s = seed;
  auto next = [&s] {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53 - 0.5;
  };
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.x[k] = core::Box::wrap(p.x[k] + 2.0 * amplitude * next(), p.box.lx);
    p.y[k] = core::Box::wrap(p.y[k] + 2.0 * amplitude * next(), p.box.ly);
  }
  p.update_contact_geometry();
  for (auto& c : p.contacts) c.fn = overlap, c.ft = 0.0;  // the unperturbed state, then balanced
  balance_forces(p);
  return p;
}

inline core::Packing perturbed_lattice(int nx, int ny, double overlap, double amplitude, std::uint64_t seed,
                                       double mu = 0.5) {
  return perturbed(triangular_lattice(nx, ny, overlap, mu), overlap, amplitude, seed);
}

}  // namespace jamkit::test
