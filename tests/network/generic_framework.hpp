// Test-only ground truth for the pebble game on the periodic box (docs/rigidity.md, "Rigid
// clusters: the pebble game"): a generic realization of a gain graph as a framework on a fixed
// torus, with exact arithmetic modulo the prime 2^31 - 1 at random coordinates (Schwartz-Zippel:
// a rank below the generic one has probability about rank / 2^31, under 1e-6 here). Independent of network::PebbleGame: no counts, no pebbles,
// only the rank and the null space (the infinitesimal motions) of the rigidity matrix.
//
// k = 2: joints x_i, a bond (a, b, g) is a bar of direction d = x_b + L g - x_a (row -d at a, +d
// at b). k = 3: bodies with a translation u_i and a rotation w_i; a bond is a generic bar: a
// point P and a direction n, the constraint n . (v_b(P - L g) - v_a(P)) = 0 where
// v_i(X) = u_i + w_i J X (J: rotation by 90 degrees); balanced_trivial = 2 adds a generic term to
// the rotation coefficient, so that a common rigid rotation strains every bar (the overlapping
// disks of docs/rigidity.md). A bond to a vertex's own image is left out (it constrains nothing
// in the game's convention).
//
// Rigid clusters by definition: a set of vertices with lifts (shifts) is a rigid body when every
// motion of the whole framework moves its lift as one planar rigid motion, that is when every
// bar among its lifted vertices is in the span of the rows (the matroid closure); bonds are in
// the same cluster when one rigid body holds the ends of both (with the bonds' shifts). For
// k = 3 a vertex is a body itself, so two rigid bodies sharing one vertex are one: the maximal
// bodies partition the vertices, a bond with both ends in one body is in its cluster, a bond
// between two bodies in the cluster of the bonds between its two ends.
#pragma once

#include <cstdint>
#include <vector>

namespace jamkit::test {

struct GainBond {
  int a, b, gx = 0, gy = 0;
};

class GenericFramework {
 public:
  GenericFramework(int n_vertices, int k, int balanced_trivial, const std::vector<GainBond>& bonds, std::uint64_t seed);

  int rank() const { return rank_; }
  int motions() const { return motions_; }  // k n - rank
  // Does every motion keep vertex a and the image of b shifted by (gx, gy) as one rigid body?
  // k = 2: the bar between them is in the closure. k = 3: the two bodies move as one.
  bool rigid(int a, int b, int gx, int gy) const;
  // Cluster id of each bond (self bonds: -1), ids in the order of each cluster's first bond.
  // Shifts of a body's vertices are looked for in [-range, range]^2.
  std::vector<std::int64_t> clusters(int range = 3) const;

 private:
  using Vec = std::vector<std::uint64_t>;
  std::uint64_t velocity(const Vec& m, int i, int c) const { return m[static_cast<std::size_t>(k_ * i + c)]; }
  int n_, k_;
  std::vector<GainBond> bonds_;
  std::uint64_t lx_[2][2];                 // lattice: image shift g -> L g
  std::vector<std::uint64_t> x_, y_;       // joint positions (k = 2)
  std::vector<Vec> kernel_;                // random combinations of a basis of the motions
  int rank_ = 0, motions_ = 0;
};

}  // namespace jamkit::test
