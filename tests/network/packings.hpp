// Hand-made packings for the network tests: lattice patches in periodic boxes and a seeded
// disordered packing, with contacts found from the geometry (minimum image).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "jamkit/core/packing.hpp"

namespace jamkit::test {

// Adds every pair closer than r_i + r_j + slack (minimum image) as a contact with fn = 1, ft = 0.
inline void add_geometric_contacts(core::Packing& p, double slack = 1e-9) {
  p.contacts.clear();
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const core::Vec2 d = p.box.minimum_image(p.x[b] - p.x[a], p.y[b] - p.y[a]);
      const double len = std::hypot(d.x, d.y);
      if (len < p.radius[a] + p.radius[b] + slack) {
        core::Contact c;
        c.i = static_cast<std::int32_t>(a), c.j = static_cast<std::int32_t>(b);
        c.fn = 1.0;
        c.branch_x = d.x, c.branch_y = d.y;
        c.overlap = p.radius[a] + p.radius[b] - len;
        p.contacts.push_back(c);
      }
    }
}

// n x n unit disks on a square lattice of spacing 2 in a periodic 2n x 2n box: each disk
// touches 4 neighbours (n >= 3 so that the neighbours are distinct).
inline core::Packing square_lattice(int n) {
  core::Packing p;
  p.box = {2.0 * n, 2.0 * n};
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      p.x.push_back(1.0 + 2.0 * c);
      p.y.push_back(1.0 + 2.0 * r);
    }
  p.radius.assign(p.x.size(), 1.0);
  p.angle.assign(p.x.size(), 0.0);
  add_geometric_contacts(p);
  return p;
}

// cols x rows unit disks on a triangular lattice of spacing 2 (odd rows shifted by 1) in a
// periodic 2 cols x sqrt(3) rows box (rows even): each disk touches 6 neighbours.
inline core::Packing triangular_lattice(int cols, int rows) {
  core::Packing p;
  const double h = std::sqrt(3.0);
  p.box = {2.0 * cols, h * rows};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      p.x.push_back(0.5 + 2.0 * c + (r % 2 ? 1.0 : 0.0));
      p.y.push_back(0.5 + h * r);
    }
  p.radius.assign(p.x.size(), 1.0);
  p.angle.assign(p.x.size(), 0.0);
  add_geometric_contacts(p);
  return p;
}

// A jittered, polydisperse triangular patch with seeded random forces: fn exponential-ish,
// ft uniform within the Coulomb cone (a few contacts exactly at it), friction mu.
inline core::Packing disordered_packing(int cols, int rows, double mu, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  core::Packing p = triangular_lattice(cols, rows);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.x[k] = core::Box::wrap(p.x[k] + 0.05 * (uniform() - 0.5), p.box.lx);
    p.y[k] = core::Box::wrap(p.y[k] + 0.05 * (uniform() - 0.5), p.box.ly);
    p.radius[k] = 1.0 + 0.02 * (uniform() - 0.5);
  }
  // Shrunk by 0.93 so that every neighbour pair overlaps (by 0.05 to 0.21) and no other pair
  // does: the contacts are touching pairs of the positions, as every reader requires
  // (docs/run-file.md, "What a reader accepts").
  for (std::size_t k = 0; k < p.size(); ++k) p.x[k] *= 0.93, p.y[k] *= 0.93;
  p.box.lx *= 0.93, p.box.ly *= 0.93;
  add_geometric_contacts(p);
  for (auto& c : p.contacts) {
    c.fn = -std::log(1.0 - 0.999 * uniform());
    const double u = uniform();
    c.ft = (u < 0.05 ? 1.0 : 2.0 * uniform() - 1.0) * mu * c.fn;
  }
  // Some contacts without force, and every 9th disk with one force-bearing contact left, so
  // that rattlers exist.
  for (std::size_t k = 0; k < p.contacts.size(); k += 7) p.contacts[k].fn = 0.0;
  for (std::size_t d = 0; d < p.size(); d += 9) {
    bool kept = false;
    for (auto& c : p.contacts)
      if (static_cast<std::size_t>(c.i) == d || static_cast<std::size_t>(c.j) == d) {
        if (kept) c.fn = 0.0;
        kept = kept || c.fn > 0.0;
      }
  }
  p.friction = mu;
  return p;
}

}  // namespace jamkit::test
