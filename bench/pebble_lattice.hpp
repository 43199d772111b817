// The benchmark networks of the pebble game (docs/benchmarks.md, "Pebble game"): an n x n
// periodic triangular lattice (n even), each bond kept with probability `keep`; k = 3 a double
// bond, single with probability `single` (a mobilized contact). Bonds {a, b, gx, gy} from vertex
// a = j n + i to b's image shifted by (gx, gy) boxes, in the lattice's row order or shuffled
// (Fisher-Yates), all from one seeded LCG. Shared by bench/bench_pebble.cpp and the cluster tests
// (tests/network/test_clusters.cpp), so both play the same networks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace jamkit::bench {

inline std::vector<std::array<int, 4>> pebble_lattice(int n, double keep, int k, double single, std::uint64_t seed,
                                                      bool shuffle) {
  std::uint64_t s = seed;
  const auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  std::vector<std::array<int, 4>> list;
  // Vertex (i, j) = j n + i; rows alternate the offset, so neighbours depend on the parity of j.
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int up_l = j % 2 == 0 ? i - 1 : i, up_r = j % 2 == 0 ? i : i + 1;
      const int nb[3][2] = {{i + 1, j}, {up_l, j + 1}, {up_r, j + 1}};
      for (const auto& q : nb) {
        if (uniform() >= keep) continue;
        const int qi = (q[0] + n) % n, qj = q[1] % n;
        const int gx = q[0] < 0 ? -1 : q[0] >= n ? 1 : 0, gy = q[1] >= n ? 1 : 0;
        const int copies = k == 3 && uniform() >= single ? 2 : 1;
        for (int c = 0; c < copies; ++c) list.push_back({j * n + i, qj * n + qi, gx, gy});
      }
    }
  if (shuffle)
    for (std::size_t q = list.size(); q > 1; --q)
      std::swap(list[q - 1], list[static_cast<std::size_t>(uniform() * static_cast<double>(q))]);
  return list;
}

}  // namespace jamkit::bench
