// bench_analyze — wall time of network::analyze (graph, rattlers, triangles, statistics,
// histograms; no solvers) on synthetic lattice-like packings: a jittered, polydisperse
// triangular lattice with seeded random forces (exponential fn, |ft| <= mu fn, 3% at the
// Coulomb limit, 2% of the contacts without force; z ~ 5.9, so no disk becomes a rattler).
//
//   build/bench/bench_analyze            # N = 14,200 and a 10^6-contact packing
//   build/bench/bench_analyze 500 500    # cols rows of one more lattice
// Prints the median of repeated runs and the time per contact. Figures: docs/benchmarks.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "jamkit/network/analysis.hpp"

using namespace jamkit;

namespace {

core::Packing lattice(int cols, int rows, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  const double h = std::sqrt(3.0);
  core::Packing p;
  p.box = {2.0 * cols, h * rows};
  const auto id = [&](int r, int c) { return ((r + rows) % rows) * cols + (c + cols) % cols; };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      p.x.push_back(core::Box::wrap(0.5 + 2.0 * c + (r % 2) + 0.04 * (uniform() - 0.5), p.box.lx));
      p.y.push_back(core::Box::wrap(0.5 + h * r + 0.04 * (uniform() - 0.5), p.box.ly));
      p.radius.push_back(1.0 + 0.01 * (uniform() - 0.5));
    }
  p.angle.assign(p.x.size(), 0.0);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int a = id(r, c);
      const int up0 = r % 2 ? id(r + 1, c) : id(r + 1, c - 1);
      const int up1 = r % 2 ? id(r + 1, c + 1) : id(r + 1, c);
      for (int b : {id(r, c + 1), up0, up1}) {
        core::Contact k;
        k.i = std::min(a, b), k.j = std::max(a, b);
        k.fn = -std::log(1.0 - 0.999 * uniform()) * 1e-3;
        k.ft = (uniform() < 0.03 ? 1.0 : 2.0 * uniform() - 1.0) * 0.5 * k.fn;
        if (uniform() < 0.02) k.fn = 0.0, k.ft = 0.0;
        p.contacts.push_back(k);
      }
    }
  p.update_contact_geometry();
  p.canonicalize_contacts();
  p.friction = 0.5;
  return p;
}

void bench(int cols, int rows) {
  const core::Packing p = lattice(cols, rows, 42);
  network::AnalysisOptions opt;
  std::vector<double> t;
  network::AnalysisReport r;
  const int reps = p.contacts.size() > 200000 ? 5 : 21;
  for (int k = 0; k < reps; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    r = network::analyze(p, opt);
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  const double med = t[t.size() / 2];
  std::printf("N = %zu, contacts = %zu (Nc = %lld, rattlers %lld, triangles %lld, z = %.3f): "
              "median %.4f s over %d runs (min %.4f, max %.4f), %.1f ns/contact; "
              "phases of the last run: graph %.4f s, stats %.4f s, histograms %.4f s\n",
              p.size(), p.contacts.size(), static_cast<long long>(r.n_contacts),
              static_cast<long long>(r.n_rattlers), static_cast<long long>(r.triangles), r.z, med,
              reps, t.front(), t.back(), 1e9 * med / static_cast<double>(p.contacts.size()),
              r.graph_s, r.stats_s, r.hist_s);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3) {
    bench(std::atoi(argv[1]), std::atoi(argv[2]));
    return 0;
  }
  bench(142, 100);  // N = 14,200 (the paper's size), about 41,600 force-bearing contacts
  bench(578, 578);  // N = 334,084, 1,002,252 contacts
  return 0;
}
