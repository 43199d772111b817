// `jamkit analyze` end to end: exit codes, JSON keys, null for undefined values, CSV, the
// histogram groups, and the LAMMPS fixture against an independent numpy computation.
#include <catch2/catch.hpp>

#include <cmath>
#include <nlohmann/json.hpp>

#include "analysis_output.hpp"
#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"
#include "network/packings.hpp"

using namespace jamkit;
using nlohmann::json;

namespace {

const std::string kAtoms = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/atoms.dump";
const std::string kContacts = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/contacts.dump";

// docs/analysis-output.md: every state object has these keys.
const char* const kContractKeys[] = {
    "source", "state", "n_particles", "n_rattlers", "n_contacts", "z", "n_mobilized", "z_iso",
    "delta_z", "mean_overlap", "packing_fraction", "friction", "mean_fn", "mean_ft", "fn_sigma",
    "fn_skewness", "fn_excess_kurtosis", "ft_sigma", "ft_skewness", "ft_excess_kurtosis",
    "rf_weak", "rf_strong", "pearson_weak", "pearson_strong", "triangles", "n_weak", "n_strong",
    "z_weak", "z_strong", "rattler_rule", "mobilized_threshold"};

json read_json(const std::string& path) { return json::parse(test::read_text(path)); }

// A run file with three states: disordered frictional, all forces equal, and no contacts.
std::string write_run(const test::TempDir& dir, const std::string& scene = "[contact]\nfriction = 0.5\n") {
  const std::string path = dir.file("run.h5");
  auto w = core::RunWriter::create(path, scene, core::Provenance::current(1));
  core::StateInfo info;
  info.mean_overlap = 1e-3, info.packing_fraction = 0.8, info.max_residual = 1e-9, info.tol = 1e-8;
  auto p = test::disordered_packing(8, 8, 0.5, 5);
  p.friction = core::kNaN;  // mu from the scene text
  w.append_state(p, info);
  auto q = test::triangular_lattice(4, 4);
  w.append_state(q, info);
  q.contacts.clear();
  w.append_state(q, info);
  return path;
}

}  // namespace

TEST_CASE("analyze a run file: one state and all states", "[cli]") {
  test::TempDir dir;
  const std::string run = write_run(dir);
  const std::string untouched = test::read_text(run);
  auto r = test::run_jamkit("analyze " + run + " --state 0 --json " + dir.file("s0.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_text(run) == untouched);  // a reader never writes into its input by default
  r = test::run_jamkit("analyze " + run + " --state 0 --json " + dir.file("s0.json") + " --hist " + run);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("z = "));
  const json s0 = read_json(dir.file("s0.json"));
  for (const char* k : kContractKeys) {
    INFO(k);
    CHECK(s0.contains(k));
  }
  CHECK(s0["state"] == 0);
  CHECK(s0["friction"] == 0.5);  // from the scene text
  CHECK(s0["state_mean_overlap"] == 1e-3);  // the run's record
  CHECK(s0["tol"] == 1e-8);
  CHECK(s0["z"].is_number());
  CHECK(s0["n_mobilized"].is_number_integer());
  // The fits of docs/analysis-output.md are part of every state's object.
  for (const char* k : {"fit_fn", "fit_fn_exp", "fit_fn_gauss", "fit_ft"}) {
    INFO(k);
    CHECK(s0.contains(k));
  }
  for (const char* k : {"nu", "b", "w", "delta", "N", "errors", "chi2_red", "norm_error", "mean_error"})
    CHECK(s0["fit_fn"].contains(k));
  CHECK(s0["fit_fn_exp"]["delta"] == 1.0);
  CHECK(s0["fit_fn_gauss"]["delta"] == 2.0);
  // Histograms went into the run file, as --hist asked.
  const auto h = core::read_named_arrays(run, "/analysis/states/0/hist_fn_lin");
  CHECK(h.columns.at("counts").size() == 50);
  CHECK(h.columns.at("edges").size() == 51);
  CHECK(h.attributes.at("n_samples") == s0["n_force_contacts"].get<double>());
  const auto sc = core::read_named_arrays(run, "/analysis/states/0/scatter");
  CHECK(sc.columns.at("eta").size() == sc.columns.at("fn_normalized").size());

  r = test::run_jamkit("analyze " + run + " --all --json " + dir.file("all.json") + " --csv " +
                       dir.file("all.csv") + " --hist " + dir.file("hist.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const json all = read_json(dir.file("all.json"));
  REQUIRE(all["states"].size() == 3);
  CHECK(all["source"] == run);
  // State 1: all forces equal: sigma 0, shape moments undefined (null, not NaN).
  const json& s1 = all["states"][1];
  CHECK(s1["fn_sigma"] == 0.0);
  CHECK(s1["fn_skewness"].is_null());
  CHECK(s1["fn_excess_kurtosis"].is_null());
  CHECK(s1["z"] == Approx(6.0));
  CHECK(s1["triangles"] == 32);
  // State 2: no contacts.
  const json& s2 = all["states"][2];
  CHECK(s2["n_contacts"] == 0);
  CHECK(s2["z"].is_null());
  CHECK(s2["mean_fn"].is_null());
  CHECK(s2["fit_ft"].is_null());  // nothing to fit without contacts
  CHECK(s1["fit_fn"]["delta"].is_null());  // identical forces: no distribution to fit
  CHECK(test::read_text(dir.file("all.json")).find("NaN") == std::string::npos);
  // CSV: a header with the contract's columns and one row per state, NaN for undefined.
  const std::string csv = test::read_text(dir.file("all.csv"));
  const std::string header = csv.substr(0, csv.find('\n'));
  for (const char* k : kContractKeys) CHECK_THAT(header, Catch::Contains(k));
  CHECK_THAT(header, Catch::Contains("fit_fn.delta"));
  CHECK_THAT(header, Catch::Contains("fit_ft.b"));
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 4);
  CHECK_THAT(csv, Catch::Contains(",NaN,"));
  CHECK(core::read_named_arrays(dir.file("hist.h5"), "/analysis/states/1/hist_fn_lin").columns.count("density"));
}

TEST_CASE("analyze: mu zero and mu override", "[cli]") {
  test::TempDir dir;
  const std::string run = write_run(dir);
  const auto r = test::run_jamkit("analyze " + run + " --state 0 --mu 0 --no-hist --json " + dir.file("m0.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const json j = read_json(dir.file("m0.json"));
  CHECK(j["friction"] == 0.0);
  CHECK(j["z_iso"] == 4.0);
  for (const char* k : {"n_mobilized", "rf_weak", "rf_strong", "pearson_weak", "pearson_strong"}) {
    INFO(k);
    CHECK(j[k].is_null());
  }
  CHECK(j["rattler_min_contacts"] == 3);
  // Analysing a state again replaces its histogram groups: none of eta is left from mu = 0.5.
  REQUIRE(test::run_jamkit("-q analyze " + run + " --state 0 --hist " + run).exit_code == 0);
  CHECK_NOTHROW(core::read_named_arrays(run, "/analysis/states/0/hist_eta_lin"));
  REQUIRE(test::run_jamkit("-q analyze " + run + " --state 0 --mu 0 --hist " + run).exit_code == 0);
  CHECK_THROWS_AS(core::read_named_arrays(run, "/analysis/states/0/hist_eta_lin"), core::InputError);
  CHECK_NOTHROW(core::read_named_arrays(run, "/analysis/states/0/hist_fn_lin"));
}

TEST_CASE("analyze: bad input exits with code 2 and says why", "[cli]") {
  test::TempDir dir;
  auto r = test::run_jamkit("analyze");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("run file"));
  const std::string run = write_run(dir);
  r = test::run_jamkit("analyze " + run + " --state 7");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("0..2"));
  r = test::run_jamkit("analyze " + run + " --mu -1");
  CHECK(r.exit_code == 2);
  test::write_text(dir.file("notes.txt"), "not hdf5\n");
  r = test::run_jamkit("analyze " + run + " --hist " + dir.file("notes.txt"));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("not an HDF5 file"));
  r = test::run_jamkit("analyze " + run + " --hist /no/such/dir/h.h5");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("/no/such/dir does not exist"));
  r = test::run_jamkit("analyze " + run + " --mu nan");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--mu = nan"));
  r = test::run_jamkit("analyze --lammps-atoms " + kAtoms + " --lammps-contacts " + kContacts);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--mu"));
  r = test::run_jamkit("analyze --lammps-atoms " + kAtoms + " --lammps-contacts " + kContacts +
                       " --mu 0.5 --contact-columns id1,id2,fn");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("9 columns"));
  r = test::run_jamkit("analyze --lammps-atoms " + kAtoms + " --lammps-contacts " + kAtoms + " --mu 0.5");
  CHECK(r.exit_code == 2);
  // NaN in a run file: the error names the field and index.
  const std::string bad = dir.file("nan.h5");
  REQUIRE(test::run_command(std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR +
                            "/tests/python/write_minimal_run.py " + bad + " nan_x").exit_code == 0);
  r = test::run_jamkit("analyze " + bad);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("x[0]") && Catch::Contains("nan"));
  // A run file without friction attribute or scene text.
  const std::string noscene = dir.file("noscene.h5");
  {
    auto w = core::RunWriter::create(noscene, "", core::Provenance::current(1));
    core::StateInfo info;
    info.mean_overlap = 1e-3, info.packing_fraction = 0.8, info.max_residual = 1e-9, info.tol = 1e-8;
    w.append_state(test::square_lattice(3), info);
  }
  r = test::run_jamkit("analyze " + noscene);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--mu"));
  CHECK(test::run_jamkit("analyze " + noscene + " --mu 0.3 --no-hist").exit_code == 0);
}

TEST_CASE("analyze the LAMMPS fixture: jamkit against an independent numpy computation", "[cli]") {
  test::TempDir dir;
  const std::string out = dir.file("lammps.json"), ref = dir.file("ref.json");
  const auto r = test::run_jamkit("analyze --lammps-atoms " + kAtoms + " --lammps-contacts " + kContacts +
                                  " --mu 0.5 --json " + out + " --hist " + dir.file("h.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto p = test::run_command(std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR +
                                   "/tests/python/lammps_reference.py " + kAtoms + " " + kContacts +
                                   " 0.5 > " + ref);
  INFO(p.output);
  REQUIRE(p.exit_code == 0);
  const json a = read_json(out), b = read_json(ref);
  CHECK(a["state"].is_null());
  for (const char* k : kContractKeys) {
    INFO(k);
    REQUIRE(a.contains(k));
  }
  const auto same = [](const json& got, const json& want) {
    if (want.is_number_integer()) CHECK(got == want);
    else CHECK(got.get<double>() == Approx(want.get<double>()).epsilon(1e-9));
  };
  for (auto it = b.begin(); it != b.end(); ++it) {
    INFO(it.key());
    if (!it->is_object()) {
      same(a[it.key()], *it);
      continue;
    }
    for (auto sub = it->begin(); sub != it->end(); ++sub) {  // stress.xx, fabric.xy, ...
      INFO(sub.key());
      REQUIRE(a[it.key()].contains(sub.key()));
      // Off-diagonal terms are sums of both signs: compared relative to the pressure.
      CHECK(a[it.key()][sub.key()].get<double>() ==
            Approx(sub->get<double>()).margin(1e-9 * std::abs(b["pressure"].get<double>()) + 1e-12));
    }
  }
  CHECK(a["pressure"].get<double>() > 0.0);
  // The fixture is a real jammed state: frictional, some rattlers, a few mobilized contacts.
  CHECK(a["n_rattlers"].get<int>() > 0);
  CHECK(a["n_mobilized"].get<int>() > 0);
  CHECK(core::read_named_arrays(dir.file("h.h5"), "/analysis/lammps/hist_eta_weak").columns.count("density"));
}

TEST_CASE("state_json turns undefined values into null and csv_table into NaN", "[unit]") {
  network::AnalysisReport r;  // all sentinels
  r.rattler_rule = "rule, with a comma";
  const auto j = apps::state_json(r, "x.h5", -1);
  for (const char* k : kContractKeys) {
    INFO(k);
    REQUIRE(j.contains(k));
    if (std::string(k) != "source" && std::string(k) != "rattler_rule") CHECK(j[k].is_null());
  }
  const std::string csv = apps::csv_table({j});
  CHECK_THAT(csv, Catch::Contains("\"rule, with a comma\""));
  CHECK_THAT(csv, Catch::Contains("seconds.total"));
  CHECK(csv.find("null") == std::string::npos);
  const auto groups = apps::histogram_groups(r, apps::histogram_base(4));
  CHECK(groups.size() == 1);  // only the base group: no histogram is defined
  CHECK(groups.count("/analysis/states/4"));
}
