// Cost of the pebble game (network::PebbleGame) against the order the bonds are played in, on
// the contact network of random overlapping disks in a periodic box: n disks of radii 0.8-1.2
// at packing fraction phi (seeded), every overlapping pair a contact (z ~ 4 phi); k = 3 a
// double bond, single with probability 0.1 (a mobilized contact), k = 2 one bond.
//
//   bench_pebble_disks [n phi k order seed]   (defaults: 100000 0.95 3 2 1)
// order 0: contacts by particle index (as found), 1: shuffled (seeded), 2: the Z (Morton) order
// of the contacts' midpoints on cells of about one mean diameter, ties by index (the order of
// network::rigid_clusters, network/src/clusters.cpp). Prints the counts, the seconds of the
// game and the cluster decomposition, pebble searches and search steps, and a hash of the
// cluster partition (ids by each cluster's lowest bond in index order): equal hashes, equal
// clusters bond by bond.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <vector>

#include "jamkit/network/clusters.hpp"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 100000;
  const double phi = argc > 2 ? std::atof(argv[2]) : 0.95;
  const int k = argc > 3 ? std::atoi(argv[3]) : 3;
  const int order = argc > 4 ? std::atoi(argv[4]) : 2;
  std::uint64_t s = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 1;
  if (n < 2 || phi <= 0.0 || k < 2 || k > 3 || order < 0 || order > 2) {
    std::fprintf(stderr, "bench_pebble_disks: n >= 2, phi > 0, k = 2 or 3, order 0, 1 or 2\n");
    return 2;
  }
  const auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  const auto un = static_cast<std::size_t>(n);
  std::vector<double> x(un), y(un), r(un);
  double area = 0.0, diameter = 0.0;
  for (std::size_t i = 0; i < un; ++i) r[i] = 0.8 + 0.4 * uniform(), area += M_PI * r[i] * r[i], diameter += 2.0 * r[i];
  diameter /= static_cast<double>(n);
  const double l = std::sqrt(area / phi);
  for (std::size_t i = 0; i < un; ++i) x[i] = uniform() * l, y[i] = uniform() * l;
  // Cell list of cells at least 2.4 (the largest contact distance) wide.
  const int nc = std::max(1, static_cast<int>(l / 2.4));
  const double cs = l / nc;
  std::vector<std::vector<int>> cell(static_cast<std::size_t>(nc * nc));
  const auto cell_of = [&](double v) { return std::min(nc - 1, static_cast<int>(v / cs)); };
  for (int i = 0; i < n; ++i) cell[static_cast<std::size_t>(cell_of(y[static_cast<std::size_t>(i)]) * nc + cell_of(x[static_cast<std::size_t>(i)]))].push_back(i);
  struct Bond {
    int a, b, gx, gy;
    double mx, my;
  };
  std::vector<Bond> bonds;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const int cx = cell_of(x[ui]), cy = cell_of(y[ui]);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (nc < 3 && (dx != 0 || dy != 0)) continue;  // tiny boxes: one cell holds all
        for (int j : cell[static_cast<std::size_t>(((cy + dy + nc) % nc) * nc + (cx + dx + nc) % nc)]) {
          if (j <= i) continue;
          const auto uj = static_cast<std::size_t>(j);
          const double rx = x[uj] - x[ui], ry = y[uj] - y[ui];
          const int gx = rx > l / 2 ? -1 : rx < -l / 2 ? 1 : 0, gy = ry > l / 2 ? -1 : ry < -l / 2 ? 1 : 0;
          const double ddx = rx + gx * l, ddy = ry + gy * l;
          if (ddx * ddx + ddy * ddy >= (r[ui] + r[uj]) * (r[ui] + r[uj])) continue;
          const double mx = std::fmod(x[ui] + 0.5 * ddx + l, l), my = std::fmod(y[ui] + 0.5 * ddy + l, l);
          const int copies = k == 3 && uniform() >= 0.1 ? 2 : 1;
          for (int c = 0; c < copies; ++c) bonds.push_back({i, j, gx, gy, mx, my});
        }
      }
  }
  std::vector<std::size_t> ord(bonds.size());
  for (std::size_t q = 0; q < ord.size(); ++q) ord[q] = q;
  if (order == 1)
    for (std::size_t q = ord.size(); q > 1; --q) std::swap(ord[q - 1], ord[static_cast<std::size_t>(uniform() * static_cast<double>(q))]);
  if (order == 2) {
    const auto cells = static_cast<std::uint32_t>(std::clamp(std::floor(l / diameter), 1.0, 1048576.0));
    const auto spread = [](std::uint64_t v) {
      std::uint64_t out = 0;
      for (int b = 0; b < 21; ++b) out |= ((v >> b) & 1u) << (2 * b);
      return out;
    };
    std::vector<std::uint64_t> key(bonds.size());
    for (std::size_t q = 0; q < bonds.size(); ++q) {
      const auto ix = std::min(cells - 1, static_cast<std::uint32_t>(bonds[q].mx / l * cells));
      const auto iy = std::min(cells - 1, static_cast<std::uint32_t>(bonds[q].my / l * cells));
      key[q] = spread(ix) | spread(iy) << 1;
    }
    std::sort(ord.begin(), ord.end(), [&](std::size_t a, std::size_t b) { return key[a] != key[b] ? key[a] < key[b] : a < b; });
  }
  const auto t0 = std::chrono::steady_clock::now();
  jamkit::network::PebbleGame game(n, k);
  for (std::size_t q : ord) game.add_bond(bonds[q].a, bonds[q].b, bonds[q].gx, bonds[q].gy);
  const auto t1 = std::chrono::steady_clock::now();
  const auto label = game.clusters();
  const auto t2 = std::chrono::steady_clock::now();
  std::vector<std::int64_t> by_index(bonds.size());
  for (std::size_t q = 0; q < ord.size(); ++q) by_index[ord[q]] = label[q];
  std::map<std::int64_t, std::uint64_t> first;
  std::uint64_t hash = 1469598103934665603ull;
  for (std::size_t e = 0; e < bonds.size(); ++e) {
    const auto it = first.emplace(by_index[e], static_cast<std::uint64_t>(e)).first;
    hash = (hash ^ it->second) * 1099511628211ull;
  }
  std::printf("N %d k %d order %d bonds %zu independent %lld clusters %zu game_s %.3f clusters_s %.3f searches %lld steps %lld "
              "partition %016llx\n",
              n, k, order, bonds.size(), static_cast<long long>(game.independent_bonds()), game.cluster_sizes().size(),
              std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
              static_cast<long long>(game.pebble_searches()), static_cast<long long>(game.search_steps()),
              static_cast<unsigned long long>(hash));
  return 0;
}
