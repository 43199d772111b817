// jamkit::engine threads — how many OpenMP threads the MD loops use, step by step.
//
// The thread count changes no bit of a simulation (docs/engine.md, Determinism and threads),
// so the team size may change at any step. `--threads T` (or all available CPUs) is the most a
// run uses; the MD loops (relax, run_md) time their steps and run with fewer threads while
// that is faster: on a machine where another process keeps a core busy, a team of two waits at
// every barrier for the thread that shares its core, and one thread is faster.
//
//   engine::set_max_threads(0);              // 0: all CPUs this process may run on
//   engine::TeamGovernor gov(sim.size(), sim.n_pairs());    // one per MD loop; picks the team at every step
//   for (...) { gov.begin_step(); ...; gov.end_step(rebuilt); }
//   engine::team_steps();                    // MD steps run so far, by team size
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace jamkit::engine {

// The most threads the engine uses: t > 0 as given, 0 = OMP_NUM_THREADS if set, else the CPUs
// in this process's affinity mask (omp_get_num_procs). Returns the count set.
int set_max_threads(int t);
int max_threads();
// CPUs this process may run on.
int available_cpus();

// MD steps run by the loops so far (this process), index = team size (index 0 unused).
std::vector<std::int64_t> team_steps();
// "2 threads for 97% of MD steps, 1 for 3%" (or "1 thread").
std::string describe_team_steps();

// Chooses the team size of each MD step: windows of 16 steps with the current choice, and now
// and then a probe of 4 steps with the other candidate (1 or the maximum); the faster per step
// (steps with a neighbour-list rebuild not counted) becomes the choice. A probe whose second
// step is more than 2x the choice's mean ends there (the first step after a team change is slow
// even on an idle machine). A probe that loses waits 2x (8x if it was more than 1.5x slower, or
// ended early) longer before the next one, up to 256 windows, so a choice that keeps winning
// costs well under 1% in probes. The state is kept across loops
// (process-wide), so a protocol's many relaxations share what was measured.
class TeamGovernor {
 public:
  // particles and neighbour pairs of the simulation: when both are below the parallel
  // threshold the loops run serially and the governor does nothing.
  TeamGovernor(std::size_t particles, std::size_t pairs);
  ~TeamGovernor();
  TeamGovernor(const TeamGovernor&) = delete;
  TeamGovernor& operator=(const TeamGovernor&) = delete;

  void begin_step();
  void end_step(bool rebuilt);

 private:
  bool active_ = false;
  int team_ = 1;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace jamkit::engine
