#include "jamkit/engine/threads.hpp"

#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

namespace jamkit::engine {

namespace {

// Below this many particles the MD loops run serially (relax.cpp, simulation.cpp: kParallelMin).
constexpr std::size_t kParallelMin = 4096;
constexpr int kWindow = 16;         // steps per measured window
constexpr int kProbeWindow = 4;     // steps per probe of the other team size
constexpr int kFirstProbeWait = 1;  // windows before the first probe, and after a switch
constexpr int kMaxProbeWait = 256;  // longest wait between probes (windows)
constexpr double kAbortFactor = 2.0;  // a probe step this much slower than the choice ends the probe
constexpr int kFarBackoff = 8;      // wait multiplier after a probe that lost by far (> 1.5x)

struct State {
  int max = 0;                   // 0 until set_max_threads or the first governor
  bool explicit_max = false;     // set by set_max_threads (else omp_get_max_threads() of the caller)
  int choice = 0;                // current team size (0: not chosen yet = max)
  int windows_since_probe = 0;
  int probe_wait = kFirstProbeWait;
  bool probing = false;
  double choice_ns = 0.0;        // mean ns per step of the last window at the choice
  double acc_ns = 0.0;           // this window's timed steps
  int acc_steps = 0, window_steps = 0;
  std::vector<std::int64_t> steps = std::vector<std::int64_t>(2, 0);
};

State& state() {
  static State s;
  return s;
}

void reset(State& s, int max) {
  s.max = max;
  s.choice = max;
  s.probing = false;
  s.windows_since_probe = 0;
  s.probe_wait = kFirstProbeWait;
  s.acc_ns = 0.0, s.acc_steps = 0, s.window_steps = 0, s.choice_ns = 0.0;
  if (s.steps.size() < static_cast<std::size_t>(max) + 1) s.steps.resize(static_cast<std::size_t>(max) + 1, 0);
}

// The maximum: as set_max_threads set it, else what OpenMP would use now (a library caller's
// omp_set_num_threads is respected).
int ensure_max() {
  State& s = state();
  const int m = s.explicit_max ? s.max : std::max(1, omp_get_max_threads());
  if (m != s.max) reset(s, m);
  return s.max;
}

// A probe lost: back to the choice, and wait longer before the next probe, much longer when
// it lost by far (a probe of a team twice as slow costs twice its steps).
void lost_probe(State& s, bool by_far) {
  s.probing = false;
  s.windows_since_probe = 0;
  s.probe_wait = std::min((by_far ? kFarBackoff : 2) * s.probe_wait, kMaxProbeWait);
}

}  // namespace

int available_cpus() { return std::max(1, omp_get_num_procs()); }

int set_max_threads(int t) {
  State& s = state();
  // 0: OMP_NUM_THREADS when the environment sets it, else every CPU available.
  reset(s, t > 0 ? t : (std::getenv("OMP_NUM_THREADS") ? std::max(1, omp_get_max_threads()) : available_cpus()));
  s.explicit_max = true;
  omp_set_num_threads(s.max);
  return s.max;
}

int max_threads() { return ensure_max(); }

std::vector<std::int64_t> team_steps() { return state().steps; }

std::string describe_team_steps() {
  const auto& v = state().steps;
  std::int64_t total = 0;
  for (auto x : v) total += x;
  if (total == 0) return "no parallel MD steps (small system: serial loops)";
  std::string out;
  for (std::size_t t = v.size(); t-- > 1;) {
    if (v[t] == 0) continue;
    if (!out.empty()) out += ", ";
    out += fmt::format("{} thread{} for {:.0f}%", t, t == 1 ? "" : "s", 100.0 * static_cast<double>(v[t]) / static_cast<double>(total));
  }
  return out + " of the parallel MD steps";
}

TeamGovernor::TeamGovernor(std::size_t particles, std::size_t pairs) {
  const int max = ensure_max();
  active_ = (particles > kParallelMin || pairs > kParallelMin) && max > 1;
}

TeamGovernor::~TeamGovernor() {
  if (active_) omp_set_num_threads(state().max);
}

void TeamGovernor::begin_step() {
  if (!active_) return;
  State& s = state();
  if (s.choice <= 0) s.choice = s.max;
  const int other = s.choice == 1 ? s.max : 1;
  team_ = s.probing ? other : s.choice;
  omp_set_num_threads(team_);
  t0_ = std::chrono::steady_clock::now();
}

void TeamGovernor::end_step(bool rebuilt) {
  if (!active_) return;
  State& s = state();
  const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0_).count();
  ++s.steps[static_cast<std::size_t>(team_)];
  if (!rebuilt) s.acc_ns += ns, ++s.acc_steps;
  const int window = s.probing ? kProbeWindow : kWindow;
  ++s.window_steps;
  // A probe whose second step (the first after a team change is slow even on an idle machine)
  // takes more than kAbortFactor times the choice's mean has lost by far: end it now. On a
  // machine where another process keeps a core busy a two-thread step waits for a descheduled
  // thread and costs ~10 normal steps, so the probe's remaining steps would cost most of its price.
  if (s.probing && s.window_steps == 2 && !rebuilt && s.choice_ns > 0.0 && ns > kAbortFactor * s.choice_ns) {
    s.acc_ns = 0.0, s.acc_steps = 0, s.window_steps = 0;
    lost_probe(s, true);
    return;
  }
  if (s.window_steps < window) return;
  const double mean = s.acc_steps > 0 ? s.acc_ns / s.acc_steps : 0.0;
  const bool timed = s.acc_steps >= window / 2;
  s.acc_ns = 0.0, s.acc_steps = 0, s.window_steps = 0;
  if (!timed) return;  // mostly rebuilds: measure again
  if (s.probing) {
    if (s.choice_ns > 0.0 && mean < 0.97 * s.choice_ns) {
      s.probing = false;
      s.windows_since_probe = 0;
      s.choice = team_;  // the other team size was faster
      s.choice_ns = mean;
      s.probe_wait = kFirstProbeWait;
    } else {
      lost_probe(s, mean > 1.5 * s.choice_ns);
    }
    return;
  }
  s.choice_ns = mean;
  if (++s.windows_since_probe >= s.probe_wait) s.probing = true;
}

}  // namespace jamkit::engine
