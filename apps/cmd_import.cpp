// jamkit import lammps DIR -o RUN.h5
// Reads a directory written by `jamkit export lammps` after LAMMPS ran in it (docs/lammps.md,
// "Running a jamkit scene on LAMMPS") and stores every completed state as a jamkit run file
// (docs/run-file.md): the scene text (DIR/scene.toml), jamkit's provenance, and the LAMMPS
// side in the group /provenance/lammps (version and ranks from log.lammps, the input script,
// why the run ended). Each state's packing comes from its dumps through core::read_lammps_dumps;
// its residuals are jamkit's own recomputation from the dumped contacts; steps and
// relaxations from states.txt; its wall time is the sum of LAMMPS's "Loop time" lines since
// the previous state (log.lammps).
//
// A state is complete when states.txt records it (LAMMPS writes that line after closing both
// dumps). Dumps without that record (the job stopped while writing them) are reported and
// skipped; a recorded state whose dumps fail to read (truncated, edited) is bad input: exit 2
// naming file, line and field. The run file is written under a temporary name and renamed
// into place at the end: on any failure nothing is written.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "exit_code.hpp"
#include "commands.hpp"
#include "output_path.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/core/net_loads.hpp"

namespace jamkit::apps {

namespace fs = std::filesystem;

namespace {

struct LogFacts {
  std::string version;                    // "29 Sep 2021 - Update 2"
  long ranks = -1;                        // from "Loop time of T on P procs"
  long omp_threads = -1;                  // "using N OpenMP thread(s) per MPI task"
  std::map<long, double> state_wall;      // stored state -> seconds of the runs since the previous one
  std::string end;                        // "jamkit-end REASON" when LAMMPS finished the protocol
  bool finished = false;                  // "Total wall time" present
};

LogFacts read_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path, 0, "log.lammps", "", "cannot be read");
  LogFacts f;
  std::string line;
  long ln = 0;
  double acc = 0.0;
  while (std::getline(in, line)) {
    ++ln;
    if (f.version.empty() && line.rfind("LAMMPS (", 0) == 0) {
      const auto close = line.find(')');
      f.version = line.substr(8, close == std::string::npos ? std::string::npos : close - 8);
    } else if (line.rfind("Loop time of ", 0) == 0) {
      double t = 0.0;
      long p = 0;
      if (std::sscanf(line.c_str(), "Loop time of %lf on %ld procs", &t, &p) == 2) {
        acc += t;
        f.ranks = p;
      }
    } else if (line.rfind("jamkit-state ", 0) == 0) {
      long k = -1;
      if (std::sscanf(line.c_str(), "jamkit-state %ld", &k) == 1) f.state_wall[k] = acc;
      acc = 0.0;
    } else if (line.rfind("jamkit-end ", 0) == 0) {
      f.end = line.substr(11);
    } else if (line.rfind("Total wall time", 0) == 0) {
      f.finished = true;
    } else if (f.omp_threads < 0 && line.find("OpenMP thread(s) per MPI task") != std::string::npos) {
      std::sscanf(line.c_str(), " using %ld OpenMP", &f.omp_threads);
    }
    if (ln == 1 && f.version.empty())
      throw core::InputError(path, 1, "LAMMPS version", line,
                             "not a LAMMPS log: its first line names the version, `LAMMPS (29 Sep 2021)`");
  }
  if (ln == 0) throw core::InputError(path, 0, "LAMMPS version", "", "empty: not a LAMMPS log");
  return f;
}

struct Record {
  long line = 0;
  long state = -1, grid = -1;
  std::map<std::string, std::string> kv;
};

std::vector<Record> read_records(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw core::InputError(path, 0, "states.txt", "", "missing: LAMMPS stored no state yet (or ran elsewhere)");
  std::vector<Record> out;
  std::string line;
  long ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    Record r;
    r.line = ln;
    std::string key, value;
    while (ss >> key) {
      if (!(ss >> value)) throw core::InputError(path, ln, key, "", "a key without a value: the line is cut");
      r.kv[key] = value;
    }
    for (const char* need : {"state", "grid", "xi", "steps", "total_steps", "relaxations", "termination", "res"})
      if (!r.kv.count(need)) throw core::InputError(path, ln, need, "", "missing from the state's record");
    try {
      r.state = std::stol(r.kv["state"]);
      r.grid = std::stol(r.kv["grid"]);
    } catch (const std::exception&) {
      throw core::InputError(path, ln, "state", r.kv["state"], "not an integer");
    }
    if (r.state != static_cast<long>(out.size()))
      throw core::InputError(path, ln, "state", r.kv["state"],
                             fmt::format("expected {} (states are recorded in order)", out.size()));
    out.push_back(std::move(r));
  }
  return out;
}

double number(const Record& r, const char* key, const std::string& path) {
  const auto it = r.kv.find(key);
  if (it == r.kv.end()) return core::kNaN;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size()) return v;
  } catch (const std::exception&) {
  }
  throw core::InputError(path, r.line, key, it->second, "not a number");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

Runner add_import(CLI::App& app, const GlobalOptions& g) {
  auto* cmd = app.add_subcommand("import", "Store another engine's run (lammps: a directory of jamkit export) as a run file");
  struct Opts {
    std::string engine, dir, output;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("engine", o->engine, "Source engine: lammps")->required()->check(CLI::IsMember({"lammps"}));
  cmd->add_option("dir", o->dir, "Directory written by jamkit export lammps, after LAMMPS ran in it")->required();
  cmd->add_option("-o,--output", o->output, "Run file to write (HDF5)")->required();
  cmd->add_flag("--force", o->force, "Replace an existing run file at -o");
  return [o, &g] {
    const fs::path dir(o->dir);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw core::InputError(o->dir, 0, "dir", o->dir, "not a directory");
    const std::string log_path = (dir / "log.lammps").string();
    if (!fs::is_regular_file(log_path, ec))
      throw core::InputError(log_path, 0, "log.lammps", "", "missing: LAMMPS has not run in this directory (see its README)");
    const std::string scene_path = (dir / "scene.toml").string();
    if (!fs::is_regular_file(scene_path, ec))
      throw core::InputError(scene_path, 0, "scene.toml", "", "missing: not a directory written by jamkit export lammps");
    const core::Scene scene = core::load_scene(scene_path);
    std::vector<NamedInput> inputs{{scene_path, "the scene"}, {log_path, "the LAMMPS log"}};
    check_output(o->output, "-o", inputs, Existing::needs_force, o->force);

    const LogFacts log = read_log(log_path);
    const std::string records_path = (dir / "states.txt").string();
    const std::vector<Record> records = read_records(records_path);
    if (records.empty())
      throw core::InputError(records_path, 0, "states.txt", "", "records no complete state: nothing to import");

    // Dumps beyond the last record: a state LAMMPS was writing when it stopped.
    std::vector<std::string> skipped;
    for (long k = static_cast<long>(records.size());; ++k) {
      const fs::path a = dir / fmt::format("state-{}.atoms", k), c = dir / fmt::format("state-{}.contacts", k);
      if (!fs::exists(a, ec) && !fs::exists(c, ec)) break;
      skipped.push_back(fmt::format("state-{}: incomplete (dumps without a record in states.txt: the LAMMPS job "
                                    "stopped while writing them), skipped",
                                    k));
    }

    const fs::path out(o->output);
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    const std::string tmp = (parent / fmt::format(".{}.import-{}-{:08x}", out.filename().string(), ::getpid(),
                                                  std::random_device{}()))
                                .string();
    auto cleanup = [&] {
      std::error_code e2;
      fs::remove(tmp, e2);
      fs::remove(tmp + ".lock", e2);
    };
    struct Row {
      long k, grid;
      double xi, phi, res, tres, wall;
      std::size_t nc;
      std::string term;
    };
    std::vector<Row> rows;
    try {
      core::RunWriter w = core::RunWriter::create(tmp, scene.text, core::Provenance::current(scene.system.seed),
                                                  core::IfExists::refuse);
      double total_wall = 0.0;
      const double kt = scene.contact.kn * scene.contact.kt_over_kn;
      for (const Record& r : records) {
        const std::string ap = (dir / fmt::format("state-{}.atoms", r.state)).string();
        const std::string cp = (dir / fmt::format("state-{}.contacts", r.state)).string();
        for (const std::string& p : {ap, cp})
          if (!fs::is_regular_file(p, ec))
            throw core::InputError(p, 0, "dump", "", fmt::format("missing, but {}:{} records the state", records_path, r.line));
        core::LammpsImport m = core::read_lammps_dumps(ap, cp, {});
        core::Packing& p = m.packing;
        p.friction = scene.contact.friction;
        p.canonicalize_contacts();
        // Springs as the engine stores them (docs/engine.md, Contact laws): s_t = -ft / (kt s).
        for (auto& c : p.contacts) {
          double s = 1.0;
          if (scene.contact.law == core::ContactLaw::hertz) {
            const double ri = p.radius[static_cast<std::size_t>(c.i)], rj = p.radius[static_cast<std::size_t>(c.j)];
            s = std::sqrt(std::max(c.overlap, 0.0) * ri * rj / (ri + rj));
          }
          c.spring = scene.frictional() && kt * s > 0.0 ? -c.ft / (kt * s) : 0.0;
        }
        core::StateInfo in;
        in.mean_overlap = p.mean_overlap();
        in.packing_fraction = p.packing_fraction();
        in.mean_fn = p.mean_normal_force();
        const core::NetLoads loads = core::net_contact_loads(p);
        double fmax = 0.0, tmax = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          fmax = std::max(fmax, std::hypot(loads.force[i].x, loads.force[i].y));
          tmax = std::max(tmax, std::abs(loads.torque[i]) / p.radius[i]);
        }
        in.max_residual = in.mean_fn > 0.0 ? fmax / in.mean_fn : core::kNaN;
        in.max_torque_residual = in.mean_fn > 0.0 ? tmax / in.mean_fn : core::kNaN;
        in.tol = scene.protocol.tol;
        in.steps = static_cast<std::int64_t>(number(r, "steps", records_path));
        in.total_steps = static_cast<std::int64_t>(number(r, "total_steps", records_path));
        const auto wi = log.state_wall.find(r.state);
        in.wall_s = wi != log.state_wall.end() ? wi->second : core::kNaN;
        if (std::isfinite(in.wall_s)) total_wall += in.wall_s;
        in.total_wall_s = total_wall;
        in.termination = r.kv.at("termination");
        in.extra["grid_index"] = static_cast<double>(r.grid);
        in.extra["relaxations"] = number(r, "relaxations", records_path);
        in.extra["lammps_max_residual"] = number(r, "res", records_path);
        in.extra["lammps_max_torque_residual"] = number(r, "tres", records_path);
        in.extra["lammps_timestep"] = static_cast<double>(m.timestep);
        if (log.ranks > 0) in.extra["lammps_ranks"] = static_cast<double>(log.ranks);
        w.append_state(p, in);
        rows.push_back({r.state, r.grid, in.mean_overlap, in.packing_fraction, in.max_residual,
                        in.max_torque_residual, in.wall_s, p.contacts.size(), in.termination});
      }
      core::NamedArrays prov;
      prov.text_attributes["engine"] = "LAMMPS";
      prov.text_attributes["lammps_version"] = log.version;
      prov.text_attributes["input_script"] = read_text(dir / "in.jamkit");
      prov.text_attributes["end"] = log.end.empty() ? std::string("(not finished)") : log.end;
      prov.text_attributes["source_directory"] = fs::absolute(dir, ec).string();
      prov.attributes["ranks"] = static_cast<double>(log.ranks);
      prov.attributes["omp_threads_per_rank"] = static_cast<double>(log.omp_threads);
      prov.attributes["states_skipped"] = static_cast<double>(skipped.size());
      core::write_named_arrays(tmp, "provenance_lammps", prov);
    } catch (...) {
      cleanup();
      throw;
    }
    if (::rename(tmp.c_str(), o->output.c_str()) != 0) {
      const int e = errno;
      cleanup();
      throw core::InputError(o->output, 0, "-o", o->output, fmt::format("cannot be written: {}", std::strerror(e)));
    }
    for (const std::string& s : skipped) fmt::print(stderr, "import: {}\n", s);
    if (g.verbose) {
      fmt::print("{:>5} {:>5} {:>11} {:>9} {:>7} {:>10} {:>10} {:>8} {}\n", "state", "grid", "<xi_n>", "phi", "Nc",
                 "res_F", "res_tau", "wall_s", "termination");
      for (const Row& w : rows)
        fmt::print("{:>5} {:>5} {:>11.4e} {:>9.6f} {:>7} {:>10.2e} {:>10.2e} {:>8.2f} {}\n", w.k, w.grid, w.xi, w.phi,
                   w.nc, w.res, w.tres, w.wall, w.term);
    }
    double worst = 0.0;
    for (const Row& w : rows) worst = std::max({worst, w.res, w.tres});
    fmt::print("import: {} states from LAMMPS {} on {} ranks ({}), max residual {:.2e} (tol {:.0e}) -> {}\n", rows.size(),
               log.version, log.ranks, log.end.empty() ? "not finished" : log.end, worst, scene.protocol.tol,
               o->output);
    // As generate (README, Exit codes): 3 when a stored state hit max_relax_steps or the run
    // ended by a guard; the run file is written either way.
    const std::size_t at_cap =
        static_cast<std::size_t>(std::count_if(rows.begin(), rows.end(), [](const Row& w) { return w.term != "converged"; }));
    if (at_cap > 0) {
      fmt::print(stderr, "jamkit import: {} stored states hit protocol.max_relax_steps = {} before reaching tol\n", at_cap,
                 scene.protocol.max_relax_steps);
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    if (!log.end.empty() && log.end != "target_reached") {
      fmt::print(stderr, "jamkit import: LAMMPS stopped the protocol with \"{}\" (docs/engine.md, Limits) before the target\n",
                 log.end);
      return static_cast<int>(apps::ExitCode::not_converged);
    }
    return 0;
  };
}

}  // namespace jamkit::apps
