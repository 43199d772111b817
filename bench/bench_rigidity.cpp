// Rigidity and indeterminacy timings on a synthetic N ~ 14,200 packing: a perturbed triangular
// lattice (nx x ny disks, positions displaced by up to `amplitude`), optionally with a fraction
// of its contacts removed, forces balanced by projection onto the null space of A (SPQR least
// squares; contacts whose fn turns non-positive are dropped and the projection repeated).
//
//   bench_rigidity [nx ny dilution contacts tol quick lattice]  (defaults: 120 118 0 3 1e-5 0 triangular)
// lattice = kagome: the z = 4 kagome lattice of 3 nx ny disks instead (closer to a packing's z).
// quick = 1: the rank sweep and one cold LP configuration at `tol` only.
// Prints one line per measurement: rank tolerance sweep, then Ipopt tolerance sweep.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;

int main(int argc, char** argv) {
  const int nx = argc > 1 ? std::atoi(argv[1]) : 120, ny = argc > 2 ? std::atoi(argv[2]) : 118;
  const double dilution = argc > 3 ? std::atof(argv[3]) : 0.0;  // > 0: unbalanced after all (rattlers)
  const int contacts = argc > 4 ? std::atoi(argv[4]) : 3;
  const auto t0 = std::chrono::steady_clock::now();
  const bool kagome = argc > 7 && std::string(argv[7]) == "kagome";
  core::Packing p = kagome ? test::perturbed(test::kagome_lattice(nx, ny, 1e-2), 1e-2, 0.02, 7)
                           : test::perturbed_lattice(nx, ny, 1e-2, 0.02, 7);
  if (dilution > 0.0) {
    std::uint64_t s = 99;
    std::vector<core::Contact> kept;
    for (const auto& c : p.contacts) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      if (static_cast<double>(s >> 11) * 0x1.0p-53 >= dilution) kept.push_back(c);
    }
    p.contacts = kept;
    for (auto& c : p.contacts) c.fn = 1e-2, c.ft = 0.0;
    for (int round = 0; round < 8; ++round) {
      test::balance_forces(p);
      std::vector<core::Contact> pos;
      for (const auto& c : p.contacts)
        if (c.fn > 0.0) pos.push_back(c);
      const bool done = pos.size() == p.contacts.size();
      p.contacts = pos;
      if (done) break;
    }
  }
  // Coulomb: where |ft| > mu fn the projection broke the cone; mu = 0.5 is kept and the excess
  // is reported by the feasibility check (the bench times the solver, not the physics).
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("packing: N = %zu, contacts = %zu, built in %.2f s\n", p.size(), p.contacts.size(), build_s);

  for (double tol : {-1.0, 1e-12, 1e-10, 1e-8, 1e-6}) {
    network::RigidityOptions o;
    o.rank.tolerance = tol;
    const std::clock_t c0 = std::clock();
    const auto r = network::analyze_rigidity(p, o);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    std::printf("cpu %.2f s (all three variants) | rigidity rank_tol %-8.0e N' %lld Nc %lld z %.4f dz %.4f | frictional rank %lld indet %lld floppy %lld "
                "(tol used %.2e, %.2f s) | frictionless rank %lld indet %lld (%.2f s) | mobilized indet %lld | "
                "residual %.1e | total %.2f s\n",
                cpu, tol, static_cast<long long>(r.n_nonrattlers), static_cast<long long>(r.n_contacts), r.z, r.delta_z,
                static_cast<long long>(r.frictional.rank), static_cast<long long>(r.frictional.indeterminacy),
                static_cast<long long>(r.frictional.floppy_modes), r.frictional.tolerance_used, r.frictional.rank_s,
                static_cast<long long>(r.frictionless.rank), static_cast<long long>(r.frictionless.indeterminacy),
                r.frictionless.rank_s, static_cast<long long>(r.mobilized.indeterminacy), r.frictional.residual,
                r.total_s);
    std::fflush(stdout);
  }
  const bool quick = argc > 6 && std::atoi(argv[6]) != 0;
  std::vector<double> tols{argc > 5 ? std::atof(argv[5]) : 1e-5};
  std::vector<int> variants{1};
  if (!quick) tols.insert(tols.end(), {1e-7, 1e-9}), variants = {0, 1, 2};
  for (double tol : tols) {
    for (int variant : variants) {  // 0: warm start, 1: cold, 2: cold + Mehrotra
      const bool warm = variant == 0;
      network::IndeterminacyOptions o;
      o.range_solver = network::RangeSolver::ipopt;  // this sweep is of Ipopt's options
      o.contacts = contacts;
      o.seed = 3;
      o.optimizer.tol = tol;
      o.optimizer.warm_start = warm;
      o.optimizer.mehrotra = variant == 2;
      const std::clock_t c0 = std::clock();
      const auto r = network::analyze_indeterminacy(p, o);
      const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      std::printf("cpu %.2f s in total | indeterminacy tol %.0e variant %d (0 warm, 1 cold, 2 mehrotra): vars %lld eq %lld ineq %lld | distance %.2e (%s, %.2f s) | %lld "
                  "contacts, %lld failed, width weak %.4f strong %.4f | %.2f s per contact, %lld iterations, "
                  "build %.2f s\n",
                  cpu, tol, variant, static_cast<long long>(r.n_variables), static_cast<long long>(r.n_equalities),
                  static_cast<long long>(r.n_inequalities), r.observed_distance, r.distance_status.c_str(),
                  r.distance_s, static_cast<long long>(r.n_sampled), static_cast<long long>(r.n_failed),
                  r.mean_relative_width_weak, r.mean_relative_width_strong, r.mean_range_s,
                  static_cast<long long>(r.total_iterations), r.build_s);
      for (const auto& c : r.ranges)
        std::printf("    contact %lld fn %.4e: [%.6f, %.6f] it %lld + %lld, %.2f s\n", static_cast<long long>(c.contact),
                    c.fn_observed, c.relative_min, c.relative_max, static_cast<long long>(c.iterations_min),
                    static_cast<long long>(c.iterations_max), c.seconds);
      std::fflush(stdout);
    }
  }
  return 0;
}
