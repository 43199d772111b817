// jamkit report RUN.h5 -o DIR — the paper's figures, a summary and (with --vtk) ParaView files.
//
// The figures are drawn by apps/report/jamkit_report.py (matplotlib) from the analysis files of
// docs/analysis-output.md, which land in DIR first: DIR/analysis.json, DIR/analysis.csv,
// DIR/analysis.h5. The script is found next to the installed binary
// (<prefix>/share/jamkit/jamkit_report.py), else in the source tree the binary was built from;
// JAMKIT_REPORT_SCRIPT and JAMKIT_PYTHON in the environment override both.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "exit_code.hpp"
#include "analysis_output.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "packing_input.hpp"
#include "jamkit/core/error.hpp"
#include "progress.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "vtk.hpp"

extern char** environ;

namespace jamkit::apps {

namespace fs = std::filesystem;

namespace {

struct ReportOptions {
  std::string run;                   // run file (HDF5)
  std::string output;                // output directory
  std::string analysis;              // precomputed analysis JSON ("" = compute in-process)
  std::string hist;                  // its histogram HDF5 file ("" = the run file, as analyze writes)
  std::string csv;                   // its CSV table (optional; copied next to the report)
  std::vector<std::string> compare;  // further analysis JSON files overlaid in Fig. 2
  std::vector<std::string> labels;   // labels of this run and each --compare
  std::vector<int> states;           // states for the distribution panels (default: up to 4)
  int state = -1;                    // state for the single-state panels (-1: last jammed)
  std::string formats = "png,pdf";   // figure formats; PNG is always written (report.md embeds it)
  bool vtk = false;                  // also write DIR/vtk/ (ParaView)
  bool no_figures = false;           // true: analysis files and VTK only, no python
  bool rigidity = false;             // in-process analysis: also the equilibrium matrix per state
  bool clusters = false;             // in-process analysis: also the rigid clusters per state (Fig. 8)
  network::BinVariance fit_weights = network::BinVariance::mighell;  // in-process analysis's fits
};

// The analysis files of a report, all inside the report directory.
struct AnalysisFiles {
  std::string json;  // DIR/analysis.json (the --all form)
  std::string csv;   // DIR/analysis.csv
  std::string hist;  // DIR/analysis.h5 (histograms under /analysis/states/<k>/)
};

// Runs the analysis in-process on every state of `run` (the same code as `jamkit analyze
// --all`, fits included) and writes files.json, files.csv and the histograms into files.hist.
void run_analysis_for_report(const core::RunReader& run, const AnalysisFiles& files, bool rigidity,
                             network::BinVariance fit_weights, const GlobalOptions& g, bool clusters = false) {
  std::vector<std::size_t> states(run.n_states());
  for (std::size_t k = 0; k < states.size(); ++k) states[k] = k;
  const network::RigidityOptions ro;
  const network::ClusterOptions co;
  network::AnalysisOptions opt;
  opt.fit.variance = fit_weights;
  const RunAnalysis res = analyze_run(run, states, network::NetworkOptions{}, opt, core::kNaN, true, g.verbosity(), {},
                                      rigidity ? &ro : nullptr, clusters ? &co : nullptr);
  nlohmann::ordered_json doc = run_json(run.path(), res.states);
  doc["scaling"] = scaling_json(res.states);  // as jamkit analyze --all writes it
  write_text_file(files.json, doc.dump(2) + "\n", "-o");
  write_text_file(files.csv, csv_table(res.states), "-o");
  // A fresh file, replaced in one rename: no histograms of an older analysis stay behind.
  core::write_named_arrays(files.hist, res.groups, true);
}

// Figure formats matplotlib writes (the script checks the installed matplotlib too).
const std::vector<std::string>& known_formats() {
  static const std::vector<std::string> f = {"png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg",
                                             "tif", "tiff", "webp", "pgf", "raw", "rgba"};
  return f;
}

void check_formats(const std::string& formats) {
  std::size_t n = 0;
  for (std::size_t a = 0; a <= formats.size();) {
    std::size_t b = formats.find(',', a);
    if (b == std::string::npos) b = formats.size();
    std::string f = formats.substr(a, b - a);
    f.erase(0, f.find_first_not_of(' '));
    f.erase(f.find_last_not_of(' ') + 1);
    if (!f.empty()) {
      ++n;
      if (std::find(known_formats().begin(), known_formats().end(), f) == known_formats().end())
        throw core::InputError("command line", 0, "--formats", formats,
                               fmt::format("unknown figure format '{}' (known: {})", f, fmt::join(known_formats(), ", ")));
    }
    a = b + 1;
  }
  if (n == 0) throw core::InputError("command line", 0, "--formats", formats, "names no format (e.g. png,pdf)");
}

// Refuses a report whose files would replace one of its inputs: DIR/analysis.* (unless the
// input is the very file it would be copied to, which is then left as it is), report.md, the
// figures and the tables the script writes. Checked before DIR is created or anything is written.
void check_report_outputs(const ReportOptions& o) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(o.output, ec)) && !fs::is_directory(o.output, ec))
    throw core::InputError(o.output, 0, "-o", o.output, "exists and is not a directory");
  std::vector<NamedInput> inputs = {{o.run, "the run file"}, {o.analysis, "--analysis"}, {o.hist, "--hist"},
                                    {o.csv, "--csv"}};
  for (const auto& c : o.compare) inputs.push_back({c, "--compare"});
  const fs::path dir(o.output);
  auto check = [&](const std::string& name, const std::string& copied_from) {
    std::vector<NamedInput> others;
    for (const auto& in : inputs)
      if (!(copied_from == in.role && same_file(in.path, (dir / name).string()))) others.push_back(in);
    check_output((dir / name).string(), "-o", others);
  };
  if (!fs::is_directory(o.output, ec)) return;  // created: nothing in it can be an input
  check("analysis.json", o.analysis.empty() ? "" : "--analysis");
  check("analysis.csv", o.csv.empty() ? "" : "--csv");
  check("analysis.h5", o.hist.empty() ? "" : "--hist");
  if (o.no_figures) return;
  for (const char* name : {"report.md", "summary.csv", "summary.json", "figure_data.json"}) check(name, "");
  std::vector<std::string> formats = {"png"};
  for (const auto& f : known_formats())
    if (o.formats.find(f) != std::string::npos) formats.push_back(f);
  for (const char* fig : {"fig1_fn_distribution", "fig2_fit_parameters", "fig3_ft_distribution", "fig4_mobilization",
                          "fig5_correlation", "fig6_force_chains", "fig7_isostaticity"})
    for (const auto& f : formats) check(fmt::format("{}.{}", fig, f), "");
}

// Copies src to dst unless they are the same file.
void copy_into(const std::string& src, const std::string& dst, const char* flag) {
  std::error_code ec;
  if (!fs::exists(src)) throw core::InputError(src, 0, flag, src, "no such file");
  if (fs::exists(dst) && fs::equivalent(src, dst, ec)) return;
  fs::copy_file(src, dst, fs::copy_options::overwrite_existing, ec);
  if (ec) throw core::InputError(dst, 0, flag, src, "cannot copy into the report: " + ec.message());
}

// The directory of the running binary (Linux: /proc/self/exe), for the installed script.
fs::path binary_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string find_script() {
  if (const char* env = std::getenv("JAMKIT_REPORT_SCRIPT"); env && *env) {
    if (!fs::exists(env))
      throw core::InputError("JAMKIT_REPORT_SCRIPT", 0, "", env, "no such file");
    return env;
  }
  const fs::path installed = binary_dir() / JAMKIT_REPORT_SCRIPT_INSTALLED_REL;
  if (fs::exists(installed)) return fs::weakly_canonical(installed).string();
  if (fs::exists(JAMKIT_REPORT_SCRIPT_SOURCE)) return JAMKIT_REPORT_SCRIPT_SOURCE;
  throw std::runtime_error(fmt::format("report script not found (looked at {} and {})",
                                       installed.string(), JAMKIT_REPORT_SCRIPT_SOURCE));
}

// Runs argv[0] with the given arguments (no shell), returns its exit code (-1 if it could
// not be started or was killed).
int run_program(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// mu of a stored state for eta: the state's attribute, else the run's scene when it parses.
double friction_of(const core::RunReader& run, const core::Packing& p) {
  if (std::isfinite(p.friction)) return p.friction;
  try {
    return core::parse_scene(run.scene_text(), run.path() + " (scene)").contact.friction;
  } catch (const core::InputError&) {
    return core::kNaN;  // a foreign scene text: mobilization stays unknown
  }
}

// A study's output folder (jamkit study, docs/study.md): the comparison figures of its ensemble
// by apps/report/jamkit_study_report.py, found next to jamkit_report.py.
int run_study_report(const ReportOptions& o, const GlobalOptions& g) {
  const fs::path ensemble = fs::path(o.run) / "ensemble.json";
  if (!fs::is_regular_file(ensemble))
    throw core::InputError(o.run, 0, "run", o.run, "a folder, but not a study's output (no ensemble.json: jamkit study)");
  if (!o.analysis.empty() || !o.hist.empty() || !o.csv.empty() || !o.compare.empty() || !o.labels.empty() ||
      !o.states.empty() || o.state >= 0 || o.vtk || o.rigidity || o.clusters)
    throw core::InputError("", 0, "report", o.run,
                           "a study's report takes only -o, --formats and --no-figures (the runs' own reports: "
                           "jamkit report DIR/<scene>/seed-<k>.h5)");
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (ec || !fs::is_directory(o.output))
    throw core::InputError(o.output, 0, "-o", o.output, "cannot create the report directory");
  if (o.no_figures) return 0;
  const char* py_env = std::getenv("JAMKIT_PYTHON");
  const std::string script = (fs::path(find_script()).parent_path() / "jamkit_study_report.py").string();
  std::vector<std::string> args{py_env && *py_env ? py_env : JAMKIT_PYTHON, script, "--ensemble", ensemble.string(),
                                "-o", o.output, "--formats", o.formats};
  if (g.quiet) args.emplace_back("--quiet");
  std::fflush(stdout);
  const int rc = run_program(args);
  if (rc == 0) return 0;
  if (rc == 2) return static_cast<int>(apps::ExitCode::bad_input);
  fmt::print(stderr, "jamkit report: the study plotting script failed (exit code {}): {}\n", rc, script);
  return static_cast<int>(apps::ExitCode::internal_error);
}

int run_report(const ReportOptions& o, const GlobalOptions& g) {
  if (fs::is_directory(o.run)) return run_study_report(o, g);
  core::RunReader run(o.run);
  if (run.n_states() == 0) throw core::InputError(o.run, 0, "states", "0", "the run holds no state: nothing to report");
  if (!o.no_figures) check_formats(o.formats);
  check_report_outputs(o);
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (ec || !fs::is_directory(o.output))
    throw core::InputError(o.output, 0, "-o", o.output, "cannot create the report directory");
  const fs::path dir(o.output);
  const AnalysisFiles files{(dir / "analysis.json").string(), (dir / "analysis.csv").string(),
                            (dir / "analysis.h5").string()};

  std::string hist = files.hist;
  if (!o.analysis.empty() && o.clusters)
    throw core::InputError("", 0, "--clusters", o.analysis,
                           "not with --analysis (the analysis is made already: give --clusters to jamkit analyze)");
  if (!o.analysis.empty() && o.rigidity)
    throw core::InputError("", 0, "--rigidity", o.analysis,
                           "not with --analysis (the analysis is made already: give --rigidity to jamkit analyze)");
  if (!o.analysis.empty()) {
    copy_into(o.analysis, files.json, "--analysis");
    if (!o.csv.empty()) copy_into(o.csv, files.csv, "--csv");
    if (!o.hist.empty()) {
      copy_into(o.hist, files.hist, "--hist");
    } else if (core::has_group(o.run, "/analysis")) {
      hist = o.run;  // written there by jamkit analyze --hist RUN.h5, or by an older analyze by default
    } else {
      throw core::InputError(o.run, 0, "--hist", "",
                             "not given, and the run file holds no histograms (/analysis): give the file of "
                             "jamkit analyze --hist FILE, or leave out --analysis to analyse in-process");
    }
  } else if (!o.hist.empty() || !o.csv.empty()) {
    throw core::InputError("", 0, "--hist/--csv", "", "given without --analysis");
  }

  if (o.vtk) {
    apps::VtkSeriesWriter vtk((dir / "vtk").string(), {});
    apps::Progress bar("vtk", run.n_states(), g.verbosity());
    for (std::size_t k = 0; k < run.n_states(); ++k) {
      auto s = run.read_state(k);
      s.packing.friction = friction_of(run, s.packing);
      if (o.clusters) {  // the labels of jamkit rigidity --clusters (default network options)
        const network::ForceNetwork net = network::build_force_network(s.packing, network::NetworkOptions{});
        const network::ClusterReport c = network::rigid_clusters(net, {});
        apps::VtkClusterLabels lab{c.particle_cluster, c.contact_cluster, -1};
        for (std::size_t id = 0; id < c.cluster_size.size(); ++id)
          if (c.cluster_size[id] == c.largest_size) {
            lab.largest = static_cast<std::int64_t>(id);  // the lowest id of the largest size
            break;
          }
        vtk.add(k, s.packing, s.info.mean_overlap, &lab);
      } else {
        vtk.add(k, s.packing, s.info.mean_overlap);
      }
      bar.update(k + 1);
    }
    const apps::VtkReport rep = vtk.finish();
    bar.finish();
    if (!g.quiet)
      fmt::print("report: {} ({} states, time = {}, {:.1f} MB, {:.2f} s)\n", rep.pvd, rep.n_states,
                 rep.time_is_mean_overlap ? "<xi_n>" : "state index", static_cast<double>(rep.bytes_written) / 1e6,
                 rep.seconds);
  }

  if (o.analysis.empty()) run_analysis_for_report(run, files, o.rigidity, o.fit_weights, g, o.clusters);
  if (o.no_figures) return 0;

  const char* py_env = std::getenv("JAMKIT_PYTHON");
  std::vector<std::string> args{py_env && *py_env ? py_env : JAMKIT_PYTHON, find_script(),
                                "--analysis", files.json, "--hist", hist, "--run", o.run,
                                "-o", o.output, "--formats", o.formats};
  if (!o.compare.empty()) {
    args.emplace_back("--compare");
    args.insert(args.end(), o.compare.begin(), o.compare.end());
  }
  if (!o.labels.empty()) {
    args.emplace_back("--labels");
    args.insert(args.end(), o.labels.begin(), o.labels.end());
  }
  if (!o.states.empty()) {
    args.emplace_back("--states");
    for (int k : o.states) args.push_back(std::to_string(k));
  }
  if (o.state >= 0) args.insert(args.end(), {"--state", std::to_string(o.state)});
  if (g.quiet) args.emplace_back("--quiet");
  if (g.verbose) fmt::print("report: {}\n", fmt::join(args, " "));
  std::fflush(stdout);  // our lines first, then the script's
  const int rc = run_program(args);
  if (rc == 0) return 0;
  if (rc == 2) return static_cast<int>(apps::ExitCode::bad_input);  // the script said why
  fmt::print(stderr, "jamkit report: the plotting script failed (exit code {}): {}\n", rc, args[1]);
  return static_cast<int>(apps::ExitCode::internal_error);
}

}  // namespace

Runner add_report(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("report", "Figures and a summary of a run (and ParaView files with --vtk)");
  auto o = std::make_shared<ReportOptions>();
  cmd->add_option("run", o->run, "Run file (HDF5), or a study's output folder (jamkit study)")->required();
  cmd->add_option("-o,--output", o->output, "Report directory")->required();
  cmd->add_option("--analysis", o->analysis, "Precomputed analysis JSON (jamkit analyze --all --json)");
  cmd->add_option("--hist", o->hist, "Its histogram file (jamkit analyze --hist; default: the run file's /analysis)");
  cmd->add_option("--csv", o->csv, "Its CSV table, copied next to the report");
  add_fit_weights_option(*cmd, o->fit_weights);
  cmd->add_option("--compare", o->compare, "Analysis JSON of other runs, overlaid in the fit-parameter figure");
  cmd->add_option("--labels", o->labels, "Labels of this run and of each --compare run");
  cmd->add_option("--states", o->states, "States whose distributions are drawn (default: up to 4, spread)")
      ->check(integer_in(0, kMaxIndex));
  cmd->add_option("--state", o->state, "State of the single-state panels (default: the last jammed)")
      ->check(integer_in(0, kMaxIndex));
  cmd->add_option("--formats", o->formats, "Figure formats besides PNG (comma-separated)");
  cmd->add_flag("--vtk", o->vtk, "Write DIR/vtk/ (VTK XML per state and states.pvd) for ParaView");
  cmd->add_flag("--no-figures", o->no_figures, "Only the analysis files and VTK, no figures");
  cmd->add_flag("--rigidity", o->rigidity,
                "Analyse the equilibrium matrix of every state too (rank, indeterminacy; Fig. 7)");
  cmd->add_flag("--clusters", o->clusters,
                "Find the rigid clusters of every state too (pebble game; Fig. 8, docs/rigidity.md)");
  return [o, &g] { return run_report(*o, g); };
}

}  // namespace jamkit::apps
