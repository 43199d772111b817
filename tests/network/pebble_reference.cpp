// Test-only reference: the first pebble game of network/src/clusters.cpp (see
// pebble_reference.hpp), unchanged but for the class name and one fix in clusters() (marked).
#include "network/pebble_reference.hpp"

#include <algorithm>
#include <cassert>
#include <stdexcept>

namespace jamkit::test {

ReferencePebbleGame::ReferencePebbleGame(std::int64_t n_vertices, int pebbles_per_vertex, int balanced_trivial)
    : n_(n_vertices), k_(pebbles_per_vertex), l_(balanced_trivial) {
  if (n_vertices < 0 || pebbles_per_vertex < 2 || pebbles_per_vertex > 3 || balanced_trivial < 2 || balanced_trivial > 3)
    throw std::invalid_argument("ReferencePebbleGame: n >= 0, 2 or 3 pebbles per vertex, 2 or 3 trivial motions");
  const auto n = static_cast<std::size_t>(n_);
  peb_.assign(n, static_cast<std::uint8_t>(k_));
  out_.assign(n * static_cast<std::size_t>(k_), -1);
  vis_.assign(n, 0);
  parent_.assign(n, -1);
  block_.assign(n, -1);
  pot_.assign(n, Gain{0, 0});
}

std::int64_t ReferencePebbleGame::free_pebbles() const { return k_ * n_ - independent_; }

void ReferencePebbleGame::insert_edge(std::int32_t tail, std::int32_t head, Gain g) {
  assert(peb_[static_cast<std::size_t>(tail)] > 0);
  const auto e = static_cast<std::int32_t>(tail_.size());
  tail_.push_back(tail), head_.push_back(head), gain_.push_back(g);
  const auto t = static_cast<std::size_t>(tail);
  out_[t * static_cast<std::size_t>(k_) + static_cast<std::size_t>(k_ - peb_[t])] = e;
  --peb_[t];
}

void ReferencePebbleGame::reverse(std::int32_t e) {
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

bool ReferencePebbleGame::search(std::int32_t from) {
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
      if (vis_[y] == stamp_ || (cstat_.size() == vis_.size() && cstat_[y] == cstamp_ && crigid_[y])) continue;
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

bool ReferencePebbleGame::gather(std::int32_t u, std::int32_t v, int target) {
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

bool ReferencePebbleGame::balanced(const std::vector<std::int32_t>& set, std::int32_t root) {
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
  std::vector<char> seen(m, 0);
  std::vector<std::int32_t> queue{local_[static_cast<std::size_t>(root)]};
  seen[static_cast<std::size_t>(queue[0])] = 1;
  pot_[static_cast<std::size_t>(root)] = Gain{0, 0};
  bool ok = true;
  for (std::size_t h = 0; h < queue.size() && ok; ++h) {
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
        ok = false;
        break;
      }
    }
  }
  for (std::int32_t x : set) local_[static_cast<std::size_t>(x)] = -1;
  return ok;
}

void ReferencePebbleGame::new_block(const std::vector<std::int32_t>& set, bool is_balanced) {
  const auto id = static_cast<std::int32_t>(block_balanced_.size());
  block_balanced_.push_back(is_balanced ? 1 : 0);
  for (std::int32_t x : set) block_[static_cast<std::size_t>(x)] = id;
}

bool ReferencePebbleGame::add_bond(std::int32_t a, std::int32_t b, std::int32_t gx, std::int32_t gy) {
  if (a < 0 || b < 0 || a >= n_ || b >= n_) throw std::out_of_range("ReferencePebbleGame::add_bond: vertex out of range");
  const Gain g{gx, gy};
  bond_a_.push_back(a), bond_b_.push_back(b), bond_gain_.push_back(g);
  if (a == b) return false;  // a bond to the vertex's own image constrains nothing on the torus
  const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
  // Inside a known rigid set: redundant when that set is unbalanced, or balanced and the bond
  // agrees with its potentials (an inconsistent bond may still be independent: searched).
  if (block_[ua] >= 0 && block_[ua] == block_[ub]) {
    if (!block_balanced_[static_cast<std::size_t>(block_[ua])]) return false;
    const Gain d{pot_[ub][0] - pot_[ua][0], pot_[ub][1] - pot_[ua][1]};
    if (d == g) return false;
  }
  const auto accept = [&] {
    if (peb_[ua] > 0) insert_edge(a, b, g);
    else insert_edge(b, a, Gain{-g[0], -g[1]});
    ++independent_;
    return true;
  };
  if (gather(a, b, l_ + 1)) return accept();
  const int have = peb_[ua] + peb_[ub];
  std::vector<std::int32_t> reach{a, b};
  reach.insert(reach.end(), visited_.begin(), visited_.end());
  if (have < l_ || l_ == 2) {  // a (k,2)-tight set holds a and b: rigid
    new_block(reach, false);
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
  return true;
}

std::vector<std::int64_t> ReferencePebbleGame::clusters() {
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
  std::vector<Gain> cpot(n, Gain{0, 0});
  std::vector<std::uint32_t> vw(n, 0);  // stamp: vertices of the current failed search's reach
  std::uint32_t vw_stamp = 0;
  std::vector<std::int32_t> members, queue, bfs;
  const auto other = [&](std::size_t e, std::int32_t x) { return bond_a_[e] == x ? bond_b_[e] : bond_a_[e]; };
  // Shift of bond e seen from x (towards its other end).
  const auto gain_from = [&](std::size_t e, std::int32_t x) {
    return bond_a_[e] == x ? bond_gain_[e] : Gain{-bond_gain_[e][0], -bond_gain_[e][1]};
  };
  std::int64_t next_id = 0;
  for (std::size_t e0 = 0; e0 < nb; ++e0) {
    if (label[e0] >= 0) continue;
    const std::int32_t u = bond_a_[e0], v = bond_b_[e0];
    if (u == v) {
      label[e0] = next_id++;
      cluster_sizes_.push_back(1);
      continue;
    }
    const auto uu = static_cast<std::size_t>(u), uv = static_cast<std::size_t>(v);
    ++cstamp_;  // a new cluster: nothing blocks the searches until its vertices are marked
    // Fixed here (and in network::PebbleGame) after the first version: when one more pebble
    // than pinned can be gathered, no tight set holds u and v and the cluster is their own
    // bonds. The first version pinned only l and blocked the searches at u and v, whose
    // out-edges can then lead to free pebbles (k = 3: u holding 3, v none): vertices were taken
    // as rigid with the bond that are not (a cluster of one bond with 222 particles).
    const bool trivial = gather(u, v, l_ + 1);
    const int have = peb_[uu] + peb_[uv];
    // With 3 pinned the cluster is the union of the balanced tight sets holding the bond; with 2,
    // the (k,2)-tight set holding it (rigid, unbalanced: no potentials needed).
    const bool need_balance = l_ == 3 && have >= 3;
    const auto mark = [&](std::int32_t x) {
      cstat_[static_cast<std::size_t>(x)] = cstamp_, crigid_[static_cast<std::size_t>(x)] = 1;
      members.push_back(x), queue.push_back(x);
    };
    members.clear(), queue.clear();
    cpot[uu] = Gain{0, 0};
    cpot[uv] = bond_gain_[e0];
    mark(u), mark(v);
    if (trivial) queue.clear();
    const auto in_members = [&](std::int32_t y) {
      return cstat_[static_cast<std::size_t>(y)] == cstamp_ && crigid_[static_cast<std::size_t>(y)];
    };
    // Grow over the bonds: a neighbour w is rigid with (u, v) iff no pebble can be brought to it
    // while u and v keep theirs; the failed search's reach V_w is the smallest tight set with
    // the cluster and w. With 3 pinned it joins only if the cluster plus V_w stays balanced
    // (potentials extended from w's bond into the cluster, every bond among them checked);
    // searches skip the cluster's vertices (no pebble can be reached through them).
    for (std::size_t h = 0; h < queue.size(); ++h) {
      const std::int32_t x = queue[h];
      for (auto s = start[static_cast<std::size_t>(x)]; s < start[static_cast<std::size_t>(x) + 1]; ++s) {
        const auto ex = static_cast<std::size_t>(adj[static_cast<std::size_t>(s)]);
        const std::int32_t y = other(ex, x);
        const auto uy = static_cast<std::size_t>(y);
        if (cstat_[uy] == cstamp_) continue;
        ++stamp_;
        vis_[uu] = vis_[uv] = vis_[uy] = stamp_;
        visited_.clear();
        if (peb_[uy] > 0 || search(y)) {
          cstat_[uy] = cstamp_, crigid_[uy] = 0;  // floppy with respect to (u, v)
          continue;
        }
        bool joins = true;
        if (need_balance) {
          ++vw_stamp;
          vw[uy] = vw_stamp;
          for (std::int32_t w : visited_)
            if (!in_members(w)) vw[static_cast<std::size_t>(w)] = vw_stamp;
          const Gain gx = gain_from(ex, x);
          cpot[uy] = Gain{cpot[static_cast<std::size_t>(x)][0] + gx[0], cpot[static_cast<std::size_t>(x)][1] + gx[1]};
          bfs.assign(1, y);
          // vw == vw_stamp: in V_w; cstat_ == cstamp_ with crigid_ 2: given a potential (placed).
          crigid_[uy] = 2, cstat_[uy] = cstamp_;
          for (std::size_t q = 0; q < bfs.size() && joins; ++q) {
            const std::int32_t z = bfs[q];
            const Gain pz = cpot[static_cast<std::size_t>(z)];
            for (auto t = start[static_cast<std::size_t>(z)]; t < start[static_cast<std::size_t>(z) + 1]; ++t) {
              const auto ez = static_cast<std::size_t>(adj[static_cast<std::size_t>(t)]);
              const std::int32_t w = other(ez, z);
              const auto uw = static_cast<std::size_t>(w);
              const Gain gz = gain_from(ez, z);
              const Gain want{pz[0] + gz[0], pz[1] + gz[1]};
              const bool placed_w = cstat_[uw] == cstamp_ && crigid_[uw] != 0;  // member or placed
              if (placed_w) {
                if (cpot[uw] != want) {
                  joins = false;
                  break;
                }
              } else if (vw[uw] == vw_stamp && w != y) {
                cpot[uw] = want;
                cstat_[uw] = cstamp_, crigid_[uw] = 2;
                bfs.push_back(w);
              }
            }
          }
          // Placed vertices: members when the set joins, unclassified otherwise (y floppy).
          for (std::int32_t z : bfs) {
            const auto uz = static_cast<std::size_t>(z);
            if (joins) crigid_[uz] = 1;
            else cstat_[uz] = 0, crigid_[uz] = 0;
          }
          if (!joins) {  // the tight set with w winds around the box: w is not rigid with (u, v)
            ++unbalanced_tight_;
            cstat_[uy] = cstamp_, crigid_[uy] = 0;
            continue;
          }
          for (std::int32_t z : bfs) members.push_back(z), queue.push_back(z);
          continue;
        }
        mark(y);
        for (std::int32_t w : visited_)
          if (!in_members(w)) mark(w);
      }
    }
    const std::int64_t id = next_id++;
    for (std::int32_t x : members)
      for (auto s = start[static_cast<std::size_t>(x)]; s < start[static_cast<std::size_t>(x) + 1]; ++s) {
        const auto e = static_cast<std::size_t>(adj[static_cast<std::size_t>(s)]);
        if (label[e] < 0 && in_members(other(e, x))) label[e] = id;
      }
    label[e0] = id;
    cluster_sizes_.push_back(static_cast<std::int64_t>(members.size()));
  }
  cstat_.clear(), crigid_.clear();  // searches outside clusters() block nothing
  return label;
}

}  // namespace jamkit::test
