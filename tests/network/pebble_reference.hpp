// The pebble game and rigid-cluster decomposition as first written (commit 8673eb5 of
// network/src/clusters.cpp), kept as a test-only reference (verbatim but for one fix of the
// cluster decomposition, marked in pebble_reference.cpp): the optimized
// network::PebbleGame must give the same independent bonds on every network, and the same
// clusters (same labels) off the torus (tests/network/test_clusters.cpp, "[property]"). On the
// torus its clusters can join bodies that are not rigid together (a bond's smallest tight set
// that winds is not looked at; docs/rigidity.md, *What was wrong before*): there the tests
// compare with tests/network/generic_framework.hpp instead. Not for production use: its
// cluster decomposition costs about N per cluster (docs/benchmarks.md, "Pebble game").
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace jamkit::test {

class ReferencePebbleGame {
 public:
  // balanced_trivial: rigid motions of a balanced set, 3 (translations and rotation) or 2 (the
  // rotation strains the bonds too: every set counts k|V| - 2).
  ReferencePebbleGame(std::int64_t n_vertices, int pebbles_per_vertex, int balanced_trivial = 3);

  // Bond from a to b's image at x_b + (gx Lx, gy Ly). Returns true when it is independent (kept).
  bool add_bond(std::int32_t a, std::int32_t b, std::int32_t gx = 0, std::int32_t gy = 0);

  // Rigid clusters of the bonds added so far (bond index in order of add_bond). Each bond is in
  // exactly one cluster; two clusters share at most one vertex. Call after all bonds are added.
  std::vector<std::int64_t> clusters();
  // Particles (vertices) of each cluster of the last clusters() call, by cluster id.
  const std::vector<std::int64_t>& cluster_sizes() const { return cluster_sizes_; }

  std::int64_t n_vertices() const { return n_; }
  std::int64_t independent_bonds() const { return independent_; }
  std::int64_t redundant_bonds() const { return static_cast<std::int64_t>(bond_a_.size()) - independent_; }
  std::int64_t free_pebbles() const;  // k |V| - independent bonds
  // Tight sets met while growing a cluster that wind around the box together with it (so keep
  // one internal motion and stay out of it; docs/rigidity.md).
  std::int64_t unbalanced_tight_events() const { return unbalanced_tight_; }
  std::int64_t pebble_searches() const { return searches_; }
  std::int64_t search_steps() const { return steps_; }

 private:
  using Gain = std::array<std::int32_t, 2>;
  bool gather(std::int32_t u, std::int32_t v, int target);
  bool search(std::int32_t from);                 // free pebble to `from` (vis_ == stamp_ blocks)
  void reverse(std::int32_t e);
  void insert_edge(std::int32_t tail, std::int32_t head, Gain g);
  // Potentials over vertices marked reach_ (edges of the pebble graph among them); false when
  // some cycle has a non-zero gain. pot_ receives them relative to `root`.
  bool balanced(const std::vector<std::int32_t>& set, std::int32_t root);
  void new_block(const std::vector<std::int32_t>& set, bool is_balanced);

  std::int64_t n_;
  int k_;
  int l_ = 3;  // balanced_trivial
  std::vector<std::uint8_t> peb_;
  std::vector<std::int32_t> out_;                   // k_ slots per vertex: out-edges (pebble graph)
  std::vector<std::int32_t> tail_, head_;           // independent edges, oriented
  std::vector<Gain> gain_;                          // from tail to head
  std::vector<std::int32_t> bond_a_, bond_b_;       // every bond added
  std::vector<Gain> bond_gain_;
  std::vector<std::uint32_t> vis_;
  std::uint32_t stamp_ = 0;
  std::vector<std::int32_t> parent_;                // edge to a vertex in the current search
  std::vector<std::int32_t> stack_, visited_;
  std::vector<std::int32_t> block_;                 // a known rigid set holding the vertex (-1)
  std::vector<char> block_balanced_;
  std::vector<Gain> pot_;                           // potential within block_ (balanced blocks)
  std::vector<std::int32_t> local_;                 // scratch index for balanced()
  // clusters(): vertices found rigid with the pinned bond (cstat_ == cstamp_ && crigid_) are
  // skipped by searches (no pebble can be reached through them).
  std::vector<std::uint32_t> cstat_;
  std::vector<char> crigid_;
  std::uint32_t cstamp_ = 0;
  std::vector<std::int64_t> cluster_sizes_;
  std::int64_t independent_ = 0, unbalanced_tight_ = 0, searches_ = 0, steps_ = 0;
};

}  // namespace jamkit::test
