// jamkit study end to end on the CI study (data/studies/ci.toml: 2 scenes x 2 seeds, N = 200):
// every run's files, the ensemble and its jamming scaling, skipping finished runs, resuming after an interruption
// between runs and within a run, and bad studies refused before any run starts.
#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "study_ensemble.hpp"

using namespace jamkit;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kCi = std::string(JAMKIT_SOURCE_DIR) + "/data/studies/ci.toml";

json read_json(const fs::path& p) { return json::parse(test::read_text(p.string())); }

// What must not depend on how the study was run: per scene the matched states and the
// distributions (timings of the runs are in "runs" and not compared).
void require_same_ensemble(const fs::path& a, const fs::path& b) {
  const json ea = read_json(a / "ensemble.json"), eb = read_json(b / "ensemble.json");
  REQUIRE(ea["scenes"].size() == eb["scenes"].size());
  for (std::size_t s = 0; s < ea["scenes"].size(); ++s) {
    CHECK(ea["scenes"][s]["states"] == eb["scenes"][s]["states"]);
    CHECK(ea["scenes"][s]["fn_distributions"] == eb["scenes"][s]["fn_distributions"]);
  }
}

// The CI study, run once per test process (Catch2 runs a test case again for every section) and
// shared, read-only, by the cases below; they copy it before changing anything.
struct CiStudy {
  test::TempDir dir;
  fs::path out = dir.path() / "ci";
  test::CommandResult result = test::run_jamkit("study " + kCi + " -o " + out.string());
};
const CiStudy& ci_study() {
  static const CiStudy s;
  return s;
}

}  // namespace

TEST_CASE("jamkit study runs the CI study end to end, then skips finished runs", "[cli]") {
  const CiStudy& ci = ci_study();
  test::TempDir dir;
  const fs::path out = dir.path() / "ci";
  fs::copy(ci.out, out, fs::copy_options::recursive);
  auto r = ci.result;
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* scene : {"linear", "hertz"})
    for (int seed : {1, 2}) {
      const fs::path d = out / scene;
      const std::string stem = "seed-" + std::to_string(seed);
      CHECK(fs::exists(d / (stem + ".toml")));
      CHECK(fs::exists(d / (stem + ".h5")));
      CHECK(fs::exists(d / (stem + ".analysis.json")));
      const json done = read_json(d / (stem + ".done.json"));
      CHECK(done["seed"] == seed);
      CHECK(done["states"].get<int>() >= 3);
      CHECK(done["generate_exit"] == 0);
      CHECK(done["fit_weights"] == "mighell");
      // one summary line per finished run
      CHECK(r.output.find(std::string(scene) + " seed " + std::to_string(seed) + ": ") != std::string::npos);
    }
  CHECK(r.output.find("study: [4/4] hertz seed 2: ") != std::string::npos);

  const json e = read_json(out / "ensemble.json");
  REQUIRE(e["scenes"].size() == 2);
  CHECK(e["fit_weights"] == "mighell");
  for (const auto& sc : e["scenes"]) {
    CHECK(sc["runs"].size() == 2);
    REQUIRE(sc["states"].size() >= 3);
    int both = 0;
    for (const auto& st : sc["states"]) {
      both += st["n_seeds"] == 2;
      const json& z = st["observables"]["z"];
      CHECK(z["n"] == st["n_seeds"]);
      CHECK(z["mean"].get<double>() > 2.0);
      // The matched states sit near their grid point (a quarter spacing for stored states, up
      // to half for a first state accepted off the grid).
      CHECK(st["max_abs_offset"].get<double>() <= 0.5);
    }
    CHECK(both >= 2);
    REQUIRE(sc["fn_distributions"].size() == sc["states"].size());
    CHECK(sc["fn_distributions"][0]["lin"]["averaged"].size() == 50);
  }
  // The ensemble mean of z at a matched state is the mean of the two runs' own analyses.
  const json a1 = read_json(out / "linear" / "seed-1.analysis.json"), a2 = read_json(out / "linear" / "seed-2.analysis.json");
  const json& sc0 = e["scenes"][0];
  const apps::EnsembleGrid grid{sc0["grid"]["first_mean_overlap"], sc0["grid"]["states_per_decade"]};
  auto z_at = [&](const json& a, std::int64_t k) {
    for (const auto& st : a["states"])
      if (std::llround(grid.position(st["state_mean_overlap"].get<double>())) == k) return st["z"].get<double>();
    FAIL("no state at grid point " << k);
    return 0.0;
  };
  int checked = 0;
  for (const auto& st : sc0["states"]) {
    if (st["n_seeds"] != 2) continue;
    const double z1 = z_at(a1, st["grid_index"]), z2 = z_at(a2, st["grid_index"]);
    CHECK(st["observables"]["z"]["mean"].get<double>() == Approx(0.5 * (z1 + z2)));
    CHECK(st["observables"]["z"]["sem"].get<double>() == Approx(0.5 * std::abs(z1 - z2)));
    ++checked;
  }
  CHECK(checked >= 2);
  const std::string csv = test::read_text((out / "ensemble.csv").string());
  CHECK(csv.rfind("scene,grid_index,grid_mean_overlap,n_seeds,", 0) == 0);
  CHECK(csv.find("\nhertz,") != std::string::npos);
  CHECK(csv.find(",clusters.largest_fraction.mean,") != std::string::npos);

  // Jamming scaling over the ensemble: per seed the run's own fit (analyze --all's `scaling`),
  // its mean over seeds, and the fit of the mean p and delta_z against the mean <xi_n>.
  const auto finite = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  for (const auto& sc : e["scenes"]) {
    const std::string name = sc["name"];
    INFO(name);
    const json& s = sc["scaling"];
    REQUIRE(s["seeds"].size() == 2);
    for (const auto& seed : s["seeds"]) {
      const json own = read_json(out / name / ("seed-" + std::to_string(seed["seed"].get<int>()) + ".analysis.json"));
      CHECK(seed["phi_J"] == own["scaling"]["phi_J"]);
      CHECK(finite(seed["phi_J"]));
      CHECK(seed["pressure_vs_overlap"]["exponent"] == own["scaling"]["pressure_vs_overlap"]["exponent"]);
    }
    for (const char* q : {"phi_J", "pressure.exponent", "delta_z.exponent", "pressure_vs_overlap.exponent",
                          "delta_z_vs_overlap.exponent"}) {
      INFO(q);
      CHECK(s["over_seeds"][q]["n"] == 2);
      CHECK(finite(s["over_seeds"][q]["mean"]));
      CHECK(finite(s["over_seeds"][q]["sem"]));
    }
    const json& f = s["ensemble_fit"];
    CHECK(f["points"].size() >= 3);
    for (const char* q : {"pressure_vs_overlap", "delta_z_vs_overlap"}) {
      CHECK(f[q]["fitted"] == true);
      CHECK(finite(f[q]["exponent"]));
      CHECK(finite(f[q]["exponent_error"]));
    }
    // p ~ <xi_n> for linear contacts, <xi_n>^1.5 for Hertz (docs/analysis.md, "Jamming scaling")
    CHECK(f["pressure_vs_overlap"]["exponent"].get<double>() == Approx(name == "hertz" ? 1.5 : 1.0).margin(0.1));
    // The largest rigid cluster (analyze --clusters) at every matched state, over its seeds.
    for (const auto& st : sc["states"]) {
      const json& lf = st["observables"]["clusters.largest_fraction"];
      CHECK(lf["n"] == st["n_seeds"]);
      CHECK(lf["mean"].get<double>() > 0.5);
      CHECK(lf["mean"].get<double>() <= 1.0);
      CHECK(st["observables"]["clusters.floppy_modes"]["n"] == st["n_seeds"]);
      CHECK(st["observables"]["clusters.n_clusters"]["mean"].get<double>() >= 1.0);
    }
  }
  // The per-seed phi_J is the one `jamkit analyze --all` gives on the run file by itself.
  const fs::path own = dir.path() / "own.json";
  r = test::run_jamkit("-q analyze " + (out / "linear" / "seed-2.h5").string() + " --all --no-hist --json " + own.string());
  REQUIRE(r.exit_code == 0);
  CHECK(e["scenes"][0]["scaling"]["seeds"][1]["phi_J"] == read_json(own)["scaling"]["phi_J"]);
  const std::string scsv = test::read_text((out / "ensemble_scaling.csv").string());
  CHECK(scsv.rfind("scene,row,seed,n,phi_J,phi_J_error,", 0) == 0);
  CHECK(scsv.find("\nhertz,ensemble_fit,") != std::string::npos);
  r = ci.result;

  SECTION("jamkit report of the study folder: the comparison figures and study.md") {
    r = test::run_jamkit("report " + out.string() + " -o " + (out / "report").string() + " --formats png");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    for (const char* f : {"study_fig2_fit_parameters.png", "study_fig1b_moments.png", "study_fig3_tangential.png",
                          "study_fig4_mobilization.png", "study_fig5_correlation.png", "study_pooled_vs_averaged.png",
                          "study_scaling.png"})
      CHECK(fs::exists(out / "report" / f));
    const std::string md = test::read_text((out / "report" / "study.md").string());
    CHECK(md.find("| hertz | 2 |") != std::string::npos);
    CHECK(md.find("## Hertz-Mindlin, mu = 0.5 (`hertz`, N = 200)") != std::string::npos);
    const json fd = read_json(out / "report" / "study_figure_data.json");
    CHECK(fd["figures"]["study_fig2_fit_parameters"]["fit_fn.delta"].contains("linear"));
    // pooled against averaged is drawn for states of several seeds (for one they are the same)
    const json& pooled = fd["figures"]["study_pooled_vs_averaged"]["density"];
    REQUIRE(!pooled.empty());
    for (const auto& [grid, d] : pooled.items()) CHECK(d["n_seeds"].get<int>() >= 2);
    // the ensemble scaling: the points fitted and phi_J of both seeds of every scene
    const json& sf = fd["figures"]["study_scaling"];
    CHECK(sf["pressure"]["hertz"]["xi"].size() == e["scenes"][1]["scaling"]["ensemble_fit"]["points"].size());
    CHECK(sf["pressure"]["hertz"]["exponent"] == e["scenes"][1]["scaling"]["ensemble_fit"]["pressure_vs_overlap"]["exponent"]);
    CHECK(sf["phi_J"]["linear"]["phi_J"].size() == 2);
    CHECK(md.find("| mean ± s.e. over seeds |") != std::string::npos);
    // a folder that is not a study's output
    r = test::run_jamkit("report " + dir.path().string() + " -o " + (out / "r2").string());
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("no ensemble.json") != std::string::npos);
  }
  SECTION("rerun: every run is skipped, the ensemble is the same") {
    const std::string before = test::read_text((out / "ensemble.json").string());
    r = test::run_jamkit("study " + kCi + " -o " + out.string());
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("done earlier") != std::string::npos);
    CHECK(r.output.find("generating") == std::string::npos);
    CHECK(test::read_text((out / "ensemble.json").string()) == before);
  }
  SECTION("another study file naming the same scenes (a subset of seeds, elsewhere) reuses the runs; a changed key is refused") {
    std::string text = test::read_text(kCi);
    const std::string scenes = std::string(JAMKIT_SOURCE_DIR) + "/data/scenes/";
    for (std::size_t at; (at = text.find("\"../scenes/")) != std::string::npos;)
      text.replace(at, 11, "\"" + scenes);
    const std::size_t seeds = text.find("seeds = [1, 2]");
    REQUIRE(seeds != std::string::npos);
    text.replace(seeds, 14, "seeds = [1]");
    test::write_text(dir.file("subset.toml"), text);
    const std::string before = test::read_text((out / "linear" / "seed-1.toml").string());
    r = test::run_jamkit("study " + dir.file("subset.toml") + " -o " + out.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("linear seed 1: done earlier") != std::string::npos);
    CHECK(r.output.find("hertz seed 1: done earlier") != std::string::npos);
    CHECK(r.output.find("generating") == std::string::npos);
    CHECK(test::read_text((out / "linear" / "seed-1.toml").string()) == before);  // the earlier file is kept
    // the same scenes with N changed: refused before any run, naming the key and both values
    const std::size_t set = text.find("system.n_particles = 200");
    REQUIRE(set != std::string::npos);
    text.replace(set, 24, "system.n_particles = 210");
    test::write_text(dir.file("changed.toml"), text);
    r = test::run_jamkit("study " + dir.file("changed.toml") + " -o " + out.string());
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("system.n_particles = 200") != std::string::npos);
    CHECK(r.output.find("system.n_particles = 210") != std::string::npos);
    CHECK(r.output.find("different scene") != std::string::npos);
  }
  SECTION("interrupted between runs: the missing run is made again, the same ensemble") {
    const fs::path again = dir.path() / "again";
    fs::copy(out, again, fs::copy_options::recursive);
    for (const char* f : {"seed-2.done.json", "seed-2.analysis.json", "seed-2.h5", "seed-2.log"})
      fs::remove(again / "hertz" / f);
    fs::remove(again / "ensemble.json");
    r = test::run_jamkit("study " + kCi + " -o " + again.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("hertz seed 2: generating") != std::string::npos);
    CHECK(r.output.find("linear seed 1: done earlier") != std::string::npos);
    require_same_ensemble(out, again);
  }
  SECTION("interrupted within a run (SIGINT): exit 130, the rerun resumes, the same ensemble") {
    const fs::path part = dir.path() / "part";
    const std::string cmd = std::string("sh -c '") + JAMKIT_BINARY + " study " + kCi + " -o " + part.string() +
                            " & p=$!; while [ ! -f " + (part / "linear" / "seed-1.done.json").string() +
                            " ]; do sleep 0.01; done; kill -INT $p; wait $p; echo exit=$?'";
    r = test::run_command(cmd);
    INFO(r.output);
    const bool interrupted = r.output.find("exit=130") != std::string::npos;
    if (interrupted) CHECK(r.output.find("interrupted") != std::string::npos);
    else CHECK(r.output.find("exit=0") != std::string::npos);  // finished before the signal
    r = test::run_jamkit("study " + kCi + " -o " + part.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find("linear seed 1: done earlier") != std::string::npos);
    require_same_ensemble(out, part);
  }
}

TEST_CASE("jamkit study: bad studies exit 2 before any run starts", "[cli]") {
  test::TempDir dir;
  const std::string scenes = std::string(JAMKIT_SOURCE_DIR) + "/data/scenes/";
  auto try_study = [&](const std::string& text) {
    test::write_text(dir.file("s.toml"), text);
    auto r = test::run_jamkit("study " + dir.file("s.toml") + " -o " + dir.file("out"));
    CHECK_FALSE(fs::exists(dir.file("out")));  // nothing made
    return r;
  };
  auto r = try_study("[study]\nseeds = [1]\n[[scenes]]\nname = \"a\"\nfile = \"" + scenes + "nope.toml\"\n");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("s.toml:5: scenes[0].file") != std::string::npos);
  r = try_study("[study]\nseeds = [1, 1]\n[[scenes]]\nname = \"a\"\nfile = \"" + scenes + "default.toml\"\n");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("s.toml:2: study.seeds = 1: duplicate seed") != std::string::npos);
  r = try_study("[study]\nseeds = [1]\nthreads = 2\n[[scenes]]\nname = \"a\"\nfile = \"" + scenes + "default.toml\"\n");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("s.toml:3: study.threads = 2: unknown key") != std::string::npos);
  r = test::run_jamkit("study " + kCi + " -o " + dir.file("o2") + " --fit-weights bogus");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--fit-weights") != std::string::npos);
}

TEST_CASE("jamkit study --dry-run lists the runs and writes nothing", "[cli]") {
  test::TempDir dir;
  const auto r = test::run_jamkit("study " + kCi + " -o " + dir.file("o") + " --dry-run");
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("hertz seed 2: N = 200, hertz law") != std::string::npos);
  CHECK_FALSE(fs::exists(dir.file("o")));
}
