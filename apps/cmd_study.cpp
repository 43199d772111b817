// jamkit study STUDY.toml -o DIR — an ensemble of ordinary runs (scenes × seeds), each generated
// and analysed by the jamkit command itself, then combined over seeds (docs/study.md).
//
//   DIR/<scene>/seed-<k>.toml           the run's scene (the study's overrides and seed applied)
//   DIR/<scene>/seed-<k>.h5             the run file (jamkit generate)
//   DIR/<scene>/seed-<k>.analysis.json  jamkit analyze --all --clusters --json
//   DIR/<scene>/seed-<k>.done.json      written last: the run is finished (skipped when rerun)
//   DIR/ensemble.json, DIR/ensemble.csv the ensemble over seeds at matched <xi_n>
//   DIR/ensemble_scaling.csv            phi_J and the exponents per seed, over seeds, of the ensemble
//
// Each run is a child process (`jamkit generate`, `jamkit analyze`), so a run is exactly what a
// user typing those commands gets, a blow-up stays inside its run, and Ctrl-C stops the run in
// progress the way it stops `jamkit generate` (every stored state readable). Rerunning the same
// command continues: finished runs are skipped, an interrupted one is resumed.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "exit_code.hpp"
#include "analysis_output.hpp"
#include "resume_check.hpp"
#include "commands.hpp"
#include "study_ensemble.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/core/study.hpp"

namespace jamkit::apps {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

volatile std::sig_atomic_t g_child = 0;
volatile std::sig_atomic_t g_signal = 0;

// A signal sent to the study alone is passed on to the run in progress (from a terminal the
// child gets SIGINT itself as well: a second one changes nothing). Either way the child stops as
// `jamkit generate` does.
extern "C" void forward_signal(int sig) {
  g_signal = sig;
  if (g_child > 0) kill(static_cast<pid_t>(g_child), sig);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Written whole or not at all (temporary + rename), so an interrupted study never leaves half a file.
void write_atomically(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + fmt::format(".tmp-{}", getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!(out << text) || !out.flush())
      throw core::InputError(p.string(), 0, "-o", p.parent_path().string(), "cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) throw core::InputError(p.string(), 0, "-o", p.parent_path().string(), "cannot write: " + ec.message());
}

// Runs this executable with `args`; stdout to `log` (appended), stderr inherited (progress,
// errors). Returns the exit code, or 128 + signal.
int run_child(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<char*> argv;
  static const std::string self = "/proc/self/exe";
  std::string arg0 = "jamkit";
  argv.push_back(arg0.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(fmt::format("fork: {}", std::strerror(errno)));
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) dup2(fd, STDOUT_FILENO), close(fd);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  g_child = pid;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  g_child = 0;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

struct StudyArgs {
  std::string study, output, fit_weights = "mighell";
  int threads = 0;
  bool dry_run = false;
};

struct RunPaths {
  fs::path scene, run, analysis, done, log;
};

RunPaths paths_of(const fs::path& dir, const core::StudyScene& sc, std::uint64_t seed) {
  const fs::path d = dir / sc.name;
  const std::string stem = fmt::format("seed-{}", seed);
  return {d / (stem + ".toml"), d / (stem + ".h5"), d / (stem + ".analysis.json"), d / (stem + ".done.json"),
          d / (stem + ".log")};
}

// The ensemble of one scene from its finished runs.
ordered_json scene_ensemble(const core::StudyScene& sc, const fs::path& dir) {
  std::vector<SeedStates> seeds;
  std::vector<ordered_json> run_scaling;  // each run's own phi_J and exponents (analyze --all)
  std::vector<std::string> run_files;
  ordered_json runs = ordered_json::array();
  for (const auto& run : sc.runs) {
    const RunPaths p = paths_of(dir, sc, run.seed);
    if (!fs::exists(p.done)) continue;
    ordered_json done = ordered_json::parse(read_text(p.done));
    runs.push_back(done);
    ordered_json a = ordered_json::parse(read_text(p.analysis));
    SeedStates s;
    s.seed = run.seed;
    for (auto& st : a["states"]) s.states.push_back(std::move(st));
    seeds.push_back(std::move(s));
    run_scaling.push_back(a.contains("scaling") ? a["scaling"] : ordered_json());
    run_files.push_back(p.run.string());
  }
  const core::ProtocolParams& pr = sc.runs.front().scene.protocol;
  const EnsembleGrid grid{pr.first_mean_overlap, pr.states_per_decade};
  ordered_json j;
  j["name"] = sc.name;
  j["label"] = sc.label;
  j["scene_file"] = sc.file;
  j["contact_law"] = core::to_string(sc.runs.front().scene.contact.law);
  j["friction"] = sc.runs.front().scene.contact.friction;
  j["kt_over_kn"] = sc.runs.front().scene.contact.kt_over_kn;
  j["n_particles"] = sc.runs.front().scene.system.n_particles;
  j["grid"] = {{"first_mean_overlap", grid.first_mean_overlap}, {"states_per_decade", grid.states_per_decade}};
  j["runs"] = runs;
  const Matching m = match_states(seeds, grid);
  j["dropped_states"] = m.dropped;
  j["states"] = ensemble_states(seeds, grid);
  j["scaling"] = ensemble_scaling(seeds, run_scaling, j["states"]);
  // P(f~n) averaged over seeds against pooled, at every matched state.
  std::vector<std::unique_ptr<core::RunReader>> readers;
  for (const auto& f : run_files) readers.push_back(std::make_unique<core::RunReader>(f));
  ordered_json dists = ordered_json::array();
  for (const MatchedState& ms : m.states) {
    std::vector<std::vector<double>> fn;
    for (std::size_t a = 0; a < ms.seed_index.size(); ++a) {
      const ordered_json& st = seeds[ms.seed_index[a]].states[ms.state_index[a]];
      const auto k = st["state"].get<std::size_t>();
      const core::StoredState s = readers[ms.seed_index[a]]->read_state(k);
      std::vector<double> v;
      for (const auto& c : s.packing.contacts) v.push_back(c.fn);
      fn.push_back(std::move(v));
    }
    ordered_json d = fn_distribution(fn, 50, 40, 1e-4);
    d["grid_index"] = ms.grid_index;
    dists.push_back(std::move(d));
  }
  j["fn_distributions"] = dists;
  return j;
}

int run_study(const StudyArgs& a, const GlobalOptions& g) {
  if (a.output.empty()) throw core::InputError("", 0, "-o", "", "required: the study's output folder");
  if (a.fit_weights != "mighell" && a.fit_weights != "observed")
    throw core::InputError("", 0, "--fit-weights", a.fit_weights, "expected mighell or observed");
  const core::Study st = core::load_study(a.study);  // every scene and override checked first
  const fs::path dir(a.output);
  const std::size_t total = st.n_runs();
  if (a.dry_run) {
    for (const auto& sc : st.scenes)
      for (const auto& run : sc.runs)
        fmt::print("{} seed {}: N = {}, {} law, mu = {} -> {}\n", sc.name, run.seed, run.scene.system.n_particles,
                   core::to_string(run.scene.contact.law), run.scene.contact.friction,
                   paths_of(dir, sc, run.seed).run.string());
    return 0;
  }
  std::error_code ec;
  if (fs::exists(dir) && !fs::is_directory(dir)) throw core::InputError(dir.string(), 0, "-o", dir.string(), "exists and is not a folder");
  // Every run's scene file is checked against an earlier study's before any run starts.
  for (const auto& sc : st.scenes) {
    fs::create_directories(dir / sc.name, ec);
    if (ec) throw core::InputError((dir / sc.name).string(), 0, "-o", dir.string(), "cannot create folder: " + ec.message());
    for (const auto& run : sc.runs) {
      const RunPaths p = paths_of(dir, sc, run.seed);
      if (!fs::exists(p.scene)) continue;
      const std::string earlier = read_text(p.scene);
      if (earlier == run.text) continue;
      // Written by another study file (another seed list, a subset, the file moved): the same
      // run if every scene key is the same (docs/study.md, Resuming); else refused, naming the key.
      const auto a = scene_key_values(core::parse_scene(earlier, p.scene.string()));
      const auto b = scene_key_values(run.scene);
      for (std::size_t q = 0; q < a.size(); ++q)
        if (a[q].second != b[q].second)
          throw core::InputError(p.scene.string(), 0, a[q].first, a[q].second,
                                 fmt::format("this output folder holds a run of a different scene (the study asks "
                                             "for {} = {}); use another -o or remove it",
                                             b[q].first, b[q].second));
    }
  }

  std::signal(SIGINT, forward_signal);
  std::signal(SIGTERM, forward_signal);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t index = 0;
  int worst = 0;
  for (const auto& sc : st.scenes) {
    for (const auto& run : sc.runs) {
      ++index;
      const RunPaths p = paths_of(dir, sc, run.seed);
      const std::string tag = fmt::format("study: [{}/{}] {} seed {}", index, total, sc.name, run.seed);
      if (fs::exists(p.done)) {
        const ordered_json d = ordered_json::parse(read_text(p.done));
        if (!g.quiet) fmt::print("{}: done earlier ({} states)\n", tag, d.value("states", 0));
        std::fflush(stdout);
        worst = std::max(worst, d.value("generate_exit", 0));
        continue;
      }
      if (!fs::exists(p.scene)) write_atomically(p.scene, run.text);
      std::vector<std::string> gen;
      if (g.quiet) gen.push_back("-q");
      gen.push_back("generate");
      const bool resume = fs::exists(p.run);
      if (resume) gen.insert(gen.end(), {"--resume", p.run.string()});
      else gen.insert(gen.end(), {p.scene.string(), "-o", p.run.string()});
      gen.insert(gen.end(), {"--threads", std::to_string(a.threads)});
      if (!g.quiet) {
        fmt::print(stderr, "{}: {} {}\n", tag, resume ? "resuming" : "generating", p.run.string());
        std::fflush(stderr);
      }
      const auto tg = std::chrono::steady_clock::now();
      const int rc = run_child(gen, p.log);
      const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count();
      if (rc > 128 || g_signal != 0) {
        fmt::print(stderr, "jamkit study: interrupted in {} seed {}; run the same command again to continue\n",
                   sc.name, run.seed);
        return rc > 128 ? rc : 128 + static_cast<int>(g_signal);
      }
      if (rc != 0 && rc != static_cast<int>(apps::ExitCode::not_converged)) {
        fmt::print(stderr, "jamkit study: jamkit generate failed for {} seed {} (exit {}; its output: {})\n", sc.name,
                   run.seed, rc, p.log.string());
        return rc == static_cast<int>(apps::ExitCode::bad_input) ? rc : static_cast<int>(apps::ExitCode::internal_error);
      }
      worst = std::max(worst, rc);
      std::vector<std::string> an = {"-q", "analyze", p.run.string(), "--all", "--clusters", "--json",
                                     p.analysis.string(), "--no-hist", "--fit-weights", a.fit_weights};
      const auto ta = std::chrono::steady_clock::now();
      const int rca = run_child(an, p.log);
      const double an_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ta).count();
      if (rca > 128 || g_signal != 0) {
        fmt::print(stderr, "jamkit study: interrupted in {} seed {}; run the same command again to continue\n",
                   sc.name, run.seed);
        return rca > 128 ? rca : 128 + static_cast<int>(g_signal);
      }
      if (rca != 0) {
        fmt::print(stderr, "jamkit study: jamkit analyze failed for {} seed {} (exit {}; its output: {})\n", sc.name,
                   run.seed, rca, p.log.string());
        return static_cast<int>(apps::ExitCode::internal_error);
      }
      const core::RunReader reader(p.run.string());
      ordered_json done;
      done["scene"] = sc.name;
      done["seed"] = run.seed;
      done["run_file"] = p.run.string();
      done["states"] = reader.n_states();
      done["generate_exit"] = rc;
      done["generate_s"] = gen_s;
      done["analyze_s"] = an_s;
      done["fit_weights"] = a.fit_weights;
      if (reader.n_states() > 0) {
        const core::StateInfo last = reader.read_state(reader.n_states() - 1).info;
        done["md_steps"] = last.total_steps;
        done["run_wall_s"] = last.total_wall_s;  // the run's own clock, over every resume
        done["final_mean_overlap"] = last.mean_overlap;
      }
      write_atomically(p.done, done.dump(2) + "\n");
      if (!g.quiet)
        fmt::print("{}: {} states to <xi_n> = {:.3e}, {} MD steps, {:.1f} s generate + {:.1f} s analyze{}\n", tag,
                   reader.n_states(), done.value("final_mean_overlap", 0.0), done.value("md_steps", 0), gen_s, an_s,
                   rc == 0 ? "" : " (not converged)");
      std::fflush(stdout);  // in order with the runs' progress on stderr
    }
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  ordered_json ens;
  ens["study"] = st.name;
  ens["source"] = a.study;
  ens["fit_weights"] = a.fit_weights;
  ens["matching"] =
      "nearest point k of the protocol grid first_mean_overlap * 10^(k / states_per_decade); per seed the "
      "nearest state at k; observables as mean, standard error over seeds and count (docs/study.md)";
  ens["scenes"] = ordered_json::array();
  std::string csv, scaling_csv;
  for (const auto& sc : st.scenes) {
    ordered_json s = scene_ensemble(sc, dir);
    csv += ensemble_csv(sc.name, s["states"], csv.empty());
    scaling_csv += ensemble_scaling_csv(sc.name, s["scaling"], scaling_csv.empty());
    ens["scenes"].push_back(std::move(s));
  }
  write_atomically(dir / "ensemble.json", ens.dump(1) + "\n");
  write_atomically(dir / "ensemble.csv", csv);
  write_atomically(dir / "ensemble_scaling.csv", scaling_csv);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!g.quiet)
    fmt::print("study: {} runs of {} scenes in {:.1f} s -> {}\n", total, st.scenes.size(), wall,
               (dir / "ensemble.json").string());
  return worst;
}

}  // namespace

Runner add_study(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("study", "Run a study: scenes x seeds, each generated and analysed, then ensembles");
  auto a = std::make_shared<StudyArgs>();
  cmd->add_option("study", a->study, "Study file (TOML, docs/study.md)")->required();
  cmd->add_option("-o,--output", a->output, "Output folder (rerun the same command to continue)")->required();
  cmd->add_option("--threads", a->threads, "Threads of each run's engine (0 = automatic)")->check(CLI::Range(0, 4096));
  cmd->add_option("--fit-weights", a->fit_weights, "Weights of the P(f) fits: mighell or observed (docs/fits.md)")
      ->capture_default_str();
  cmd->add_flag("--dry-run", a->dry_run, "List the runs and their files, run nothing");
  return [a, &g] { return run_study(*a, g); };
}

}  // namespace jamkit::apps
