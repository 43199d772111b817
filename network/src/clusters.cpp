// The pebble game with image shifts, and rigid clusters (docs/rigidity.md, "Rigid clusters:
// the pebble game"). Counting rule on the periodic box: a set S of bonds is independent when
// every non-empty subset Y has |Y| <= k |V(Y)| - 3 if Y is balanced (every cycle of Y has zero
// net image shift: Y unwraps into the plane, where it has 3 rigid motions) and
// |Y| <= k |V(Y)| - 2 otherwise (only the 2 translations survive on a fixed torus).
//
// The game keeps k pebbles per vertex (free degrees of freedom) and orients every independent
// bond away from the vertex whose pebble covers it. A new bond (a, b):
//   - 4 pebbles gathered on a and b: no (k,3)-tight set holds both; independent.
//   - 3 gathered: the vertices the failed search reached form the smallest (k,3)-tight set R
//     holding a and b. The bond is redundant iff R is balanced and the bond's shift equals the
//     potential difference of b and a in R (then R + bond is a balanced set over its count).
//     Otherwise it is independent and R + bond is rigid and unbalanced.
//   - 2 or fewer: a and b lie in a (k,2)-tight set, rigid and unbalanced; redundant.
// Every such R is rigid afterwards and stays so when bonds are added; it joins the known rigid
// "blocks" (union-find with potentials, new_block), so later bonds inside a block are decided
// without a search. The (k,2)-tight sets are kept exactly, as vertex-disjoint components whose
// edges are re-wired into stars (condense), so that searches cross them in O(1).
#include "jamkit/network/clusters.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "jamkit/core/timer.hpp"

namespace jamkit::network {

PebbleGame::PebbleGame(std::int64_t n_vertices, int pebbles_per_vertex, int balanced_trivial)
    : n_(n_vertices), k_(pebbles_per_vertex), l_(balanced_trivial) {
  if (n_vertices < 0 || pebbles_per_vertex < 2 || pebbles_per_vertex > 3 || balanced_trivial < 2 || balanced_trivial > 3)
    throw std::invalid_argument("PebbleGame: n >= 0, 2 or 3 pebbles per vertex, 2 or 3 trivial motions");
  const auto n = static_cast<std::size_t>(n_);
  peb_.assign(n, static_cast<std::uint8_t>(k_));
  out_.assign(n * static_cast<std::size_t>(k_), -1);
  vis_.assign(n, 0);
  parent_.assign(n, -1);
  bpar_.assign(n, -1);
  boff_.assign(n, Gain{0, 0});
  bbal_.assign(n, 0);
  bcomplete_.assign(n, 0);
  bsize_.assign(n, 0);
  pot_.assign(n, Gain{0, 0});
  bhead_.assign(n, -1);
  uroot_.assign(n, -1);
  unext_.assign(n, -1);
  ulast_.assign(n, -1);
  usize_.assign(n, 0);
  uhub_.assign(n, -1);
  wst_.assign(n, 0);
}

std::int64_t PebbleGame::free_pebbles() const { return k_ * n_ - independent_; }

void PebbleGame::insert_edge(std::int32_t tail, std::int32_t head, Gain g, std::int32_t bond) {
  assert(peb_[static_cast<std::size_t>(tail)] > 0);
  std::int32_t e;
  if (!free_edges_.empty()) {
    e = free_edges_.back();
    free_edges_.pop_back();
    const auto ue = static_cast<std::size_t>(e);
    tail_[ue] = tail, head_[ue] = head, gain_[ue] = g, edge_bond_[ue] = bond;
  } else {
    e = static_cast<std::int32_t>(tail_.size());
    tail_.push_back(tail), head_.push_back(head), gain_.push_back(g), edge_bond_.push_back(bond);
  }
  if (bond >= 0) bond_edge_[static_cast<std::size_t>(bond)] = e;
  const auto t = static_cast<std::size_t>(tail);
  out_[t * static_cast<std::size_t>(k_) + static_cast<std::size_t>(k_ - peb_[t])] = e;
  --peb_[t];
}

void PebbleGame::remove_edge(std::int32_t e) {
  const auto ue = static_cast<std::size_t>(e);
  const auto a = static_cast<std::size_t>(tail_[ue]);
  const auto k = static_cast<std::size_t>(k_);
  const std::size_t deg = k - peb_[a];
  for (std::size_t s = 0; s < deg; ++s)
    if (out_[a * k + s] == e) {
      out_[a * k + s] = out_[a * k + deg - 1];
      out_[a * k + deg - 1] = -1;
      break;
    }
  ++peb_[a];
  if (edge_bond_[ue] >= 0) bond_edge_[static_cast<std::size_t>(edge_bond_[ue])] = -1;
  edge_bond_[ue] = -1;
  free_edges_.push_back(e);
}

void PebbleGame::reverse(std::int32_t e) {
  const auto ue = static_cast<std::size_t>(e);
  const auto a = static_cast<std::size_t>(tail_[ue]), b = static_cast<std::size_t>(head_[ue]);
  const auto k = static_cast<std::size_t>(k_);
  // Remove e from a's out-edges (the pebble covering it returns to a) ...
  const std::size_t deg_a = k - peb_[a];
  for (std::size_t s = 0; s < deg_a; ++s)
    if (out_[a * k + s] == e) {
      out_[a * k + s] = out_[a * k + deg_a - 1];
      out_[a * k + deg_a - 1] = -1;
      break;
    }
  ++peb_[a];
  // ... and cover it with one of b's.
  assert(peb_[b] > 0);
  out_[b * k + (k - peb_[b])] = e;
  --peb_[b];
  std::swap(tail_[ue], head_[ue]);
  gain_[ue] = Gain{-gain_[ue][0], -gain_[ue][1]};
}

bool PebbleGame::search(std::int32_t from) {
  ++searches_;
  const auto k = static_cast<std::size_t>(k_);
  stack_.clear();
  stack_.push_back(from);
  while (!stack_.empty()) {
    const auto x = static_cast<std::size_t>(stack_.back());
    stack_.pop_back();
    const std::size_t deg = k - peb_[x];
    for (std::size_t s = 0; s < deg; ++s) {
      const std::int32_t e = out_[x * k + s];
      const auto y = static_cast<std::size_t>(head_[static_cast<std::size_t>(e)]);
      if (vis_[y] == stamp_) continue;
      ++steps_;
      vis_[y] = stamp_;
      parent_[y] = e;
      visited_.push_back(static_cast<std::int32_t>(y));
      if (peb_[y] > 0) {
        // Bring the pebble to `from`: reverse the path, last edge first.
        std::size_t z = y;
        while (z != static_cast<std::size_t>(from)) {
          const std::int32_t pe = parent_[z];
          const auto t = static_cast<std::size_t>(tail_[static_cast<std::size_t>(pe)]);
          reverse(pe);
          z = t;
        }
        return true;
      }
      stack_.push_back(static_cast<std::int32_t>(y));
    }
  }
  return false;
}

bool PebbleGame::gather(std::int32_t u, std::int32_t v, int target) {
  const auto uu = static_cast<std::size_t>(u), uv = static_cast<std::size_t>(v);
  while (peb_[uu] + peb_[uv] < target) {
    ++stamp_;
    vis_[uu] = vis_[uv] = stamp_;
    visited_.clear();
    if (peb_[uu] < k_ && search(u)) continue;
    if (peb_[uv] < k_ && search(v)) continue;
    return false;  // vis_ == stamp_ marks the reach set of u and v
  }
  return true;
}

bool PebbleGame::balanced(const std::vector<std::int32_t>& set, std::int32_t root) {
  // The set is closed under the pebble graph's out-edges (a failed search's reach): its edges
  // are the out-edges of its vertices. Undirected local adjacency, then a BFS of potentials.
  const auto k = static_cast<std::size_t>(k_);
  const std::size_t m = set.size();
  if (local_.size() != vis_.size()) local_.assign(vis_.size(), -1);
  for (std::size_t q = 0; q < m; ++q) local_[static_cast<std::size_t>(set[q])] = static_cast<std::int32_t>(q);
  std::vector<std::int32_t> start(m + 1, 0);
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    for (std::size_t s = 0; s < k - peb_[ux]; ++s) {
      const auto y = static_cast<std::size_t>(head_[static_cast<std::size_t>(out_[ux * k + s])]);
      ++start[static_cast<std::size_t>(local_[ux]) + 1];
      ++start[static_cast<std::size_t>(local_[y]) + 1];
    }
  }
  for (std::size_t q = 0; q < m; ++q) start[q + 1] += start[q];
  std::vector<std::int32_t> nb(static_cast<std::size_t>(start[m]));
  std::vector<Gain> ng(nb.size());
  std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    for (std::size_t s = 0; s < k - peb_[ux]; ++s) {
      const auto e = static_cast<std::size_t>(out_[ux * k + s]);
      const std::int32_t lx = local_[ux], ly = local_[static_cast<std::size_t>(head_[e])];
      const Gain g = gain_[e];
      nb[static_cast<std::size_t>(fill[static_cast<std::size_t>(lx)]++)] = ly;
      ng[static_cast<std::size_t>(fill[static_cast<std::size_t>(lx)] - 1)] = g;
      nb[static_cast<std::size_t>(fill[static_cast<std::size_t>(ly)]++)] = lx;
      ng[static_cast<std::size_t>(fill[static_cast<std::size_t>(ly)] - 1)] = Gain{-g[0], -g[1]};
    }
  }
  std::vector<char> seen;
  std::vector<std::int32_t> queue;
  const bool ok = spread_potentials(set, start, nb, ng, local_[static_cast<std::size_t>(root)], queue, seen);
  for (std::int32_t x : set) local_[static_cast<std::size_t>(x)] = -1;
  return ok;
}

bool PebbleGame::spread_potentials(const std::vector<std::int32_t>& set, const std::vector<std::int32_t>& start,
                                   const std::vector<std::int32_t>& nb, const std::vector<Gain>& ng,
                                   std::int32_t from, std::vector<std::int32_t>& queue, std::vector<char>& seen) {
  seen.assign(set.size(), 0);
  queue.assign(1, from);
  seen[static_cast<std::size_t>(from)] = 1;
  pot_[static_cast<std::size_t>(set[static_cast<std::size_t>(from)])] = Gain{0, 0};
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const auto lx = static_cast<std::size_t>(queue[h]);
    const Gain px = pot_[static_cast<std::size_t>(set[lx])];
    for (auto q = static_cast<std::size_t>(start[lx]); q < static_cast<std::size_t>(start[lx + 1]); ++q) {
      const auto ly = static_cast<std::size_t>(nb[q]);
      const Gain want{px[0] + ng[q][0], px[1] + ng[q][1]};
      Gain& py = pot_[static_cast<std::size_t>(set[ly])];
      if (!seen[ly]) {
        seen[ly] = 1, py = want;
        queue.push_back(static_cast<std::int32_t>(ly));
      } else if (py != want) {
        return false;
      }
    }
  }
  return true;
}

std::int32_t PebbleGame::find(std::int32_t x) {
  // Path halving would lose the offsets; full compression in two passes keeps them.
  std::int32_t r = x;
  Gain acc{0, 0};
  while (bpar_[static_cast<std::size_t>(r)] != r) {
    const Gain o = boff_[static_cast<std::size_t>(r)];
    acc = Gain{acc[0] + o[0], acc[1] + o[1]};
    r = bpar_[static_cast<std::size_t>(r)];
  }
  // acc = potential of x relative to r; rewrite the path to point at r.
  std::int32_t y = x;
  Gain rest = acc;
  while (y != r) {
    const auto uy = static_cast<std::size_t>(y);
    const std::int32_t next = bpar_[uy];
    const Gain o = boff_[uy];
    bpar_[uy] = r, boff_[uy] = rest;
    rest = Gain{rest[0] - o[0], rest[1] - o[1]};
    y = next;
  }
  return r;
}

// A tight set R found by a failed search (closed, `l` pebbles, all on the new bond's ends) joins
// the known blocks: R and a block B sharing s vertices, s >= 2 (k = 2) or s >= 1 (k = 3, a disk
// with its rotation is a rigid body), span a rigid set: k|R u B| - 2 independent bonds when
// either is (k,2)-tight, and a balanced one when both are balanced with potentials that agree
// on the shared vertices up to one shift (checked only when B holds all its vertices; otherwise
// they are not merged). A vertex stays in one block: R's vertices in blocks it does not merge
// with stay there (R's block then misses them and is marked incomplete). Every block is a subset
// of a rigid set with those properties, so a bond with both ends in one block is decided
// without a search: redundant when the block is (k,2)-tight, or balanced and the bond's shift
// is the potential difference; searched otherwise.
void PebbleGame::new_block(const std::vector<std::int32_t>& set, bool is_balanced) {
  if (rcount_.size() != bpar_.size()) {
    rcount_.assign(bpar_.size(), 0);
    rshift_.assign(bpar_.size(), Gain{0, 0});
    rok_.assign(bpar_.size(), 0);
    rstamp_.assign(bpar_.size(), 0);
  }
  ++rstamp_now_;
  const int thr = k_ == 3 ? 1 : 2;
  // Roots met, with the shift pot_R - pot_B on the shared vertices (consistent or not).
  std::vector<std::int32_t> roots;
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    if (bpar_[ux] < 0) continue;
    const std::int32_t r = find(x);
    const auto ur = static_cast<std::size_t>(r);
    const Gain px = r == x ? Gain{0, 0} : boff_[ux];
    const Gain sh{pot_[ux][0] - px[0], pot_[ux][1] - px[1]};
    if (rstamp_[ur] != rstamp_now_) {
      rstamp_[ur] = rstamp_now_, rcount_[ur] = 0, rshift_[ur] = sh, rok_[ur] = 1;
      roots.push_back(r);
    } else if (rshift_[ur] != sh) {
      rok_[ur] = 0;
    }
    ++rcount_[ur];
  }
  // Which blocks merge with R.
  bool bal = is_balanced, complete = true;
  std::int32_t r0 = -1;
  Gain c0{0, 0};
  for (std::int32_t r : roots) {
    const auto ur = static_cast<std::size_t>(r);
    bool merge = rcount_[ur] >= thr;
    if (merge && is_balanced && bbal_[ur]) merge = bcomplete_[ur] && rok_[ur];
    if (!merge) {
      rok_[ur] = 2;  // kept apart
      complete = false;
      continue;
    }
    rok_[ur] = 3;  // merged
    if (!bbal_[ur]) bal = false;
    if (!bcomplete_[ur]) complete = false;
    if (r0 < 0 || bsize_[ur] > bsize_[static_cast<std::size_t>(r0)]) r0 = r, c0 = rshift_[ur];
  }
  if (r0 < 0) {  // a new root: R's first vertex in no block
    for (std::int32_t x : set)
      if (bpar_[static_cast<std::size_t>(x)] < 0) {
        r0 = x;
        c0 = pot_[static_cast<std::size_t>(x)];
        const auto ux = static_cast<std::size_t>(x);
        bpar_[ux] = x, boff_[ux] = Gain{0, 0}, bsize_[ux] = 1;
        break;
      }
    if (r0 < 0) return;  // every vertex of R stays in a block it does not merge with
  }
  // Potentials of the merged block in r0's frame: pot_new = pot_R - c0 (pot_R = pot_B + shift_B).
  const auto u0 = static_cast<std::size_t>(r0);
  for (std::int32_t r : roots) {
    const auto ur = static_cast<std::size_t>(r);
    if (rok_[ur] != 3 || r == r0) continue;
    bpar_[ur] = r0;
    boff_[ur] = bal ? Gain{rshift_[ur][0] - c0[0], rshift_[ur][1] - c0[1]} : Gain{0, 0};
    bsize_[u0] += bsize_[ur];
  }
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    if (bpar_[ux] >= 0) continue;
    bpar_[ux] = r0;
    boff_[ux] = bal ? Gain{pot_[ux][0] - c0[0], pot_[ux][1] - c0[1]} : Gain{0, 0};
    ++bsize_[u0];
  }
  bbal_[u0] = bal ? 1 : 0;
  bcomplete_[u0] = complete ? 1 : 0;
}

bool PebbleGame::add_bond(std::int32_t a, std::int32_t b, std::int32_t gx, std::int32_t gy) {
  if (a < 0 || b < 0 || a >= n_ || b >= n_) throw std::out_of_range("PebbleGame::add_bond: vertex out of range");
  const Gain g{gx, gy};
  const auto bond = static_cast<std::int32_t>(bond_a_.size());
  bond_a_.push_back(a), bond_b_.push_back(b), bond_gain_.push_back(g), bond_edge_.push_back(-1);
  // bnext_ is indexed by 2 bond + side: a bond to the vertex's own image keeps its two slots
  // (unlinked), or every later bond's slots would point at the wrong bonds.
  if (a == b) {  // it constrains nothing on the torus
    bnext_.push_back(-1), bnext_.push_back(-1);
    return false;
  }
  const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
  bnext_.push_back(bhead_[ua]), bhead_[ua] = 2 * bond;
  bnext_.push_back(bhead_[ub]), bhead_[ub] = 2 * bond + 1;
  // Both ends in one (k,2)-tight component: every bond among its vertices is redundant.
  if (uroot_[ua] >= 0 && uroot_[ua] == uroot_[ub]) {
    ++component_rejections_;
    return false;
  }
  // Inside a known rigid set: redundant when that set is (k,2)-tight, or balanced and the bond
  // agrees with its potentials (an inconsistent bond may still be independent: searched).
  if (bpar_[ua] >= 0 && bpar_[ub] >= 0) {
    const std::int32_t ra = find(a), rb = find(b);
    if (ra == rb) {
      if (!bbal_[static_cast<std::size_t>(ra)]) return false;
      const Gain pa = ra == a ? Gain{0, 0} : boff_[ua], pb = rb == b ? Gain{0, 0} : boff_[ub];
      if (Gain{pb[0] - pa[0], pb[1] - pa[1]} == g) return false;
    }
  }
  const auto accept = [&] {
    if (peb_[ua] > 0) insert_edge(a, b, g, bond);
    else insert_edge(b, a, Gain{-g[0], -g[1]}, bond);
    ++independent_;
    return true;
  };
  if (gather(a, b, l_ + 1)) return accept();
  const int have = peb_[ua] + peb_[ub];
  std::vector<std::int32_t> reach{a, b};
  reach.insert(reach.end(), visited_.begin(), visited_.end());
  if (have < l_ || l_ == 2) {  // a (k,2)-tight set holds a and b: rigid
    new_block(reach, false);
    condense(reach);
    return false;
  }
  // reach is the smallest (k,3)-tight set holding a and b.
  if (balanced(reach, a)) {
    const Gain d{pot_[ub][0] - pot_[ua][0], pot_[ub][1] - pot_[ua][1]};
    if (d == g) {
      new_block(reach, true);
      return false;
    }
  }
  accept();
  new_block(reach, false);  // reach + bond: k|V| - 2 bonds, unbalanced, rigid
  condense(reach);
  return true;
}

// Component maintenance with condensation (docs/rigidity.md). `set` is (k,2)-tight: closed
// under the pebble graph, k|set| - 2 independent edges among its vertices. Every component it
// meets is (k,2)-tight too, and two (k,2)-tight sets sharing a vertex have a (k,2)-tight union
// (k|A| - 2 + k|B| - 2 - (k|A n B| - 2) edges at least), so the components are vertex-disjoint
// and the union W is one. W is rigid and unbalanced: every bond among its vertices, whatever
// its shift, lies in the span of its edges. So any other independent set of k|W| - 2 edges among
// W's vertices spans the same, and replacing W's edges by it changes no later decision of the
// game. The new one: the largest component C0 met keeps its edges; every other vertex x of W
// (the "movers") loses its edges inside W and gets k edges to C0's hub h (k = 2: shifts 0 and
// (1, 0), an unbalanced pair; k = 3: three of shift 0), a vertex added with k edges, which keeps
// the set independent and (k,2)-tight (a new component: h alone, the first mover gets one edge
// more for k = 3, of shift (1, 0): 3|W| - 2). Every member then has its k edges to h or from
// it, so a search entering W meets h, its at most k out-edges and their heads: O(1) vertices of
// W, however large. Each mover costs its bonds; union by size moves a vertex O(log N) times.
void PebbleGame::condense(const std::vector<std::int32_t>& set) {
  const auto k = static_cast<std::size_t>(k_);
  std::vector<std::int32_t> roots;
  for (std::int32_t x : set)
    if (uroot_[static_cast<std::size_t>(x)] >= 0) roots.push_back(uroot_[static_cast<std::size_t>(x)]);
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
  std::int32_t r0 = -1;
  for (std::int32_t r : roots)
    if (r0 < 0 || usize_[static_cast<std::size_t>(r)] > usize_[static_cast<std::size_t>(r0)]) r0 = r;
  ++wstamp_;
  movers_.clear();
  for (std::int32_t r : roots)  // (C0's own vertices are not visited: uroot_ == r0 marks them)
    if (r != r0)
      for (std::int32_t x = r; x >= 0; x = unext_[static_cast<std::size_t>(x)]) {
        wst_[static_cast<std::size_t>(x)] = wstamp_;
        movers_.push_back(x);
      }
  for (std::int32_t x : set)
    if (uroot_[static_cast<std::size_t>(x)] < 0) {
      wst_[static_cast<std::size_t>(x)] = wstamp_;
      movers_.push_back(x);
    }
  const bool fresh = r0 < 0;
  const std::int32_t hub = fresh ? movers_[0] : uhub_[static_cast<std::size_t>(r0)];
  const auto inside = [&](std::int32_t y) {
    return wst_[static_cast<std::size_t>(y)] == wstamp_ || (r0 >= 0 && uroot_[static_cast<std::size_t>(y)] == r0);
  };
  // The movers' edges inside W: their out-edges, and edges into them from C0 (a real bond: C0's
  // virtual edges stay among C0's vertices).
  for (std::int32_t x : movers_) {
    const auto ux = static_cast<std::size_t>(x);
    for (std::size_t s = k - peb_[ux]; s-- > 0;) {
      const std::int32_t e = out_[ux * k + s];
      if (inside(head_[static_cast<std::size_t>(e)])) remove_edge(e);
    }
  }
  for (std::int32_t x : movers_)
    for (std::int32_t slot = bhead_[static_cast<std::size_t>(x)]; slot >= 0; slot = bnext_[static_cast<std::size_t>(slot)]) {
      const std::int32_t e = bond_edge_[static_cast<std::size_t>(slot >> 1)];
      if (e >= 0 && head_[static_cast<std::size_t>(e)] == x && inside(tail_[static_cast<std::size_t>(e)])) remove_edge(e);
    }
  if (fresh) {
    r0 = hub;
    const auto uh = static_cast<std::size_t>(hub);
    uroot_[uh] = hub, unext_[uh] = -1, ulast_[uh] = hub, usize_[uh] = 1, uhub_[uh] = hub;
  }
  const auto u0 = static_cast<std::size_t>(r0);
  // An edge x - h: covered by x's pebble or h's, fetched by a search if neither has one (one is
  // reachable: the edges so far are part of an independent set).
  const auto link = [&](std::int32_t x, Gain g) {
    const auto ux = static_cast<std::size_t>(x), uh = static_cast<std::size_t>(hub);
    if (peb_[ux] == 0 && peb_[uh] == 0) {
      ++stamp_;
      vis_[ux] = vis_[uh] = stamp_;
      visited_.clear();
      if (!search(x) && !search(hub)) throw std::logic_error("PebbleGame::condense: no pebble for a component's edge");
    }
    if (peb_[ux] > 0) insert_edge(x, hub, g);
    else insert_edge(hub, x, Gain{-g[0], -g[1]});
  };
  bool first = fresh;
  for (std::int32_t x : movers_) {
    if (x == hub) continue;
    const auto ux = static_cast<std::size_t>(x);
    uroot_[ux] = r0, unext_[ux] = -1;
    unext_[static_cast<std::size_t>(ulast_[u0])] = x, ulast_[u0] = x;
    ++usize_[u0];
    ++condensed_moves_;
    if (k_ == 2) {
      link(x, Gain{0, 0});
      link(x, Gain{1, 0});
    } else {
      for (int j = 0; j < 3; ++j) link(x, Gain{0, 0});
      if (first) link(x, Gain{1, 0});
    }
    first = false;
  }
}

int PebbleGame::probe(std::int32_t y, bool periodic_rule) {
  ++searches_;
  const auto k = static_cast<std::size_t>(k_);
  const auto excluded = [&](std::size_t w) { return cstat_[w] == cstamp_ && crigid_[w] == 0; };
  const auto member = [&](std::size_t w) { return cstat_[w] == cstamp_ && crigid_[w] == 1; };
  // Marks the discovery path from w back to y excluded (each of them reaches what w reaches).
  const auto exclude_path = [&](std::size_t w) {
    for (std::int32_t z = static_cast<std::int32_t>(w); z >= 0; z = parent_[static_cast<std::size_t>(z)])
      cstat_[static_cast<std::size_t>(z)] = cstamp_, crigid_[static_cast<std::size_t>(z)] = 0;
  };
  ++useen_stamp_;
  const auto meets = [&](std::size_t w) {  // the periodic rule of clusters(): true = excluded
    const std::int32_t g = ucl_[w];
    if (g < 0) return false;
    const auto ug = static_cast<std::size_t>(g);
    if (utouch_[ug] == cstamp_ || useen_[ug] == useen_stamp_) return true;
    useen_[ug] = useen_stamp_;
    return false;
  };
  const auto uy = static_cast<std::size_t>(y);
  vis_[uy] = stamp_;
  parent_[uy] = -1;
  if (periodic_rule && meets(uy)) return 2;
  stack_.clear();
  stack_.push_back(y);
  while (!stack_.empty()) {
    const auto x = static_cast<std::size_t>(stack_.back());
    stack_.pop_back();
    const std::size_t deg = k - peb_[x];
    for (std::size_t s = 0; s < deg; ++s) {
      const auto w = static_cast<std::size_t>(head_[static_cast<std::size_t>(out_[x * k + s])]);
      if (vis_[w] == stamp_ || member(w)) continue;
      ++steps_;
      vis_[w] = stamp_;
      parent_[w] = static_cast<std::int32_t>(x);
      if (peb_[w] > 0 || excluded(w)) {
        exclude_path(w);
        return 1;
      }
      visited_.push_back(static_cast<std::int32_t>(w));
      if (periodic_rule && meets(w)) return 2;
      stack_.push_back(static_cast<std::int32_t>(w));
    }
  }
  return 0;
}

// Potentials of the vertices `set` (a failed probe's reach, no member among them) that make
// every edge of the pebble graph among them and the cluster's members agree with the members'
// potentials cpot_ (docs/rigidity.md). The members are closed (their out-edges stay among them)
// and so is set plus the members, so the edges to check are the out-edges of set. False when
// some cycle through them has a non-zero shift: the tight set winds. On success cpot_ holds the
// potentials of set.
bool PebbleGame::place(const std::vector<std::int32_t>& set) {
  const auto k = static_cast<std::size_t>(k_);
  const std::size_t m = set.size();
  if (local_.size() != vis_.size()) local_.assign(vis_.size(), -1);
  for (std::size_t q = 0; q < m; ++q) local_[static_cast<std::size_t>(set[q])] = static_cast<std::int32_t>(q);
  // Undirected adjacency among set (an edge x -> h with h in set in both lists); edges to members
  // are the anchors.
  std::vector<std::int32_t>& first = pstart_;
  first.assign(m + 1, 0);
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    for (std::size_t s = 0; s < k - peb_[ux]; ++s) {
      const std::int32_t lh = local_[static_cast<std::size_t>(head_[static_cast<std::size_t>(out_[ux * k + s])])];
      if (lh < 0) continue;
      ++first[static_cast<std::size_t>(local_[ux]) + 1];
      ++first[static_cast<std::size_t>(lh) + 1];
    }
  }
  for (std::size_t q = 0; q < m; ++q) first[q + 1] += first[q];
  pnb_.resize(static_cast<std::size_t>(first[m]));
  png_.resize(pnb_.size());
  pfill_.assign(first.begin(), first.end() - 1);
  for (std::int32_t x : set) {
    const auto ux = static_cast<std::size_t>(x);
    for (std::size_t s = 0; s < k - peb_[ux]; ++s) {
      const auto e = static_cast<std::size_t>(out_[ux * k + s]);
      const std::int32_t lx = local_[ux], lh = local_[static_cast<std::size_t>(head_[e])];
      if (lh < 0) continue;
      const Gain g = gain_[e];
      const auto fx = static_cast<std::size_t>(pfill_[static_cast<std::size_t>(lx)]++);
      pnb_[fx] = lh, png_[fx] = g;
      const auto fh = static_cast<std::size_t>(pfill_[static_cast<std::size_t>(lh)]++);
      pnb_[fh] = lx, png_[fh] = Gain{-g[0], -g[1]};
    }
  }
  // Potentials within set from set[0] (the reach of one vertex is connected through its edges),
  // then the one shift that the edges to the members must all give.
  bool ok = spread_potentials(set, first, pnb_, png_, 0, bfs_, pseen_);
  ok = ok && bfs_.size() == m;
  bool anchored = false;
  Gain shift{0, 0};
  for (std::size_t q = 0; q < m && ok; ++q) {
    const auto ux = static_cast<std::size_t>(set[q]);
    for (std::size_t s = 0; s < k - peb_[ux] && ok; ++s) {
      const auto e = static_cast<std::size_t>(out_[ux * k + s]);
      const auto uh = static_cast<std::size_t>(head_[e]);
      if (local_[uh] >= 0) continue;
      assert(cstat_[uh] == cstamp_ && crigid_[uh] == 1);  // set plus the members is closed
      // cpot_[h] = pot_[x] + gain + shift
      const Gain c{cpot_[uh][0] - gain_[e][0] - pot_[ux][0], cpot_[uh][1] - gain_[e][1] - pot_[ux][1]};
      if (!anchored) anchored = true, shift = c;
      else if (c != shift) ok = false;
    }
  }
  ok = ok && anchored;
  if (ok)
    for (std::int32_t x : set) {
      const auto ux = static_cast<std::size_t>(x);
      cpot_[ux] = Gain{pot_[ux][0] + shift[0], pot_[ux][1] + shift[1]};
    }
  for (std::int32_t x : set) local_[static_cast<std::size_t>(x)] = -1;
  return ok;
}

// One cluster, from bond e0 with its ends' pebbles pinned (docs/rigidity.md): grows over the
// bonds; a neighbour joins when no free pebble is reachable from it (the pebble graph is not
// changed: reachability is all that is asked), with the failed search's reach V_w. With 2
// pinned that is all. With 3 pinned the cluster starts as the smallest tight set R holding the
// bond's ends (`init`, balanced, potentials in pot_), and V_w joins only if the edges of the
// pebble graph among V_w and the cluster stay balanced (place): the tight set V_w u R winds
// around the box otherwise, and keeps one internal motion.
void PebbleGame::flood(std::size_t e0, bool need_balance, const std::vector<std::int32_t>& init,
                       const std::vector<std::int64_t>& start, const std::vector<std::int32_t>& adj,
                       std::vector<std::int64_t>& label, std::int64_t id) {
  const std::int32_t u = bond_a_[e0], v = bond_b_[e0];
  const auto uu = static_cast<std::size_t>(u), uv = static_cast<std::size_t>(v);
  const auto other = [&](std::size_t e, std::int32_t x) { return bond_a_[e] == x ? bond_b_[e] : bond_a_[e]; };
  const auto in_members = [&](std::int32_t y) {
    return cstat_[static_cast<std::size_t>(y)] == cstamp_ && crigid_[static_cast<std::size_t>(y)] == 1;
  };
  const auto touch = [&](std::int32_t x) {
    if (need_balance && ucl_[static_cast<std::size_t>(x)] >= 0) utouch_[static_cast<std::size_t>(ucl_[static_cast<std::size_t>(x)])] = cstamp_;
    if (need_balance && uroot_[static_cast<std::size_t>(x)] >= 0) ucm_[static_cast<std::size_t>(uroot_[static_cast<std::size_t>(x)])] = cstamp_;
  };
  const auto mark = [&](std::int32_t x) {
    cstat_[static_cast<std::size_t>(x)] = cstamp_, crigid_[static_cast<std::size_t>(x)] = 1;
    members_.push_back(x), queue_.push_back(x);
    touch(x);
  };
  members_.clear(), queue_.clear();
  for (std::int32_t x : init) {
    if (need_balance) cpot_[static_cast<std::size_t>(x)] = pot_[static_cast<std::size_t>(x)];
    mark(x);
  }
  for (std::size_t h = 0; h < queue_.size(); ++h) {
    const std::int32_t x = queue_[h];
    for (auto s = start[static_cast<std::size_t>(x)]; s < start[static_cast<std::size_t>(x) + 1]; ++s) {
      const auto ex = static_cast<std::size_t>(adj[static_cast<std::size_t>(s)]);
      const std::int32_t y = other(ex, x);
      const auto uy = static_cast<std::size_t>(y);
      if (cstat_[uy] == cstamp_) continue;
      if (peb_[uy] > 0) {
        cstat_[uy] = cstamp_, crigid_[uy] = 0;  // floppy with respect to (u, v)
        continue;
      }
      ++stamp_;
      vis_[uu] = vis_[uv] = stamp_;
      visited_.clear();
      const int found = probe(y, need_balance && k_ == 2);
      if (found != 0) {
        if (found == 2) ++unbalanced_tight_;
        cstat_[uy] = cstamp_, crigid_[uy] = 0;  // floppy with respect to (u, v), or periodic rule
        continue;
      }
      if (!need_balance) {
        mark(y);
        for (std::int32_t w : visited_)
          if (!in_members(w)) mark(w);
        continue;
      }
      // With 3 pinned, a tight set holding two vertices of a (k,2)-tight component (with the
      // cluster's) is unbalanced: the component's edges among them are (docs/rigidity.md). A
      // shortcut of the check below, which sees the same in the component's star edges.
      ++ucs_stamp_;
      bool two = false;
      const auto meet = [&](std::int32_t z) {
        const std::int32_t c = uroot_[static_cast<std::size_t>(z)];
        if (c < 0) return;
        const auto uc = static_cast<std::size_t>(c);
        if (ucm_[uc] == cstamp_ || ucs_[uc] == ucs_stamp_) two = true;
        ucs_[uc] = ucs_stamp_;
      };
      meet(y);
      for (std::int32_t w : visited_) meet(w);
      // V_w: y and the vertices its probe reached (none of them a member: members are skipped).
      reach_.assign(1, y);
      reach_.insert(reach_.end(), visited_.begin(), visited_.end());
      if (two || !place(reach_)) {  // the tight set with w winds around the box: w is not rigid with (u, v)
        ++unbalanced_tight_;
        cstat_[uy] = cstamp_, crigid_[uy] = 0;
        continue;
      }
      for (std::int32_t z : reach_) mark(z);
    }
  }
  for (std::int32_t x : members_)
    for (auto s = start[static_cast<std::size_t>(x)]; s < start[static_cast<std::size_t>(x) + 1]; ++s) {
      const auto e = static_cast<std::size_t>(adj[static_cast<std::size_t>(s)]);
      if (label[e] < 0 && bond_a_[e] != bond_b_[e] && in_members(other(e, x))) label[e] = id;
    }
  label[e0] = id;
  if (!need_balance && l_ == 3)  // a (k,2)-tight cluster: its vertices, for the periodic rule
    for (std::int32_t x : members_) ucl_[static_cast<std::size_t>(x)] = static_cast<std::int32_t>(id);
  cluster_sizes_.push_back(static_cast<std::int64_t>(members_.size()));
}

// Rigid clusters (Jacobs & Hendrickson; docs/rigidity.md): two bonds share a cluster when one
// rigid body holds the ends of both, a property of the bond set (not of the order they were
// played in). Two passes over the bonds: first the clusters with only 2 pebbles on the bond's
// ends ((k,2)-tight sets: rigid, unbalanced, vertex-disjoint), then the others (3 pinned: the
// union of the balanced tight sets holding the bond; none when the smallest one winds). The periodic rule of the second pass: a balanced tight cluster C shares at most one
// vertex with any (k,2)-tight cluster G (two shared vertices would make C u G (k,2)-tight, and
// the bond's ends could not hold 3 pebbles), so once C holds a vertex of G the others are out,
// and a search that meets them (or two vertices of one G) is ended: its start is not in C.
// Ids are then given in the order of each cluster's lowest bond.
std::vector<std::int64_t> PebbleGame::clusters() {
  const auto n = static_cast<std::size_t>(n_);
  const std::size_t nb = bond_a_.size();
  cluster_sizes_.clear();
  // Undirected adjacency of every bond (independent and redundant).
  std::vector<std::int64_t> start(n + 1, 0);
  for (std::size_t e = 0; e < nb; ++e) ++start[static_cast<std::size_t>(bond_a_[e]) + 1], ++start[static_cast<std::size_t>(bond_b_[e]) + 1];
  for (std::size_t q = 0; q < n; ++q) start[q + 1] += start[q];
  std::vector<std::int32_t> adj(static_cast<std::size_t>(start[n]));
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t e = 0; e < nb; ++e) {
      adj[static_cast<std::size_t>(fill[static_cast<std::size_t>(bond_a_[e])]++)] = static_cast<std::int32_t>(e);
      adj[static_cast<std::size_t>(fill[static_cast<std::size_t>(bond_b_[e])]++)] = static_cast<std::int32_t>(e);
    }
  }
  std::vector<std::int64_t> label(nb, -1);
  cstat_.assign(n, 0);
  crigid_.assign(n, 0);
  cstamp_ = 0;
  cpot_.assign(n, Gain{0, 0});
  ucm_.assign(n, 0);
  ucs_.assign(n, 0);
  ucs_stamp_ = 0;
  ucl_.assign(n, -1);
  std::vector<std::size_t> first_bond;  // lowest bond of each cluster, by id
  std::vector<std::size_t> deferred;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      utouch_.assign(first_bond.size(), 0);
      useen_.assign(first_bond.size(), 0);
      useen_stamp_ = 0;
    }
    const std::size_t count = pass == 0 ? nb : deferred.size();
    for (std::size_t q = 0; q < count; ++q) {
      const std::size_t e0 = pass == 0 ? q : deferred[q];
      if (label[e0] >= 0) continue;
      const std::int32_t u = bond_a_[e0], v = bond_b_[e0];
      if (u == v) continue;  // after the others

      ++cstamp_;  // a new cluster: nothing blocks the searches until its vertices are marked
      // u and v not rigid together: the cluster is the bonds between them.
      const auto pair_cluster = [&] {
        const auto id = static_cast<std::int64_t>(first_bond.size());
        first_bond.push_back(e0);
        for (auto s = start[static_cast<std::size_t>(u)]; s < start[static_cast<std::size_t>(u) + 1]; ++s) {
          const auto e = static_cast<std::size_t>(adj[static_cast<std::size_t>(s)]);
          if (label[e] < 0 && (bond_a_[e] == v || bond_b_[e] == v)) label[e] = id;
        }
        label[e0] = id;
        cluster_sizes_.push_back(2);
      };
      // One pebble more than pinned on u and v: no tight set holds both, the cluster is their
      // own bonds. Otherwise the reach of u and v holds no free pebble, so searches may stop at
      // u and v (their out-edges lead nowhere else).
      if (gather(u, v, l_ + 1)) {
        pair_cluster();
        continue;
      }
      const bool need_balance = l_ == 3 && peb_[static_cast<std::size_t>(u)] + peb_[static_cast<std::size_t>(v)] >= 3;
      if (pass == 0 && need_balance) {
        deferred.push_back(e0);
        continue;
      }
      reach_.assign({u, v});
      if (need_balance) {
        // The reach of u and v is the smallest tight set R holding both. When it winds around
        // the box (or disagrees with the bond's shift) it keeps one internal motion: u and v are
        // not rigid together (k = 3: a disk's rotation is not fixed by 1 or 2 bonds; k = 2 it
        // cannot happen, the bond alone is tight), and no tight set holding both is balanced
        // (docs/rigidity.md).
        reach_.insert(reach_.end(), visited_.begin(), visited_.end());
        const bool ok = balanced(reach_, u) &&
                        Gain{pot_[static_cast<std::size_t>(v)][0] - pot_[static_cast<std::size_t>(u)][0],
                             pot_[static_cast<std::size_t>(v)][1] - pot_[static_cast<std::size_t>(u)][1]} == bond_gain_[e0];
        if (!ok) {
          ++unbalanced_tight_;
          pair_cluster();
          continue;
        }
      }
      const auto id = static_cast<std::int64_t>(first_bond.size());
      first_bond.push_back(e0);
      init_ = reach_;
      flood(e0, need_balance, init_, start, adj, label, id);
    }
  }
  // A bond to a vertex's own image constrains nothing: a cluster of its own (one particle).
  for (std::size_t e = 0; e < nb; ++e) {
    if (bond_a_[e] != bond_b_[e]) continue;
    label[e] = static_cast<std::int64_t>(first_bond.size());
    first_bond.push_back(e);
    cluster_sizes_.push_back(1);
  }
  // Particles of each cluster: the distinct ends of its bonds (a vertex found rigid with a
  // cluster whose bonds all lie in other clusters is not counted: it happens on the periodic
  // box for the frictional game, where such a count depends on the pebbles' orientation).
  {
    std::vector<std::int64_t> seen(n, -1);
    std::fill(cluster_sizes_.begin(), cluster_sizes_.end(), 0);
    std::vector<std::size_t> by(nb);
    for (std::size_t e = 0; e < nb; ++e) by[e] = e;
    std::sort(by.begin(), by.end(), [&](std::size_t x, std::size_t y) { return label[x] < label[y]; });
    for (std::size_t e : by)
      for (std::int32_t x : {bond_a_[e], bond_b_[e]})
        if (seen[static_cast<std::size_t>(x)] != label[e]) {
          seen[static_cast<std::size_t>(x)] = label[e];
          ++cluster_sizes_[static_cast<std::size_t>(label[e])];
        }
  }
  // Ids in the order of the clusters' lowest bonds (a cluster's first bond in either pass is
  // its lowest: every lower bond was labelled, or deferred and then labelled, before it).
  std::vector<std::int64_t> order(first_bond.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = static_cast<std::int64_t>(c);
  std::sort(order.begin(), order.end(), [&](std::int64_t x, std::int64_t y) {
    return first_bond[static_cast<std::size_t>(x)] < first_bond[static_cast<std::size_t>(y)];
  });
  std::vector<std::int64_t> rename(order.size()), sizes(order.size());
  for (std::size_t c = 0; c < order.size(); ++c) {
    rename[static_cast<std::size_t>(order[c])] = static_cast<std::int64_t>(c);
    sizes[c] = cluster_sizes_[static_cast<std::size_t>(order[c])];
  }
  for (auto& id : label) id = rename[static_cast<std::size_t>(id)];
  cluster_sizes_ = std::move(sizes);
  cstat_.clear(), crigid_.clear(), ucl_.clear(), ucm_.clear(), ucs_.clear();
  return label;
}

const char* to_string(ClusterVariant v) {
  return v == ClusterVariant::frictional ? "frictional" : "frictionless";
}

ClusterReport rigid_clusters(const ForceNetwork& net, const ClusterOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const core::Packing& p = net.p();
  ClusterReport r;
  const bool frictional = net.frictional && !opt.frictionless;
  r.variant = to_string(frictional ? ClusterVariant::frictional : ClusterVariant::frictionless);
  r.dof_per_particle = frictional ? 3 : 2;
  r.n_particles = net.n_particles;
  r.n_nonrattlers = net.n_nonrattlers;
  r.n_contacts = net.n_contacts;
  r.n_mobilized = frictional ? net.n_mobilized : 0;
  const std::size_t n = p.size();
  std::vector<std::int32_t> vertex(n, -1), particle;
  for (std::size_t k = 0; k < n; ++k)
    if (!net.rattlers.is_rattler[k]) {
      vertex[k] = static_cast<std::int32_t>(particle.size());
      particle.push_back(static_cast<std::int32_t>(k));
    }
  PebbleGame game(static_cast<std::int64_t>(particle.size()), r.dof_per_particle,
                  frictional && !opt.rotation_trivial ? 2 : 3);
  std::vector<std::size_t> bond_contact;
  bond_contact.reserve(net.contacts.size() * 2);
  // The counts and clusters do not depend on the order of the bonds (a matroid's rank, its
  // rigid bodies), but the cost does. Contacts are played in the Z (Morton) order of their
  // midpoints on a grid of cells about one mean diameter wide (ties by index): a spatially
  // coherent order keeps the pebbles a bond needs close by (random overlapping disks at
  // N = 1e5: 3.8x (k = 3) and 2.6x (k = 2) fewer search steps than a shuffle; docs/benchmarks.md,
  // "Pebble game").
  std::vector<std::size_t> order(net.contacts.begin(), net.contacts.end());
  {
    double diameter = 0.0;
    for (double rad : p.radius) diameter += 2.0 * rad;
    diameter = n > 0 ? diameter / static_cast<double>(n) : 1.0;
    const auto cells = [&](double l) {
      return static_cast<std::uint32_t>(std::clamp(std::floor(l / std::max(diameter, 1e-300)), 1.0, 1048576.0));
    };
    const std::uint32_t cx = cells(p.box.lx), cy = cells(p.box.ly);
    const auto spread = [](std::uint64_t v) {  // bits of v at the even positions
      std::uint64_t out = 0;
      for (int b = 0; b < 21; ++b) out |= ((v >> b) & 1u) << (2 * b);
      return out;
    };
    std::vector<std::uint64_t> key(p.contacts.size(), 0);
    for (std::size_t c : order) {
      const auto& ct = p.contacts[c];
      const auto i = static_cast<std::size_t>(ct.i), j = static_cast<std::size_t>(ct.j);
      const core::Vec2 d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
      const double mx = core::Box::wrap(p.x[i] + 0.5 * d.x, p.box.lx), my = core::Box::wrap(p.y[i] + 0.5 * d.y, p.box.ly);
      const auto ix = std::min(cx - 1, static_cast<std::uint32_t>(mx / p.box.lx * cx));
      const auto iy = std::min(cy - 1, static_cast<std::uint32_t>(my / p.box.ly * cy));
      key[c] = spread(ix) | spread(iy) << 1;
    }
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] != key[b] ? key[a] < key[b] : a < b; });
  }
  for (std::size_t c : order) {
    const auto& ct = p.contacts[c];
    const auto i = static_cast<std::size_t>(ct.i), j = static_cast<std::size_t>(ct.j);
    const double rx = p.x[j] - p.x[i], ry = p.y[j] - p.y[i];
    const core::Vec2 d = p.box.minimum_image(rx, ry);
    // d = (x_j + g L) - x_i: the bond goes to j's image shifted by g box lengths.
    const auto gx = static_cast<std::int32_t>(std::lround((d.x - rx) / p.box.lx));
    const auto gy = static_cast<std::int32_t>(std::lround((d.y - ry) / p.box.ly));
    const int bonds = frictional && !net.mobilized[c] ? 2 : 1;
    for (int b = 0; b < bonds; ++b) {
      game.add_bond(vertex[i], vertex[j], gx, gy);
      bond_contact.push_back(c);
    }
  }
  r.game_s = core::seconds_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  r.bonds = static_cast<std::int64_t>(bond_contact.size());
  r.independent_bonds = game.independent_bonds();
  r.redundant_bonds = game.redundant_bonds();
  r.floppy_modes_total = game.free_pebbles();
  r.trivial_modes = particle.empty() || bond_contact.empty() ? 0 : 2;
  r.floppy_modes = r.floppy_modes_total - r.trivial_modes;
  const std::vector<std::int64_t> label = game.clusters();
  r.cluster_size = game.cluster_sizes();
  r.unbalanced_tight_events = game.unbalanced_tight_events();
  r.pebble_searches = game.pebble_searches();
  r.search_steps = game.search_steps();
  r.contact_cluster.assign(p.contacts.size(), -1);
  for (std::size_t b = 0; b < bond_contact.size(); ++b)
    if (r.contact_cluster[bond_contact[b]] < 0) r.contact_cluster[bond_contact[b]] = label[b];
  r.n_clusters = static_cast<std::int64_t>(r.cluster_size.size());
  r.n_nontrivial_clusters = 0;
  r.largest_size = 0;
  for (std::int64_t s : r.cluster_size) {
    if (s >= 3) ++r.n_nontrivial_clusters;
    r.largest_size = std::max(r.largest_size, s);
    if (static_cast<std::size_t>(s) >= r.size_histogram.size()) r.size_histogram.resize(static_cast<std::size_t>(s) + 1, 0);
    ++r.size_histogram[static_cast<std::size_t>(s)];
  }
  if (r.n_particles > 0) r.largest_fraction = static_cast<double>(r.largest_size) / static_cast<double>(r.n_particles);
  r.particle_cluster.assign(n, -1);
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const std::int64_t id = r.contact_cluster[c];
    if (id < 0) continue;
    for (std::int32_t q : {p.contacts[c].i, p.contacts[c].j}) {
      std::int64_t& pc = r.particle_cluster[static_cast<std::size_t>(q)];
      if (pc < 0 || r.cluster_size[static_cast<std::size_t>(id)] > r.cluster_size[static_cast<std::size_t>(pc)] ||
          (r.cluster_size[static_cast<std::size_t>(id)] == r.cluster_size[static_cast<std::size_t>(pc)] && id < pc))
        pc = id;
    }
  }
  r.clusters_s = core::seconds_since(t1);
  r.total_s = core::seconds_since(t0);
  return r;
}

}  // namespace jamkit::network
