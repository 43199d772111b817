// jamkit::engine protocol — what `jamkit generate` does (docs/engine.md, Protocol): start from random
// placement (or a given configuration), compress quasi-statically by affine rescaling of
// positions and box (radii fixed), relax after every step, and store each relaxed jammed state
// whose <xi_n> lands on the grid first_mean_overlap * 10^(k / states_per_decade), until
// <xi_n> exceeds target_mean_overlap.
//
//   core::RunWriter w = core::RunWriter::create(path, scene.text, core::Provenance::current(seed));
//   engine::GenerateReport r = engine::generate(scene, w, engine::GenerateStart::fresh(scene), opts);
//
// Step sizes: a coarse step in phi while unjammed, halved whenever a step jams the packing
// beyond the next grid value; once jammed, steps from the secant of <xi_n>(phi) (a relaxed
// jammed state's <xi_n> is roughly linear in phi - phi_J), rejected and retried when they
// overshoot. Everything the next step depends on is a function of the last stored state and
// of the attributes stored with it (StateInfo::extra), so --resume continues bit for bit.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/relax.hpp"

namespace jamkit::engine {

// Where a run starts.
struct GenerateStart {
  core::Packing packing;               // the configuration (random placement, a file, a stored state)
  std::optional<core::StateInfo> resumed;  // set when continuing a run from its last stored state
  // Random placement, or start.from of the scene (a jamkit run or a LAMMPS data file).
  static GenerateStart from_scene(const core::Scene& scene);
  // The last stored state of an interrupted run.
  static GenerateStart resume(const core::StoredState& last);
};

// Where the protocol is, for a progress display (GenerateOptions::on_progress).
struct ProtocolProgress {
  std::int64_t states = 0;          // stored so far (in the run file)
  bool searching = false;           // no state stored yet: the search for the first jammed state
  std::int64_t compression_step = 0;  // compression steps of the run so far, this one included
  double phi = core::kNaN;          // packing fraction of the trial being relaxed
  double mean_overlap = core::kNaN; // its <xi_n> now
  std::int64_t relaxations = 0;     // finished relaxations of the run
  std::int64_t md_steps = 0;        // MD steps of the run, the running relaxation's included
  double wall_s = 0.0;              // seconds of the run (earlier invocations included)
};

struct GenerateOptions {
  const std::atomic<bool>* stop = nullptr;  // checked between and during relaxations
  // Called after each stored state (index, packing, info): progress display.
  std::function<void(std::size_t, const core::Packing&, const core::StateInfo&)> on_state;
  // Called after each relaxation (packing fraction, its report, the decision taken: "unjammed",
  // "rejected", "accepted", "stored"): the --verbose log.
  std::function<void(double, const RelaxReport&, const char*)> on_relaxation;
  // Called during relaxations (every 256 MD steps) and after each: progress display.
  std::function<void(const ProtocolProgress&)> on_progress;
  SimulationOptions simulation;             // neighbour-list skin, spatial sorting
  // What the caller asked for --threads (-1: not said); reported next to what was used
  // (GenerateReport::threads_*). The thread count itself is set by set_max_threads.
  int threads_given = -1;
  double coarse_phi_step = 0.02;            // initial step in phi while unjammed; halved near jamming
};

struct GenerateReport {
  // target_reached, interrupted, max_states, or a failure (exit 3, `failure` says why):
  // blown_up (a relaxation's forces or kinetic energy went non-finite or ran away),
  // "phi_cap" (the packing fraction passed max_packing_fraction), "box_too_small" (a
  // compression would make the box narrower than the nearest-image rule allows),
  // "no_progress" (kMaxStuckRelaxations relaxations in a row hit max_relax_steps, or
  // kMaxRelaxationsPerState relaxations without a stored state)
  core::Termination termination = core::Termination::not_run;  // core::to_string: the JSON name
  std::string failure;              // one line for the user on a failure: what, where, the likely key
  std::int64_t states_stored = -1;  // by this invocation
  std::int64_t states_total = -1;   // in the run file
  std::int64_t relaxations = -1;    // including rejected trial steps
  std::int64_t rejected_steps = -1; // compression steps undone (overshoot)
  std::int64_t md_steps = -1;       // by this invocation
  std::int64_t max_steps_states = -1;  // stored states whose relaxation hit max_relax_steps
  double max_residual = core::kNaN;    // largest max_residual (force or torque) of the stored states
  double final_mean_overlap = core::kNaN;
  double dt = core::kNaN;           // base timestep used
  double wall_s = core::kNaN;
  double relax_s = core::kNaN;      // of which relaxation
  double write_s = core::kNaN;      // of which writing the run file
  // Below jamming: the search up to and including the first stored state; above: the rest.
  // Of the whole run (a resumed run adds its earlier invocations; -1 / NaN when the run file
  // predates these attributes). Seconds are wall time.
  std::int64_t search_relaxations = -1, search_md_steps = -1;
  double search_s = core::kNaN;
  std::int64_t above_relaxations = -1, above_md_steps = -1;
  double above_s = core::kNaN;
  // What was asked against what was used, and where the seconds went (this invocation).
  double tol_given = core::kNaN;     // protocol.tol of the scene
  double tol_used = core::kNaN;      // the relaxations' tolerance
  std::string relaxer;               // protocol.relaxer used ("fire", "damped")
  int threads_given = -1;            // GenerateOptions::threads_given
  int threads_max = -1;              // the most the run could use (max_threads())
  std::string threads_used;          // how the MD steps were shared out (describe_team_steps())
  std::string pair_kernel;           // the force loops this run's simulations chose (describe_pair_kernels())
  std::int64_t rebuilds = -1;        // neighbour-list rebuilds in the relaxations
  double rebuild_s = core::kNaN;     // their wall seconds (part of relax_s)

  // One line: states, final <xi_n>, MD steps, seconds, max residual against tol (the CLI's
  // summary). And the full form (the CLI's -v): termination, asked against used, the cost
  // below and above jamming, per-phase seconds.
  std::string brief() const;
  std::string full() const;
};

GenerateReport generate(const core::Scene& scene, core::RunWriter& writer, GenerateStart start,
                        const GenerateOptions& options);

// Expected number of stored states: the grid values from first to the first beyond target.
std::int64_t expected_states(const core::Scene& scene);

// What a scene needs checked beyond its key ranges before any work (docs/engine.md, Limits):
// protocol.dt below velocity Verlet's limit for the stiffest, most damped contact (over
// FIRE's growth), protocol.tol above the rounding floor, the box at phi = 1 wide enough for
// the nearest-image rule, and (random placement) the memory estimate against the memory the
// machine has available. Throws InputError naming the key, its value and the limit.
// GenerateStart::from_scene and generate call it.
void check_scene(const core::Scene& scene);
// A start configuration: at least 2 disks, finite positions and box, radii > 0, no two disks at
// one point, a box at least min_box_side wide. Throws InputError naming `source`.
void check_start(const core::Packing& p, const std::string& source, const SimulationOptions& sim = {});

// Narrowest box side the engine accepts: twice the largest contact distance plus the Verlet
// skin, so that each pair has one nearest image (docs/engine.md, Neighbour lists).
double min_box_side(double max_radius, const SimulationOptions& sim = {});
// The packing fraction above which the protocol stops ("phi_cap"): 1.25 times that of a
// hexagonal packing of the smallest disks at a centre distance 2 r_min - target overlap; no
// state with <xi_n> <= target can be that dense.
double max_packing_fraction(const core::Scene& scene, double min_radius);
// Memory estimate of a run of the scene (two simulations, the stored packing, the placement),
// bytes per particle (docs/engine.md, Limits); and the memory the machine has available
// (/proc/meminfo MemAvailable, else sysconf), -1 if unknown.
double bytes_per_particle(const core::Scene& scene);
double available_memory_bytes();

// No-progress guard of the compression loop (GenerateReport::termination no_progress).
inline constexpr int kMaxStuckRelaxations = 3;
inline constexpr int kMaxRelaxationsPerState = 2000;

}  // namespace jamkit::engine
