// Rigid clusters by the pebble game (docs/rigidity.md, "Rigid clusters: the pebble game"):
// hand-built networks with known clusters, and the independent-bond count against the SPQR rank
// of the matching equilibrium matrix on generic packings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "helpers.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/network/clusters.hpp"
#include "jamkit/network/rigidity.hpp"
#include "network/packings.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;
using network::PebbleGame;

namespace {

struct Bond {
  int a, b, gx = 0, gy = 0;
};

// Plays the bonds; returns the clusters as sets of bond indices (sorted), and the game.
std::set<std::set<int>> clusters_of(PebbleGame& g, const std::vector<Bond>& bonds) {
  for (const Bond& b : bonds) g.add_bond(b.a, b.b, b.gx, b.gy);
  const auto label = g.clusters();
  std::map<std::int64_t, std::set<int>> by;
  for (std::size_t e = 0; e < label.size(); ++e) {
    REQUIRE(label[e] >= 0);  // every bond is in a cluster
    by[label[e]].insert(static_cast<int>(e));
  }
  std::set<std::set<int>> out;
  for (auto& [id, s] : by) out.insert(s);
  return out;
}

std::set<std::set<int>> singletons(int n) {
  std::set<std::set<int>> s;
  for (int e = 0; e < n; ++e) s.insert({e});
  return s;
}

}  // namespace

TEST_CASE("pebble game: a triangle is one rigid cluster", "[unit][known-answer]") {
  PebbleGame g(3, 2);
  const auto c = clusters_of(g, {{0, 1}, {1, 2}, {0, 2}});
  CHECK(g.independent_bonds() == 3);  // 2 * 3 - 3
  CHECK(g.free_pebbles() == 3);       // the planar rigid motions only
  CHECK(c == std::set<std::set<int>>{{0, 1, 2}});
  CHECK(g.cluster_sizes() == std::vector<std::int64_t>{3});
}

TEST_CASE("pebble game: a square is floppy, its diagonal makes it rigid", "[unit][known-answer]") {
  SECTION("without diagonal: 4 independent bonds, one internal motion, each bond its own cluster") {
    PebbleGame g(4, 2);
    const auto c = clusters_of(g, {{0, 1}, {1, 2}, {2, 3}, {3, 0}});
    CHECK(g.independent_bonds() == 4);
    CHECK(g.free_pebbles() == 8 - 4);  // 3 rigid motions + 1 shear
    CHECK(c == singletons(4));
  }
  SECTION("with one diagonal: 2 * 4 - 3 = 5 independent bonds, one cluster") {
    PebbleGame g(4, 2);
    const auto c = clusters_of(g, {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}});
    CHECK(g.independent_bonds() == 5);
    CHECK(g.redundant_bonds() == 0);
    CHECK(c == std::set<std::set<int>>{{0, 1, 2, 3, 4}});
  }
  SECTION("with both diagonals: one redundant bond, still one cluster") {
    PebbleGame g(4, 2);
    const auto c = clusters_of(g, {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}, {1, 3}});
    CHECK(g.independent_bonds() == 5);
    CHECK(g.redundant_bonds() == 1);
    CHECK(c == std::set<std::set<int>>{{0, 1, 2, 3, 4, 5}});
  }
}

TEST_CASE("pebble game: two rigid bodies joined by one bond are three clusters", "[unit][known-answer]") {
  // Triangles (0, 1, 2) and (3, 4, 5); bond (2, 3) between them leaves 2 relative motions.
  const std::vector<Bond> bodies{{0, 1}, {1, 2}, {0, 2}, {3, 4}, {4, 5}, {3, 5}};
  SECTION("one bond") {
    PebbleGame g(6, 2);
    auto bonds = bodies;
    bonds.push_back({2, 3});
    const auto c = clusters_of(g, bonds);
    CHECK(g.independent_bonds() == 7);
    CHECK(g.free_pebbles() == 3 + 2);
    CHECK(c == std::set<std::set<int>>{{0, 1, 2}, {3, 4, 5}, {6}});
    CHECK(g.cluster_sizes().size() == 3);
  }
  SECTION("three bonds, not concurrent: one rigid body") {
    PebbleGame g(6, 2);
    auto bonds = bodies;
    for (Bond b : {Bond{2, 3}, Bond{0, 4}, Bond{1, 5}}) bonds.push_back(b);
    const auto c = clusters_of(g, bonds);
    CHECK(g.independent_bonds() == 2 * 6 - 3);
    CHECK(c.size() == 1);
  }
  SECTION("frictional bodies: one double bond (a non-sliding contact) is a hinge") {
    // 3 pebbles per disk; each triangle of non-sliding contacts has 6 bonds = 3 * 3 - 3. A
    // double bond between them is a pin: one relative rotation left, three clusters.
    PebbleGame g(6, 3);
    std::vector<Bond> bonds;
    for (const Bond& b : bodies) bonds.push_back(b), bonds.push_back(b);
    bonds.push_back({2, 3}), bonds.push_back({2, 3});
    const auto c = clusters_of(g, bonds);
    CHECK(g.independent_bonds() == 14);
    CHECK(g.free_pebbles() == 18 - 14);  // 3 rigid motions + the hinge
    CHECK(c == std::set<std::set<int>>{{0, 1, 2, 3, 4, 5}, {6, 7, 8, 9, 10, 11}, {12, 13}});
  }
}

TEST_CASE("a frictional triangle: rigid for Henkes, one motion more with the rotation strained", "[unit][known-answer]") {
  // 3 disks, 3 non-sliding contacts = 6 bonds = 3 * 3 - 3: one rigid cluster when the rigid
  // rotation is trivial; with every set counting 3|V| - 2 the six bonds are independent but
  // 7 are needed, so each contact is its own cluster.
  const std::vector<Bond> tri{{0, 1}, {0, 1}, {1, 2}, {1, 2}, {0, 2}, {0, 2}};
  PebbleGame henkes(3, 3);
  CHECK(clusters_of(henkes, tri) == std::set<std::set<int>>{{0, 1, 2, 3, 4, 5}});
  CHECK(henkes.independent_bonds() == 6);
  PebbleGame strained(3, 3, 2);
  CHECK(clusters_of(strained, tri).size() == 3);
  CHECK(strained.independent_bonds() == 6);
  // A seventh bond (one contact's third constraint) is redundant for Henkes, independent here.
  PebbleGame h7(3, 3), s7(3, 3, 2);
  auto seven = tri;
  seven.push_back({0, 1});
  clusters_of(h7, seven);
  CHECK(clusters_of(s7, seven).size() == 1);
  CHECK(h7.independent_bonds() == 6);
  CHECK(s7.independent_bonds() == 7);
}

TEST_CASE("pebble game on the torus: image shifts decide the third pebble", "[unit][known-answer]") {
  SECTION("two bonds between the same two vertices through different images: rigid, 2 * 2 - 2") {
    PebbleGame g(2, 2);
    const auto c = clusters_of(g, {{0, 1, 0, 0}, {0, 1, 1, 0}});
    CHECK(g.independent_bonds() == 2);
    CHECK(c == std::set<std::set<int>>{{0, 1}});
  }
  SECTION("the same image twice: redundant") {
    PebbleGame g(2, 2);
    clusters_of(g, {{0, 1, 1, 0}, {0, 1, 1, 0}});
    CHECK(g.independent_bonds() == 1);
  }
  SECTION("a triangle winding around the box keeps an internal motion: three clusters") {
    PebbleGame g(3, 2);
    const auto c = clusters_of(g, {{0, 1}, {1, 2}, {2, 0, 1, 0}});
    CHECK(g.independent_bonds() == 3);
    CHECK(g.free_pebbles() == 3);  // 2 translations + 1 internal motion
    CHECK(c == singletons(3));
    CHECK(g.unbalanced_tight_events() == 3);
  }
  SECTION("a balanced triangle plus a winding bond: rigid, 2 * 3 - 2") {
    PebbleGame g(3, 2);
    const auto c = clusters_of(g, {{0, 1}, {1, 2}, {0, 2}, {0, 1, 0, 1}});
    CHECK(g.independent_bonds() == 4);
    CHECK(c == std::set<std::set<int>>{{0, 1, 2, 3}});
  }
  SECTION("a bond to the vertex's own image constrains nothing") {
    PebbleGame g(1, 2);
    clusters_of(g, {{0, 0, 1, 0}});
    CHECK(g.independent_bonds() == 0);
  }
}

namespace {
network::ForceNetwork net_of(const core::Packing& p, double mu) {
  network::NetworkOptions o;
  o.friction = mu;
  return network::build_force_network(p, o);
}
}  // namespace

TEST_CASE("periodic triangular lattice: one cluster of every disk, rank 2N - 2 and 3N - 2", "[unit][known-answer]") {
  const auto p = test::triangular_lattice(6, 6, 1e-3);  // N = 36, Nc = 108
  SECTION("frictionless") {
    const auto c = network::rigid_clusters(net_of(p, 0.0), {});
    CHECK(c.variant == "frictionless");
    CHECK(c.bonds == 108);
    CHECK(c.independent_bonds == 2 * 36 - 2);
    CHECK(c.floppy_modes_total == 2);
    CHECK(c.floppy_modes == 0);
    CHECK(c.n_clusters == 1);
    CHECK(c.largest_size == 36);
    CHECK(c.largest_fraction == 1.0);
    for (std::int64_t id : c.contact_cluster) CHECK(id == 0);
  }
  SECTION("frictional, no contact sliding: double bonds") {
    const auto c = network::rigid_clusters(net_of(p, 0.5), {});
    CHECK(c.variant == "frictional");
    CHECK(c.bonds == 216);
    CHECK(network::rigid_clusters(net_of(p, 0.5), {.rotation_trivial = false}).independent_bonds == 3 * 36 - 2);
    CHECK(c.independent_bonds == 3 * 36 - 2);
    CHECK(c.floppy_modes == 0);
    CHECK(c.n_clusters == 1);
    CHECK(c.largest_fraction == 1.0);
  }
}

namespace {
// Independent bonds of the games against the SPQR ranks of docs/rigidity.md's matrices. The
// frictional game with the rigid rotation strained (rotation_trivial = false: every set counts
// 3|V| - 2) is exact for overlapping disks; Henkes's (rotation trivial for balanced sets)
// counts at most as many, and as many unless a finite (balanced) cluster is overconstrained.
void check_rank_equality(const core::Packing& p, double mu, bool henkes_exact = true) {
  const auto net = net_of(p, mu);
  const auto rig = network::analyze_rigidity(net, {});
  const auto fl = network::rigid_clusters(net, {.frictionless = true});
  REQUIRE(rig.frictionless.computed);
  CHECK(fl.independent_bonds == rig.frictionless.rank);
  CHECK(fl.floppy_modes == rig.frictionless.floppy_modes);
  if (mu > 0.0) {
    REQUIRE(rig.mobilized.computed);
    const auto fr = network::rigid_clusters(net, {.rotation_trivial = false});
    CHECK(fr.bonds == rig.mobilized.unknowns);
    CHECK(fr.independent_bonds == rig.mobilized.rank);
    CHECK(fr.floppy_modes == rig.mobilized.floppy_modes);
    CHECK(fr.redundant_bonds == rig.mobilized.indeterminacy);
    const auto henkes = network::rigid_clusters(net, {});
    CHECK(henkes.independent_bonds <= rig.mobilized.rank);
    if (henkes_exact) CHECK(henkes.independent_bonds == rig.mobilized.rank);
  }
}
}  // namespace

TEST_CASE("independent bonds equal the SPQR rank on generic packings", "[property]") {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    INFO("disordered packing, seed " << seed);
    const auto p = test::disordered_packing(8, 10, 0.5, seed);
    check_rank_equality(p, 0.5);
    check_rank_equality(p, 0.0);
  }
  for (std::uint64_t seed : {1u, 2u, 3u})
    for (double phi : {0.75, 0.85, 0.95}) {
      INFO("random packing, seed " << seed << ", phi " << phi);
      const auto p = test::random_packing(150, seed, phi);
      check_rank_equality(p, 0.5, false);  // many small overconstrained frictional clusters
      check_rank_equality(p, 0.0);
    }
  {
    INFO("perturbed triangular lattice");
    check_rank_equality(test::perturbed_lattice(8, 8, 1e-2, 0.05, 7), 0.5);
  }
}

TEST_CASE("independent bonds equal the SPQR rank on the LAMMPS fixture", "[property]") {
  const std::string dir = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/";
  auto m = core::read_lammps_dumps(dir + "atoms.dump", dir + "contacts.dump", {});
  check_rank_equality(m.packing, 0.5);
  check_rank_equality(m.packing, 0.0);
}
