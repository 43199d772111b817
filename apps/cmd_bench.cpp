// jamkit bench throughput --lammps-data FILE | --run RUN.h5 [--state k] | --scene S.toml
//                         [--params data/scenes/throughput.toml] [--steps N] [--threads T]
//                         [--frictionless] [--tile K] [--pair-kernel auto|simd|scalar]
// Times N plain MD steps (velocity Verlet + the contact law, as LAMMPS fix nve/sphere with
// gran/hooke/history) after a short warm-up and prints one JSON object. Contact parameters and
// dt come from --params (default data/scenes/throughput.toml, the values of the LAMMPS input
// ../shared/bench/lammps/in.throughput), so the comparison is like for like. --tile K replicates
// the packing K x K times (its periodic images side by side: the same packing, K^2 N disks) for
// the large-N scaling and memory figures.
#include <sys/resource.h>

#include <ctime>
#include <memory>

#include <fmt/format.h>
#include <omp.h>

#include "exit_code.hpp"
#include "commands.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/relax.hpp"
#include "jamkit/engine/threads.hpp"

namespace jamkit::apps {

namespace {

// K x K periodic images of p side by side: the same packing in a box K times wider and taller.
// Contacts are dropped (the engine finds them again; tangential springs start at zero).
core::Packing tile_packing(const core::Packing& p, int k) {
  core::Packing t;
  t.box = p.box;
  t.box.lx *= k;
  t.box.ly *= k;
  const std::size_t n = p.size();
  for (int iy = 0; iy < k; ++iy)
    for (int ix = 0; ix < k; ++ix)
      for (std::size_t q = 0; q < n; ++q) {
        t.x.push_back(p.x[q] + ix * p.box.lx);
        t.y.push_back(p.y[q] + iy * p.box.ly);
        t.radius.push_back(p.radius[q]);
        t.angle.push_back(p.angle.empty() ? 0.0 : p.angle[q]);
      }
  t.friction = p.friction;
  return t;
}

}  // namespace

Runner add_bench(CLI::App& app, const GlobalOptions&) {
  auto* bench = app.add_subcommand("bench", "Benchmarks against LAMMPS");
  bench->require_subcommand(1);
  auto* tp = bench->add_subcommand("throughput", "ns per particle-step of the force loop and integration");
  struct Opts {
    std::string lammps_data, run, scene, params = "data/scenes/throughput.toml";
    int state = -1;
    long steps = 1000, warmup = 100;
    int threads = 0;
    bool frictionless = false;
    int tile = 1;
    std::string kernel = "auto";
  };
  auto o = std::make_shared<Opts>();
  tp->add_option("--lammps-data", o->lammps_data, "Packing from a LAMMPS data file (atom_style sphere)")
      ->check(CLI::ExistingFile);
  tp->add_option("--run", o->run, "Packing from a jamkit run file")->check(CLI::ExistingFile);
  tp->add_option("--state", o->state, "State of --run (-1 = last)")->check(integer_in(-1, kMaxIndex));
  tp->add_option("--scene", o->scene, "Packing from a scene's start (start.from or random placement)")
      ->check(CLI::ExistingFile);
  tp->add_option("--params", o->params, "Scene whose [contact] and protocol.dt are used");
  tp->add_option("--steps", o->steps, "Timed MD steps")->check(CLI::PositiveNumber);
  tp->add_option("--warmup", o->warmup, "Untimed MD steps first")->check(CLI::NonNegativeNumber);
  tp->add_option("--threads", o->threads, "OpenMP threads (0 = default)")->check(CLI::NonNegativeNumber);
  tp->add_flag("--frictionless", o->frictionless, "Set mu = 0 (no springs, no rotation): the frictionless loop");
  tp->add_option("--tile", o->tile, "Replicate the packing K x K times (periodic images; springs start at 0)")
      ->check(CLI::Range(1, 100));
  tp->add_option("--pair-kernel", o->kernel,
                 "Force loop: auto (time both on the first steps, keep the faster), simd or scalar")
      ->check(CLI::IsMember({"auto", "simd", "scalar"}));
  return [o] {
    const int given = !o->lammps_data.empty() + !o->run.empty() + !o->scene.empty();
    if (given != 1)
      throw core::InputError("", 0, "--lammps-data / --run / --scene", std::to_string(given) + " given",
                             "give exactly one packing source");
    const core::Scene params = core::load_scene(o->params);
    core::Packing p;
    if (!o->lammps_data.empty()) {
      p = core::read_lammps_data(o->lammps_data);
    } else if (!o->run.empty()) {
      core::RunReader r(o->run);
      if (r.n_states() == 0) throw core::InputError(o->run, 0, "states", "0", "the run holds no state");
      const long k = o->state < 0 ? static_cast<long>(r.n_states()) - 1 : o->state;
      p = r.read_state(static_cast<std::size_t>(k)).packing;
    } else {
      p = engine::GenerateStart::from_scene(core::load_scene(o->scene)).packing;
    }
    if (o->tile > 1) p = tile_packing(p, o->tile);
    core::ContactParams c = params.contact;
    if (o->frictionless) c.friction = 0.0;
    const int max_threads = engine::set_max_threads(o->threads);
    engine::SimulationOptions so;
    so.kernel = o->kernel == "simd" ? engine::PairKernel::simd
                : o->kernel == "scalar" ? engine::PairKernel::scalar : engine::PairKernel::automatic;
    engine::Simulation sim(p, c, so);
    p = core::Packing{};  // only the simulation's memory from here on
    const double dt = engine::automatic_dt(params, sim.min_mass(), sim.max_radius());
    // a throughput of a blown-up run would be a number of NaN arithmetic: refused (exit 3)
    auto blew_up = [&](const engine::MdReport& m, const char* phase) {
      if (m.termination != core::Termination::blown_up) return false;
      fmt::print(stderr, "jamkit bench throughput: the {} blew up after {} MD steps (a position or velocity went "
                 "non-finite at dt = {:.4g}); no throughput reported\n", phase, m.steps, dt);
      return true;
    };
    if (blew_up(engine::run_md(sim, dt, o->warmup), "warm-up"))
      return static_cast<int>(apps::ExitCode::not_converged);
    // CPU time next to wall time: on a shared machine the wall time includes waiting for a core.
    const std::vector<std::int64_t> team0 = engine::team_steps();
    const std::clock_t c0 = std::clock();
    const engine::MdReport r = engine::run_md(sim, dt, o->steps);
    const double cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (blew_up(r, "timed run")) return static_cast<int>(apps::ExitCode::not_converged);
    // Timed MD steps by team size (index 0 unused): the engine runs with fewer threads while
    // that is faster (docs/engine.md, Determinism and threads).
    std::string team_list;
    {
      const std::vector<std::int64_t> t1 = engine::team_steps();
      for (std::size_t t = 1; t < t1.size(); ++t)
        team_list += fmt::format("{}{}", t > 1 ? ", " : "", t1[t] - (t < team0.size() ? team0[t] : 0));
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double max_rss = 1024.0 * static_cast<double>(ru.ru_maxrss);  // Linux: kilobytes
    sim.compute_forces(0.0);
    const double n = static_cast<double>(sim.size());
    const double nc = static_cast<double>(sim.sums().n_contacts);
    fmt::print(
        "{{\"ns_per_particle_step\": {:.3f}, \"contacts_per_particle\": {:.4f}, \"coordination\": {:.4f}, "
        "\"pairs_per_particle\": {:.4f}, \"threads\": {}, \"n_particles\": {}, \"steps\": {}, \"rebuilds\": {}, "
        "\"wall_s\": {:.4f}, \"cpu_s\": {:.4f}, \"ns_per_particle_step_cpu\": {:.3f}, \"law\": \"{}\", \"friction\": {}, \"dt\": {}, \"kn\": {}, \"kt_over_kn\": {}, "
        "\"damping_normal\": {}, \"damping_tangential\": {}, \"engine_bytes_per_particle\": {:.1f}, "
        "\"max_rss_bytes_per_particle\": {:.1f}, \"tile\": {}, \"timed_steps_by_team\": [{}], \"pair_kernel\": \"{}\"}}\n",
        1e9 * r.wall_s / (n * static_cast<double>(r.steps)), nc / n, 2.0 * nc / n,
        static_cast<double>(sim.n_pairs()) / n, max_threads, sim.size(), r.steps, r.rebuilds, r.wall_s,
        cpu_s, 1e9 * cpu_s / (n * static_cast<double>(r.steps) * max_threads),
        core::to_string(c.law), c.friction, dt, c.kn, c.kt_over_kn, c.damping_normal, c.damping_tangential,
        static_cast<double>(sim.memory_bytes()) / n, max_rss / n, o->tile, team_list, sim.pair_kernel());
    return 0;
  };
}

}  // namespace jamkit::apps
