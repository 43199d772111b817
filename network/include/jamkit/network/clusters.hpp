// jamkit::network rigid clusters — the pebble game on a packing's contact network (definitions,
// periodic box and limits: docs/rigidity.md, "Rigid clusters: the pebble game").
//
// Frictionless: a (2,3) pebble game (2 degrees of freedom per non-rattler, one bond per
// contact). Frictional (Henkes et al., PRL 116, 028301, 2016): 3 degrees of freedom per disk
// (translation and rotation), a non-sliding contact is a double bond (fn and ft), a fully
// mobilized one (eta > threshold: ft = +-mu fn fixed) a single bond. On a periodic box the
// counts depend on whether a set of bonds winds around the torus: a set whose every cycle has
// zero net image shift ("balanced") has k|V| - 3 independent bonds at most (planar rigid
// motions: 2 translations and a rotation), any other set k|V| - 2 (the box allows no global
// rotation). The game tracks the image shift ("gain") of every bond and decides the third
// pebble by that rule.
//
//   const network::ForceNetwork net = network::build_force_network(packing, {});
//   network::ClusterReport c = network::rigid_clusters(net, {});
//   // c.independent_bonds == rank of the matching equilibrium matrix (docs/rigidity.md)
//   // c.contact_cluster[k]: cluster of packing contact k (-1: not in the network)
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/force_network.hpp"

namespace jamkit::network {

// The pebble game itself on an abstract multigraph with integer image shifts (gains), reusable
// outside packings (tests, benchmarks). k pebbles per vertex (degrees of freedom); a balanced
// set of bonds may have at most k|V| - 3, an unbalanced one k|V| - 2.
class PebbleGame {
 public:
  // balanced_trivial: rigid motions of a balanced set, 3 (translations and rotation) or 2 (the
  // rotation strains the bonds too: every set counts k|V| - 2).
  PebbleGame(std::int64_t n_vertices, int pebbles_per_vertex, int balanced_trivial = 3);

  // Bond from a to b's image at x_b + (gx Lx, gy Ly). Returns true when it is independent (kept).
  bool add_bond(std::int32_t a, std::int32_t b, std::int32_t gx = 0, std::int32_t gy = 0);

  // Rigid clusters of the bonds added so far (bond index in order of add_bond). Each bond is in
  // exactly one cluster; two clusters share at most one vertex. The partition does not depend
  // on the order of the bonds (ids do: they follow each cluster's lowest bond); a bond to a
  // vertex's own image is a cluster of its own. Call after all bonds are added.
  std::vector<std::int64_t> clusters();
  // Particles (vertices) of each cluster of the last clusters() call, by cluster id.
  const std::vector<std::int64_t>& cluster_sizes() const { return cluster_sizes_; }

  std::int64_t n_vertices() const { return n_; }
  std::int64_t independent_bonds() const { return independent_; }
  std::int64_t redundant_bonds() const { return static_cast<std::int64_t>(bond_a_.size()) - independent_; }
  std::int64_t free_pebbles() const;  // k |V| - independent bonds
  // Tight sets met while growing a cluster that wind around the box together with it (so keep
  // one internal motion and stay out of it), or that hold a bond's ends with 3 pebbles on them
  // and wind (the two ends are then not rigid together; docs/rigidity.md).
  std::int64_t unbalanced_tight_events() const { return unbalanced_tight_; }
  std::int64_t pebble_searches() const { return searches_; }
  std::int64_t search_steps() const { return steps_; }
  // Maintained (k,2)-tight components (docs/rigidity.md): the component holding vertex v (its
  // root vertex; -1: in none) and its vertex count; bonds rejected because both ends lay in one
  // component (no search); vertices re-wired onto a component's hub so far.
  std::int32_t tight_component(std::int32_t v) const { return uroot_[static_cast<std::size_t>(v)]; }
  std::int32_t tight_component_size(std::int32_t root) const { return usize_[static_cast<std::size_t>(root)]; }
  std::int64_t component_rejections() const { return component_rejections_; }
  std::int64_t condensed_moves() const { return condensed_moves_; }

 private:
  using Gain = std::array<std::int32_t, 2>;
  bool gather(std::int32_t u, std::int32_t v, int target);
  bool search(std::int32_t from);                 // free pebble to `from` (vis_ == stamp_ blocks)
  void reverse(std::int32_t e);
  // bond: index of the bond the edge stands for, -1 for a virtual edge of a condensed component.
  void insert_edge(std::int32_t tail, std::int32_t head, Gain g, std::int32_t bond = -1);
  void remove_edge(std::int32_t e);             // its pebble returns to the tail
  // The (k,2)-tight set `set` (closed reach of a failed search, plus the bond just inserted) and
  // every component it meets become one component whose edges are re-wired into a star on one
  // hub (clusters.cpp): the same span, so the same game, but a search crosses it in O(1).
  void condense(const std::vector<std::int32_t>& set);
  // Potentials over vertices marked reach_ (edges of the pebble graph among them); false when
  // some cycle has a non-zero gain. pot_ receives them relative to `root`.
  bool balanced(const std::vector<std::int32_t>& set, std::int32_t root);
  // Breadth-first potentials over `set` (local index = position in it) along the undirected
  // adjacency start/nb/ng (CSR, shifts per entry) from local vertex `from` (potential 0), into
  // pot_; `queue` receives the walk. False at the first entry whose shift disagrees.
  bool spread_potentials(const std::vector<std::int32_t>& set, const std::vector<std::int32_t>& start,
                         const std::vector<std::int32_t>& nb, const std::vector<Gain>& ng, std::int32_t from,
                         std::vector<std::int32_t>& queue, std::vector<char>& seen);
  // Known rigid sets ("blocks", a union-find over vertices with potentials): merge the tight set
  // `set` (potentials pot_ when balanced) with the blocks it overlaps enough (clusters.cpp).
  void new_block(const std::vector<std::int32_t>& set, bool is_balanced);
  std::int32_t find(std::int32_t x);              // root of x's block (x in one), pot in boff_
  // clusters(): is a free pebble (or a vertex excluded from the cluster) reachable from y, the
  // pinned ends and the members blocking? 1 yes, 0 no (visited_ = the reach), 2 excluded by
  // the periodic rule (ucl_, clusters.cpp).
  int probe(std::int32_t y, bool periodic_rule);
  // clusters(): can the vertices `set` (a failed probe's reach) be given potentials that agree
  // with the cluster's (cpot_) on every edge of the pebble graph among them? (clusters.cpp)
  bool place(const std::vector<std::int32_t>& set);
  void flood(std::size_t e0, bool need_balance, const std::vector<std::int32_t>& init,
             const std::vector<std::int64_t>& start, const std::vector<std::int32_t>& adj,
             std::vector<std::int64_t>& label, std::int64_t id);

  std::int64_t n_;
  int k_;
  int l_ = 3;  // balanced_trivial
  std::vector<std::uint8_t> peb_;
  std::vector<std::int32_t> out_;                   // k_ slots per vertex: out-edges (pebble graph)
  std::vector<std::int32_t> tail_, head_;           // independent edges, oriented
  std::vector<Gain> gain_;                          // from tail to head
  std::vector<std::int32_t> bond_a_, bond_b_;       // every bond added
  std::vector<std::int32_t> edge_bond_, bond_edge_; // edge -> its bond (-1 virtual); bond -> live edge (-1)
  std::vector<std::int32_t> free_edges_;            // removed edge ids, reused
  std::vector<std::int32_t> bhead_, bnext_;         // per vertex, per bond end (2 bond + side): bonds at it
  // (k,2)-tight components: uroot_ per vertex (-1: none), members as a list (unext_), per root
  // ulast_ (last member), usize_, uhub_ (the vertex every other member's virtual edges go to).
  std::vector<std::int32_t> uroot_, unext_, ulast_, usize_, uhub_;
  std::vector<std::uint32_t> wst_;
  std::uint32_t wstamp_ = 0;
  std::vector<std::int32_t> movers_;
  std::int64_t component_rejections_ = 0, condensed_moves_ = 0;
  std::vector<Gain> bond_gain_;
  std::vector<std::uint32_t> vis_;
  std::uint32_t stamp_ = 0;
  std::vector<std::int32_t> parent_;                // edge (vertex in probe) to a vertex in the current search
  std::vector<std::int32_t> stack_, visited_;
  // Blocks: bpar_ (-1: in none; a root is its own parent), boff_ (potential relative to the
  // parent), per root: balanced (has a balanced tight spanning subgraph with these potentials)
  // or (k,2)-tight, complete (holds every vertex of the set it stands for), size.
  std::vector<std::int32_t> bpar_;
  std::vector<Gain> boff_;
  std::vector<char> bbal_, bcomplete_;
  std::vector<std::int32_t> bsize_;
  std::vector<std::int32_t> rcount_;                // scratch per root in new_block
  std::vector<Gain> rshift_;
  std::vector<char> rok_;
  std::vector<std::uint32_t> rstamp_;
  std::uint32_t rstamp_now_ = 0;
  std::vector<Gain> pot_;                           // potential within the set of balanced()
  std::vector<std::int32_t> local_;                 // scratch index for balanced()
  // clusters(): cstat_ == cstamp_ classifies a vertex for the current cluster: crigid_ 1 member
  // (the members are closed in the pebble graph), 0 excluded (reaches a free pebble, or its
  // tight set with the cluster is unbalanced); searches skip members and stop at excluded ones.
  std::vector<std::uint32_t> cstat_;
  std::vector<char> crigid_;
  std::uint32_t cstamp_ = 0;
  std::vector<std::int32_t> ucl_;                   // (k,2)-tight cluster holding the vertex (-1)
  std::vector<std::uint32_t> utouch_, useen_;       // per such cluster: met by this cluster / this probe
  std::uint32_t useen_stamp_ = 0;
  std::vector<std::uint32_t> ucm_, ucs_;            // per (k,2)-tight component: met by this cluster / this probe
  std::uint32_t ucs_stamp_ = 0;
  std::vector<Gain> cpot_;                          // potential of a cluster member
  std::vector<std::int32_t> members_, queue_, bfs_, reach_, init_;
  std::vector<std::int32_t> pstart_, pnb_, pfill_;  // scratch of place()
  std::vector<Gain> png_;
  std::vector<char> pseen_;
  std::vector<std::int64_t> cluster_sizes_;
  std::int64_t independent_ = 0, unbalanced_tight_ = 0, searches_ = 0, steps_ = 0;
};

enum class ClusterVariant { frictional, frictionless };
const char* to_string(ClusterVariant v);

struct ClusterOptions {
  // frictional (the default for mu > 0; Henkes et al.'s double/single bonds) or frictionless
  // ((2,3) game, one bond per contact; always for mu = 0).
  bool frictionless = false;
  // Frictional game: is a balanced set's rigid rotation a trivial motion (Henkes et al.: 3,
  // the default) or strained (2)? With overlapping disks (xi > 0) a rigid rotation w strains
  // every tangential bond by w xi (docs/rigidity.md), so the equilibrium matrix's rank is that of
  // the game with rotation_trivial = false; the clusters of rigid bodies are Henkes's.
  bool rotation_trivial = true;
};

struct ClusterReport {
  std::string variant;                     // "frictional" or "frictionless"
  int dof_per_particle = -1;               // 3 or 2
  std::int64_t n_particles = -1, n_nonrattlers = -1, n_contacts = -1, n_mobilized = -1;
  std::int64_t bonds = -1;                 // 2 per non-sliding frictional contact, 1 otherwise
  std::int64_t independent_bonds = -1;     // = rank of the matching equilibrium matrix
  std::int64_t redundant_bonds = -1;       // bonds - independent: the self-stress count
  std::int64_t floppy_modes_total = -1;    // k N' - independent
  std::int64_t trivial_modes = -1;         // 2 (translations of the periodic box)
  std::int64_t floppy_modes = -1;          // floppy_modes_total - trivial_modes
  std::int64_t n_clusters = -1;            // every contact is in exactly one
  std::int64_t n_nontrivial_clusters = -1; // with 3 or more particles
  std::int64_t largest_size = -1;          // particles of the largest cluster
  double largest_fraction = core::kNaN;    // largest_size / N (all particles)
  std::vector<std::int64_t> contact_cluster;   // per packing contact, -1 outside the network
  std::vector<std::int64_t> cluster_size;      // particles per cluster, by cluster id
  std::vector<std::int64_t> size_histogram;    // [s] = clusters with s particles (s >= 2)
  std::vector<std::int64_t> particle_cluster;  // per particle: its largest cluster (-1: none)
  std::int64_t unbalanced_tight_events = -1;
  std::int64_t pebble_searches = -1, search_steps = -1;
  double game_s = core::kNaN, clusters_s = core::kNaN, total_s = core::kNaN;
};

// The pebble game on the network's Nc contacts among its N' non-rattlers. Frictional when the
// network is (mu > 0) unless opt.frictionless.
ClusterReport rigid_clusters(const ForceNetwork& net, const ClusterOptions& opt);

}  // namespace jamkit::network
