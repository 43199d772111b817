// Rigid clusters by the pebble game (docs/rigidity.md, "Rigid clusters: the pebble game"):
// hand-built networks with known clusters, and the independent-bond count against the SPQR rank
// of the matching equilibrium matrix on generic packings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <set>

#include "helpers.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/network/clusters.hpp"
#include "jamkit/network/rigidity.hpp"
#include "network/generic_framework.hpp"
#include "network/packings.hpp"
#include "network/pebble_reference.hpp"
#include "network/rigidity_packings.hpp"
#include "../bench/pebble_lattice.hpp"  // the benchmark lattices (docs/benchmarks.md)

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

std::vector<test::GainBond> gain_bonds(const std::vector<Bond>& bonds) {
  std::vector<test::GainBond> out;
  for (const Bond& b : bonds) out.push_back({b.a, b.b, b.gx, b.gy});
  return out;
}

// A partition of the bonds as sets of bond indices, from labels (bonds labelled -1 left out).
std::set<std::set<int>> partition(const std::vector<std::int64_t>& label) {
  std::map<std::int64_t, std::set<int>> by;
  for (std::size_t e = 0; e < label.size(); ++e)
    if (label[e] >= 0) by[label[e]].insert(static_cast<int>(e));
  std::set<std::set<int>> out;
  for (auto& [id, s] : by) out.insert(s);
  return out;
}

// The clusters of the bonds played in `order` (a permutation), as sets of indices into `bonds`;
// bonds to a vertex's own image left out (the ground truth has no cluster for them).
std::set<std::set<int>> clusters_in_order(PebbleGame& g, const std::vector<Bond>& bonds, const std::vector<std::size_t>& order) {
  for (std::size_t q : order) g.add_bond(bonds[q].a, bonds[q].b, bonds[q].gx, bonds[q].gy);
  const auto played = g.clusters();
  std::vector<std::int64_t> label(bonds.size(), -1);
  for (std::size_t q = 0; q < order.size(); ++q)
    if (bonds[order[q]].a != bonds[order[q]].b) label[order[q]] = played[q];
  return partition(label);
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

TEST_CASE("pebble game: (k,2)-tight components merge, and bonds inside them are rejected without a search", "[unit][known-answer]") {
  // Two winding pairs (each rigid on the torus: 2 dof left, its translations), joined by two
  // bonds: one rigid set of 4; a fifth vertex held by two (k = 3: three) more. The game keeps
  // these as components (docs/rigidity.md): a merge that lost or kept an edge inside the union
  // would leave the wrong pebbles, and a later independent bond would be refused or a redundant
  // one kept. The reference game (no components) gives the same bonds.
  for (int k : {2, 3}) {
    INFO("k " << k);
    std::vector<Bond> bonds;
    const auto pair = [&](int a, int b) {  // k|V| - 2 bonds between a and b, two images
      for (int c = 0; c < 2 * k - 3; ++c) bonds.push_back({a, b, 0, 0});
      bonds.push_back({a, b, 1, 0});
    };
    pair(0, 1);
    pair(2, 3);
    bonds.push_back({1, 2});
    bonds.push_back({1, 3});
    const std::size_t joined = bonds.size();
    bonds.push_back({0, 2});  // inside the union: redundant
    bonds.push_back({0, 4});
    bonds.push_back({2, 4});
    if (k == 3) bonds.push_back({0, 4});
    const std::size_t held = bonds.size();
    bonds.push_back({1, 4});  // inside again
    PebbleGame g(5, k);
    test::ReferencePebbleGame ref(5, k);
    std::vector<bool> kept;
    for (std::size_t e = 0; e < bonds.size(); ++e) {
      const auto before = g.component_rejections();
      const bool f = g.add_bond(bonds[e].a, bonds[e].b, bonds[e].gx, bonds[e].gy);
      CHECK(f == ref.add_bond(bonds[e].a, bonds[e].b, bonds[e].gx, bonds[e].gy));
      kept.push_back(f);
      // Rejected by the component check exactly for the two bonds inside the union.
      CHECK((g.component_rejections() > before) == (e == joined || e == held));
      if (e + 1 == joined) {  // both pairs and the join: one component of 4
        CHECK(g.tight_component(0) >= 0);
        for (int v : {1, 2, 3}) CHECK(g.tight_component(v) == g.tight_component(0));
        CHECK(g.tight_component_size(g.tight_component(0)) == 4);
        CHECK(g.tight_component(4) == -1);
      }
    }
    CHECK(!kept[joined]);
    CHECK(!kept[held]);
    CHECK(g.independent_bonds() == k * 5 - 2);
    CHECK(g.free_pebbles() == 2);
    CHECK(g.tight_component_size(g.tight_component(4)) == 5);
    CHECK(g.condensed_moves() >= 4);
    const auto label = g.clusters();
    CHECK(label == ref.clusters());
    CHECK(std::all_of(label.begin(), label.end(), [](std::int64_t c) { return c == 0; }));  // one cluster
    CHECK(g.cluster_sizes() == std::vector<std::int64_t>{5});
  }
}

TEST_CASE("generic framework (the tests' ground truth): ranks and rigid bodies of known frameworks", "[unit][known-answer]") {
  // tests/network/generic_framework.hpp: the rank and the motions of a generic realization,
  // exact modulo a prime, no pebbles. Known answers first, so that it can judge the game.
  using test::GenericFramework;
  SECTION("joints (k = 2)") {
    const GenericFramework tri(3, 2, 3, {{0, 1}, {1, 2}, {0, 2}}, 1);
    CHECK(tri.rank() == 3);
    CHECK(tri.motions() == 3);
    CHECK(partition(tri.clusters()) == std::set<std::set<int>>{{0, 1, 2}});
    const GenericFramework square(4, 2, 3, {{0, 1}, {1, 2}, {2, 3}, {3, 0}}, 1);
    CHECK(square.rank() == 4);
    CHECK(!square.rigid(0, 2, 0, 0));
    CHECK(partition(square.clusters()) == singletons(4));
    const GenericFramework braced(4, 2, 3, {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}}, 1);
    CHECK(braced.rank() == 5);
    CHECK(braced.rigid(1, 3, 0, 0));
    CHECK(!braced.rigid(1, 3, 1, 0));  // balanced: only the image it was built with
    // A triangle through the boundary keeps one internal motion (3 clusters); two bonds to two
    // images are rigid, and then every image of the pair is (rotation forbidden).
    const GenericFramework winding(3, 2, 3, {{0, 1}, {1, 2}, {2, 0, 1, 0}}, 1);
    CHECK(winding.rank() == 3);
    CHECK(winding.motions() == 3);
    CHECK(partition(winding.clusters()) == singletons(3));
    const GenericFramework two_images(2, 2, 3, {{0, 1, 0, 0}, {0, 1, 1, 0}}, 1);
    CHECK(two_images.rank() == 2);
    CHECK(two_images.rigid(0, 1, 2, -1));
    CHECK(partition(two_images.clusters()) == std::set<std::set<int>>{{0, 1}});
    // A bond to the vertex's own image is left out.
    CHECK(GenericFramework(1, 2, 3, {{0, 0, 1, 0}}, 1).rank() == 0);
  }
  SECTION("bodies (k = 3)") {
    const std::vector<test::GainBond> tri{{0, 1}, {0, 1}, {1, 2}, {1, 2}, {0, 2}, {0, 2}};
    const GenericFramework henkes(3, 3, 3, tri, 2);
    CHECK(henkes.rank() == 6);
    CHECK(partition(henkes.clusters()) == std::set<std::set<int>>{{0, 1, 2, 3, 4, 5}});
    const GenericFramework strained(3, 3, 2, tri, 2);  // a common rotation strains every bar
    CHECK(strained.rank() == 6);
    CHECK(strained.motions() == 3);
    CHECK(partition(strained.clusters()).size() == 3);
    // A double bond is a hinge: the two disks are not one body.
    const GenericFramework hinge(2, 3, 3, {{0, 1}, {0, 1}}, 2);
    CHECK(hinge.rank() == 2);
    CHECK(!hinge.rigid(0, 1, 0, 0));
    const GenericFramework pinned(2, 3, 3, {{0, 1}, {0, 1}, {0, 1}}, 2);
    CHECK(pinned.rigid(0, 1, 0, 0));
    CHECK(!pinned.rigid(0, 1, 1, 0));
    // Four bonds through two images: rigid, 3 * 2 - 2, every image.
    const GenericFramework wound(2, 3, 3, {{0, 1}, {0, 1}, {0, 1}, {0, 1, 1, 0}}, 2);
    CHECK(wound.rank() == 4);
    CHECK(wound.rigid(0, 1, -3, 2));
  }
  SECTION("the periodic triangular lattice: 2N - 2 and 3N - 2") {
    std::vector<test::GainBond> lattice, doubled;
    const int n = 6;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int up_l = j % 2 == 0 ? i - 1 : i, up_r = j % 2 == 0 ? i : i + 1;
        for (const auto& q : {std::array<int, 2>{i + 1, j}, std::array<int, 2>{up_l, j + 1}, std::array<int, 2>{up_r, j + 1}}) {
          const test::GainBond b{j * n + i, (q[1] % n) * n + (q[0] + n) % n, q[0] < 0 ? -1 : q[0] >= n ? 1 : 0, q[1] >= n ? 1 : 0};
          lattice.push_back(b), doubled.push_back(b), doubled.push_back(b);
        }
      }
    CHECK(GenericFramework(n * n, 2, 3, lattice, 3).rank() == 2 * n * n - 2);
    CHECK(GenericFramework(n * n, 3, 3, doubled, 3).rank() == 3 * n * n - 2);
  }
}

TEST_CASE("pebble game: a balanced frictional triangle hinged to a winding pair is three clusters in every order", "[unit][known-answer]") {
  // Disks 0 and 1: three bonds and a fourth through the boundary, rigid on the torus (3 * 2 - 2,
  // unbalanced). Disks 2, 3, 4: a triangle of non-sliding contacts (3 * 3 - 3, balanced, rigid).
  // A double bond 0-2 is a hinge between them: 2 + 3 - 2 = 3 free pebbles on the seven bonds' 5
  // disks, and 3 can be held on 0 and 2, but the smallest tight set holding them (all 5 disks)
  // winds around the box: it keeps the hinge's motion, 0 and 2 are not one body. The game
  // before the fix grew a cluster from the hinge as if 0 and 2 were rigid together and took the
  // triangle into it, in 8 of these 24 orders.
  const std::vector<Bond> bonds{{0, 2}, {0, 2}, {0, 1}, {0, 1}, {0, 1}, {0, 1, 1, 0},
                                {2, 3}, {2, 3}, {3, 4}, {3, 4}, {2, 4}, {2, 4}};
  const std::set<std::set<int>> expected{{0, 1}, {2, 3, 4, 5}, {6, 7, 8, 9, 10, 11}};
  const test::GenericFramework truth(5, 3, 3, gain_bonds(bonds), 4);
  CHECK(truth.rank() == 12);
  CHECK(!truth.rigid(0, 2, 0, 0));
  CHECK(partition(truth.clusters()) == expected);
  for (std::size_t rot = 0; rot < bonds.size(); ++rot)
    for (bool rev : {false, true}) {
      INFO("rotated by " << rot << (rev ? ", reversed" : ""));
      std::vector<std::size_t> order;
      for (std::size_t q = 0; q < bonds.size(); ++q) order.push_back((q + rot) % bonds.size());
      if (rev) std::reverse(order.begin(), order.end());
      PebbleGame g(5, 3);
      CHECK(clusters_in_order(g, bonds, order) == expected);
      CHECK(g.independent_bonds() == 12);
      CHECK(g.unbalanced_tight_events() >= 1);  // the winding tight set of the hinge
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


namespace {
// Random contact-like networks: n points in a unit box, bonds between pairs closer than r (on a
// periodic box by the minimum image, the bond carrying the image shift), each kept with
// probability `keep`; for k = 3 a bond is doubled (a non-sliding contact) unless drawn single.
// Plus a few long bonds between random vertices with random shifts (winding cycles).
std::vector<Bond> random_network(int n, double r, double keep, int k, double single, bool periodic, int extra,
                                 std::uint64_t seed) {
  std::uint64_t s = seed * 0x9E3779B97F4A7C15ull + 1;
  const auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  std::vector<double> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = uniform(), y[static_cast<std::size_t>(i)] = uniform();
  std::vector<Bond> bonds;
  const auto add = [&](int a, int b, int gx, int gy) {
    const int copies = k == 3 && uniform() >= single ? 2 : 1;
    for (int c = 0; c < copies; ++c) bonds.push_back({a, b, gx, gy});
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double dx = x[static_cast<std::size_t>(j)] - x[static_cast<std::size_t>(i)];
      double dy = y[static_cast<std::size_t>(j)] - y[static_cast<std::size_t>(i)];
      int gx = 0, gy = 0;
      if (periodic) {
        gx = dx > 0.5 ? -1 : dx < -0.5 ? 1 : 0, gy = dy > 0.5 ? -1 : dy < -0.5 ? 1 : 0;
        dx += gx, dy += gy;
      }
      if (dx * dx + dy * dy < r * r && uniform() < keep) add(i, j, gx, gy);
    }
  for (int q = 0; q < extra; ++q) {
    const int a = static_cast<int>(uniform() * n), b = static_cast<int>(uniform() * n);
    add(a, b, periodic ? static_cast<int>(uniform() * 3) - 1 : 0, periodic ? static_cast<int>(uniform() * 3) - 1 : 0);
  }
  // Shuffle (the game's cost, not its result, depends on the order).
  for (std::size_t q = bonds.size(); q > 1; --q)
    std::swap(bonds[q - 1], bonds[static_cast<std::size_t>(uniform() * static_cast<double>(q))]);
  return bonds;
}
}  // namespace

TEST_CASE("pebble game: the same bonds and clusters as the reference game on random networks", "[property]") {
  // The reference is the first, unoptimized game (tests/network/pebble_reference.cpp): the
  // independent bonds (a matroid rank) and the clusters (unique) do not depend on how they are
  // found, and the cluster ids follow the lowest bond of each cluster in both.
  int compared = 0, nontrivial = 0, unbalanced = 0, components = 0;
  std::int64_t rejections = 0, moves = 0;
  for (int k : {2, 3})
    for (int trivial : {3, 2})
      for (bool periodic : {false, true})
        for (std::uint64_t seed = 1; seed <= 12; ++seed) {
          if (k == 2 && trivial == 2) continue;
          const int n = 40 + static_cast<int>(seed % 4) * 40;
          // Coordination near the rigidity transition: z ~ pi r^2 n keep.
          const double r = std::sqrt((k == 2 ? 4.6 : 3.9) / (3.14159 * n * 0.8)) * (0.9 + 0.05 * static_cast<double>(seed % 5));
          const auto bonds = random_network(n, r, 0.8, k, 0.15, periodic, static_cast<int>(seed % 3) * 3, seed);
          INFO("k " << k << " trivial " << trivial << " periodic " << periodic << " seed " << seed << " n " << n
                    << " bonds " << bonds.size());
          PebbleGame fast(n, k, trivial);
          test::ReferencePebbleGame ref(n, k, trivial);
          for (const Bond& b : bonds) {
            const auto before = fast.component_rejections();
            const bool f = fast.add_bond(b.a, b.b, b.gx, b.gy);
            const bool r0 = ref.add_bond(b.a, b.b, b.gx, b.gy);
            REQUIRE(f == r0);  // the same bonds independent, one by one
            // A bond rejected without a search (both ends in one (k,2)-tight component) is one
            // the reference finds redundant by its searches.
            if (fast.component_rejections() > before) REQUIRE(!r0);
          }
          rejections += fast.component_rejections();
          moves += fast.condensed_moves();
          CHECK(fast.independent_bonds() == ref.independent_bonds());
          CHECK(fast.free_pebbles() == ref.free_pebbles());
          const auto lf = fast.clusters();
          const auto lr = ref.clusters();
          // The clusters are the generic framework's (tests/network/generic_framework.hpp). The
          // reference's are too off the torus (the same labels); on it the reference joins
          // bodies that are not rigid together (its tight sets may wind; see the next test).
          const test::GenericFramework truth(n, k, trivial, gain_bonds(bonds), seed);
          CHECK(fast.independent_bonds() == truth.rank());
          std::vector<std::int64_t> lf_pairs = lf;  // bonds to a disk's own image: no body
          for (std::size_t e = 0; e < bonds.size(); ++e)
            if (bonds[e].a == bonds[e].b) lf_pairs[e] = -1;
          CHECK(partition(lf_pairs) == partition(truth.clusters()));
          if (!periodic) CHECK(lf == lr);
          // Every component is rigid: the bonds among its vertices lie in one cluster of the
          // ground truth (a merge of sets that are not rigid together would split them), and
          // it holds at most the particles of that cluster.
          std::map<std::int32_t, std::set<std::int64_t>> comp_labels;
          for (std::size_t e = 0; e < bonds.size(); ++e) {
            const std::int32_t ca = fast.tight_component(bonds[e].a);
            if (bonds[e].a != bonds[e].b && ca >= 0 && ca == fast.tight_component(bonds[e].b)) comp_labels[ca].insert(lf[e]);
          }
          for (const auto& [c, ls] : comp_labels) {
            CHECK(ls.size() == 1);
            CHECK(fast.tight_component_size(c) <= fast.cluster_sizes()[static_cast<std::size_t>(*ls.begin())]);
          }
          components += static_cast<int>(comp_labels.size());
          // Particles per cluster: the distinct ends of its bonds.
          std::vector<std::set<int>> ends(fast.cluster_sizes().size());
          for (std::size_t e = 0; e < lf.size(); ++e)
            ends[static_cast<std::size_t>(lf[e])].insert({bonds[e].a, bonds[e].b});
          std::vector<std::int64_t> sizes;
          for (const auto& c : ends) sizes.push_back(static_cast<std::int64_t>(c.size()));
          CHECK(fast.cluster_sizes() == sizes);
          // The reference counts the vertices it found rigid with the bond; on the periodic box
          // it can find some whose bonds all lie in other clusters (a count that depends on the
          // pebbles' orientation: a cluster of one bond with 42 particles), elsewhere the two agree.
          if (!periodic) CHECK(ref.cluster_sizes() == sizes);
          ++compared;
          if (std::any_of(ref.cluster_sizes().begin(), ref.cluster_sizes().end(), [](std::int64_t c) { return c >= 4; }))
            ++nontrivial;
          if (ref.unbalanced_tight_events() > 0) ++unbalanced;
        }
  CHECK(compared == 72);
  // The networks exercise the cases: rigid clusters beyond triangles, and tight sets that wind
  // around the box (the periodic rule).
  CHECK(nontrivial > 20);
  CHECK(unbalanced > 5);
  // ... and (k,2)-tight components: merged, re-wired, and bonds rejected by them.
  CHECK(components > 20);
  CHECK(rejections > 100);
  CHECK(moves > 500);
}

namespace {
// bench/bench_pebble's periodic triangular lattice (n x n, each edge kept with probability
// keep; k = 3 a double bond, single with probability `single`), in contact order or shuffled.
std::vector<Bond> lattice_network(int n, double keep, int k, double single, std::uint64_t seed, bool shuffle) {
  std::vector<Bond> list;
  for (const auto& b : bench::pebble_lattice(n, keep, k, single, seed, shuffle)) list.push_back({b[0], b[1], b[2], b[3]});
  return list;
}

// Plays `bonds` in their order and in `shuffles` seeded random orders: each time the
// independent bonds are the generic rank and the clusters the generic framework's, bond by bond
// (as partitions: ids follow the order). Returns the number of winding tight sets met.
std::int64_t check_every_order(int n, int k, int trivial, const std::vector<Bond>& bonds, int shuffles, std::uint64_t seed) {
  const test::GenericFramework truth(n, k, trivial, gain_bonds(bonds), seed);
  const auto expected = partition(truth.clusters());
  std::vector<std::size_t> order(bonds.size());
  for (std::size_t q = 0; q < order.size(); ++q) order[q] = q;
  std::uint64_t s = seed * 0xD1B54A32D192ED03ull + 5;
  std::int64_t winding = 0;
  for (int t = 0; t <= shuffles; ++t) {
    INFO("order " << t << " (0: as built)");
    if (t > 0)
      for (std::size_t q = order.size(); q > 1; --q) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        std::swap(order[q - 1], order[static_cast<std::size_t>((s >> 33) % q)]);
      }
    PebbleGame g(n, k, trivial);
    const auto got = clusters_in_order(g, bonds, order);
    CHECK(g.independent_bonds() == truth.rank());
    CHECK(got == expected);
    winding += g.unbalanced_tight_events();
  }
  return winding;
}
}  // namespace

TEST_CASE("pebble game: the clusters are the generic framework's, in every order of the bonds", "[property]") {
  // The ground truth (tests/network/generic_framework.hpp) decides rigidity from the motions
  // of a generic realization, with no pebbles: bonds are in one cluster when every motion moves
  // their ends as one rigid body (k = 3: a body holding both; k = 2: holding the four lifted
  // ends). The partition must not depend on the order the game played the bonds in; the game
  // before the fix gave other frictional clusters on the torus in some orders (a pair of disks
  // hinged to a winding set taken as rigid: see the previous unit test), and lost track of
  // bonds after a bond to a disk's own image (a wrong rank in some orders).
  int networks = 0;
  std::int64_t winding = 0;
  for (int k : {2, 3})
    for (int trivial : {3, 2})
      for (bool periodic : {true, false})
        for (int n : {10, 20, 40, 80})
          for (std::uint64_t seed = 1; seed <= 4; ++seed) {
            if (k == 2 && trivial == 2) continue;
            const double r = std::sqrt((k == 2 ? 4.6 : 3.9) / (3.14159 * n * 0.8)) * (0.9 + 0.05 * static_cast<double>(seed % 5));
            const auto bonds = random_network(n, r, 0.8, k, 0.15, periodic, static_cast<int>(seed % 3) * 3, seed + 100);
            INFO("k " << k << " trivial " << trivial << " periodic " << periodic << " seed " << seed << " n " << n
                      << " bonds " << bonds.size());
            winding += check_every_order(n, k, trivial, bonds, 5, seed);
            ++networks;
          }
  CHECK(networks == 96);
  // The bench's lattices, small enough for the ground truth (n = 8, seed 28: the smallest on
  // which the game before the fix gave other clusters in contact order than shuffled).
  for (std::uint64_t seed : {28u, 2u, 13u})
    for (int n : {8, 12, 16}) {
      INFO("lattice n " << n << " seed " << seed);
      winding += check_every_order(n * n, 3, 3, lattice_network(n, 0.6, 3, 0.1, seed, false), 2, seed);
      if (n < 16) winding += check_every_order(n * n, 2, 3, lattice_network(n, 0.7, 2, 0.0, seed, false), 1, seed);
    }
  CHECK(winding > 100);  // tight sets that wind around the box were met (the periodic rule)
}

TEST_CASE("rigid_clusters: the spatial order of the contacts gives the clusters of a shuffled game", "[property]") {
  // rigid_clusters plays the contacts in the Z order of their midpoints (a cost choice,
  // docs/rigidity.md): the clusters, contact by contact, must be those of the same bonds played
  // in a seeded random order, and the rank the same.
  int compared = 0;
  for (std::uint64_t seed : {1u, 2u, 3u})
    for (double phi : {0.8, 0.9, 1.0})
      for (double mu : {0.5, 0.0}) {
        INFO("random packing, seed " << seed << ", phi " << phi << ", mu " << mu);
        const auto p = test::random_packing(300, seed, phi);
        const auto net = net_of(p, mu);
        const auto c = network::rigid_clusters(net, {});
        const bool frictional = mu > 0.0;
        std::vector<std::int32_t> vertex(p.size(), -1);
        std::int32_t nv = 0;
        for (std::size_t q = 0; q < p.size(); ++q)
          if (!net.rattlers.is_rattler[q]) vertex[q] = nv++;
        std::vector<Bond> bonds;
        std::vector<std::size_t> contact_of;
        for (std::size_t k : net.contacts) {
          const auto& ct = p.contacts[k];
          const double rx = p.x[static_cast<std::size_t>(ct.j)] - p.x[static_cast<std::size_t>(ct.i)];
          const double ry = p.y[static_cast<std::size_t>(ct.j)] - p.y[static_cast<std::size_t>(ct.i)];
          const core::Vec2 d = p.box.minimum_image(rx, ry);
          const Bond b{vertex[static_cast<std::size_t>(ct.i)], vertex[static_cast<std::size_t>(ct.j)],
                       static_cast<int>(std::lround((d.x - rx) / p.box.lx)), static_cast<int>(std::lround((d.y - ry) / p.box.ly))};
          for (int copy = 0; copy < (frictional && !net.mobilized[k] ? 2 : 1); ++copy) bonds.push_back(b), contact_of.push_back(k);
        }
        std::vector<std::size_t> order(bonds.size());
        for (std::size_t q = 0; q < order.size(); ++q) order[q] = q;
        std::uint64_t s = seed + 77;
        for (std::size_t q = order.size(); q > 1; --q) {
          s = s * 6364136223846793005ull + 1442695040888963407ull;
          std::swap(order[q - 1], order[static_cast<std::size_t>((s >> 33) % q)]);
        }
        PebbleGame g(nv, frictional ? 3 : 2);
        const auto played = clusters_in_order(g, bonds, order);
        CHECK(g.independent_bonds() == c.independent_bonds);
        // As partitions of the contacts (both bonds of a contact are in one cluster).
        std::vector<std::int64_t> by_bond(bonds.size());
        for (std::size_t e = 0; e < bonds.size(); ++e) by_bond[e] = c.contact_cluster[contact_of[e]];
        CHECK(partition(by_bond) == played);
        ++compared;
      }
  CHECK(compared == 18);
}
