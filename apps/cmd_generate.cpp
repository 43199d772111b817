// jamkit generate SCENE.toml -o RUN.h5   |   jamkit generate --resume RUN.h5
// Runs the compression protocol (engine::generate) and stores every relaxed jammed state.
// SIGINT / SIGTERM set a flag: the run stops after the current relaxation or write, with
// every stored state intact, and exits 128 + signal with one line saying how to resume.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <omp.h>

#include "exit_code.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "resume_check.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/threads.hpp"

namespace jamkit::apps {

namespace {

std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}

}  // namespace

Runner add_generate(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("generate", "Generate a jammed packing by quasi-static compression");
  struct Opts {
    std::string scene, output, resume;
    int threads = 0;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("scene", o->scene, "Scene file (TOML)")->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Run file to write (HDF5)");
  cmd->add_option("--resume", o->resume,
                  "Continue an interrupted run from its last stored state (with a scene file: verify it is the run's)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--force", o->force, "Replace an existing run file at -o (never an input, never a non-regular file)");
  cmd->add_option("--threads", o->threads, "Most threads to use (0 = OMP_NUM_THREADS or all CPUs available); fewer while that is faster")
      ->check(CLI::NonNegativeNumber);
  return [o, &g] {
    const bool resume = !o->resume.empty();
    if (!resume && o->scene.empty())
      throw core::InputError("", 0, "scene / --resume", "", "give a scene file (with -o) or --resume RUN.h5");
    if (!resume && o->output.empty()) throw core::InputError("", 0, "--output", "", "required with a scene file");
    if (resume && !o->output.empty())
      throw core::InputError("", 0, "--output", o->output, "not allowed with --resume (the run file is appended to)");
    if (resume && o->force) throw core::InputError("", 0, "--force", "", "not with --resume (nothing is replaced)");
    const int max_threads = engine::set_max_threads(o->threads);

    core::Scene scene;
    engine::GenerateStart start;
    std::optional<core::RunWriter> writer;
    std::string path;
    if (resume) {
      // The lock first, so that no other writer appends between the checks and the run.
      writer.emplace(core::RunWriter::open_existing(o->resume));
      path = writer->path();
      std::optional<core::Scene> given;
      if (!o->scene.empty()) given = core::load_scene(o->scene);
      ResumePlan plan = verify_resume(core::RunReader(path), given ? &*given : nullptr);
      scene = std::move(plan.scene);
      // No state yet (interrupted before the first one): start again from the scene.
      start = plan.last ? engine::GenerateStart::resume(*plan.last) : engine::GenerateStart::from_scene(scene);
    } else {
      path = o->output;
      scene = core::load_scene(o->scene);
      check_output(path, "-o", {{o->scene, "the scene file"}, {scene.start.from, "start.from of " + o->scene}},
                   Existing::needs_force, o->force);
      start = engine::GenerateStart::from_scene(scene);
      writer.emplace(core::RunWriter::create(path, scene.text, core::Provenance::current(scene.system.seed),
                                             o->force ? core::IfExists::replace : core::IfExists::refuse));
    }

    g_stop.store(false);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    const auto expected = static_cast<std::size_t>(engine::expected_states(scene));
    apps::Progress bar("generate", expected, g.verbosity());
    struct Row {
      std::size_t k;
      double xi, phi, fn, res, tres;
      std::int64_t nc, steps;
      double wall;
      std::string term;
    };
    std::vector<Row> rows;
    engine::GenerateOptions go;
    go.stop = &g_stop;
    go.threads_given = o->threads;
    go.on_state = [&](std::size_t k, const core::Packing& p, const core::StateInfo& in) {
      bar.update(k + 1, fmt::format("<xi_n> = {:.3e}", in.mean_overlap));
      rows.push_back({k, in.mean_overlap, in.packing_fraction, in.mean_fn, in.max_residual,
                      in.max_torque_residual, static_cast<std::int64_t>(p.contacts.size()), in.steps,
                      in.wall_s, in.termination});
    };
    // Never silent: during the search for the first jammed state too (a live line on a
    // terminal, a plain line every 10 s otherwise; JAMKIT_PROGRESS_INTERVAL overrides).
    go.on_progress = [&](const engine::ProtocolProgress& pg) {
      bar.update(static_cast<std::size_t>(pg.states),
                 fmt::format("{}compression step {}, phi {:.7f}, <xi_n> {:.3e}, {} relaxations, {} MD steps",
                             pg.searching ? "searching for the first jammed state: " : "", pg.compression_step,
                             pg.phi, pg.mean_overlap, pg.relaxations, pg.md_steps));
    };
    if (g.verbose)
      go.on_relaxation = [](double phi, const engine::RelaxReport& rr, const char* what) {
        fmt::print(stderr, "  phi {:.7f}  {:<10} {:<9} steps {:>8}  <xi_n> {:.3e}  Nc {:>6}  res {:.2e}  {:.2f} s\n", phi,
                   core::to_string(rr.termination), what, rr.steps, rr.mean_overlap, rr.n_contacts, rr.max_force_residual, rr.wall_s);
      };
    const engine::GenerateReport r = engine::generate(scene, *writer, std::move(start), go);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (r.termination == core::Termination::interrupted) bar.interrupted(fmt::format("{} states", r.states_total));
    else bar.finish(fmt::format("{} states", r.states_total));

    if (g.verbose) {
      fmt::print("{:>5} {:>11} {:>9} {:>11} {:>10} {:>10} {:>7} {:>9} {:>8} {}\n", "state", "<xi_n>", "phi",
                 "<fn>", "res_F", "res_tau", "Nc", "steps", "wall_s", "termination");
      for (const Row& w : rows)
        fmt::print("{:>5} {:>11.4e} {:>9.6f} {:>11.4e} {:>10.2e} {:>10.2e} {:>7} {:>9} {:>8.2f} {}\n", w.k, w.xi,
                   w.phi, w.fn, w.res, w.tres, w.nc, w.steps, w.wall, w.term);
      fmt::print("{}", r.full());
    }
    if (r.termination == core::Termination::interrupted) {
      const int sig = g_signal != 0 ? static_cast<int>(g_signal) : SIGINT;
      fmt::print(stderr, "jamkit generate: interrupted after {} stored states; continue with: jamkit generate --resume {}\n",
                 r.states_total, path);
      return 128 + sig;
    }
    if (!r.failure.empty()) {  // blown_up, phi_cap, box_too_small, no_progress (docs/engine.md, Limits)
      fmt::print(stderr, "jamkit generate: {} ({}) -> {}\n", r.failure, core::to_string(r.termination), path);
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    fmt::print("generate: {} -> {}\n", r.brief(), path);
    fmt::print("threads: up to {} ({} CPUs available); {}; force loop: {}\n", max_threads,
               engine::available_cpus(), engine::describe_team_steps(), r.pair_kernel);
    if (r.max_steps_states > 0) {
      fmt::print(stderr, "jamkit generate: {} stored states hit protocol.max_relax_steps = {} before reaching tol\n",
                 r.max_steps_states, scene.protocol.max_relax_steps);
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    if (r.termination == core::Termination::max_states) {
      fmt::print(stderr, "jamkit generate: stopped at protocol.max_states = {} before the target <xi_n>\n",
                 scene.protocol.max_states);
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
