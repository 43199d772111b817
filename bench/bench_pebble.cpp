// Cost of the pebble game and the rigid-cluster decomposition (network::PebbleGame) on periodic
// triangular lattices of n x n vertices, bonds kept with probability `keep` (seeded), so that
// the mean coordination is 6 keep: a jammed packing's network has z ~ 4 (frictionless) or
// ~ 3.1-3.5 (frictional). Bonds through the boundary carry their image shift.
//
//   bench_pebble [n keep k single seed shuffle [labels]]   (defaults: 316 0.7 2 0 1 0)
// k = 2: one bond per kept lattice edge (frictionless); k = 3: a double bond (a non-sliding
// frictional contact), or a single one with probability `single` (a fully mobilized contact).
// Prints one line: N, bonds, independent, clusters, largest fraction, seconds of game and
// clusters, pebble searches and search steps (counts, not noisy). With `labels`, writes one line
// per bond in the order played, "independent cluster a b" (1/0, the cluster id, its ends), to compare two
// versions of the game bond by bond.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <utility>
#include <vector>

#include "jamkit/network/clusters.hpp"
#include "pebble_lattice.hpp"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 316;
  const double keep = argc > 2 ? std::atof(argv[2]) : 0.7;
  const int k = argc > 3 ? std::atoi(argv[3]) : 2;
  const double single = argc > 4 ? std::atof(argv[4]) : 0.0;
  const bool shuffle = argc > 6 && std::atoi(argv[6]) != 0;
  const std::uint64_t s = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 1;
  if (n < 3 || n % 2 || k < 2 || k > 3) {
    std::fprintf(stderr, "bench_pebble: n even >= 4, k = 2 or 3\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  jamkit::network::PebbleGame game(static_cast<std::int64_t>(n) * n, k);
  const std::vector<std::array<int, 4>> list = jamkit::bench::pebble_lattice(n, keep, k, single, s, shuffle);
  const auto t_game = std::chrono::steady_clock::now();
  std::vector<char> independent;
  independent.reserve(list.size());
  for (const auto& b : list) independent.push_back(game.add_bond(b[0], b[1], b[2], b[3]) ? 1 : 0);
  const auto bonds = static_cast<std::int64_t>(list.size());
  const double game_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_game).count();
  (void)t0;
  const auto t1 = std::chrono::steady_clock::now();
  const auto label = game.clusters();
  const double clusters_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (argc > 7) {
    std::FILE* f = std::fopen(argv[7], "w");
    if (f == nullptr) {
      std::fprintf(stderr, "bench_pebble: cannot write %s\n", argv[7]);
      return 2;
    }
    for (std::size_t e = 0; e < label.size(); ++e) std::fprintf(f, "%d %lld %d %d\n", independent[e], static_cast<long long>(label[e]), list[e][0], list[e][1]);
    std::fclose(f);
  }
  std::int64_t largest = 0;
  for (std::int64_t c : game.cluster_sizes()) largest = c > largest ? c : largest;
  std::printf("N %lld k %d bonds %lld independent %lld free %lld clusters %zu largest_fraction %.4f "
              "game_s %.3f clusters_s %.3f searches %lld steps %lld unbalanced_tight %lld component_rejections %lld "
              "condensed_moves %lld\n",
              static_cast<long long>(game.n_vertices()), k, static_cast<long long>(bonds),
              static_cast<long long>(game.independent_bonds()), static_cast<long long>(game.free_pebbles()),
              game.cluster_sizes().size(), static_cast<double>(largest) / static_cast<double>(game.n_vertices()),
              game_s, clusters_s, static_cast<long long>(game.pebble_searches()),
              static_cast<long long>(game.search_steps()), static_cast<long long>(game.unbalanced_tight_events()),
              static_cast<long long>(game.component_rejections()), static_cast<long long>(game.condensed_moves()));
  return label.size() == static_cast<std::size_t>(bonds) ? 0 : 1;
}
