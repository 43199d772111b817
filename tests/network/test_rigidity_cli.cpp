// jamkit rigidity / indeterminacy on a run file written with the run store, and on LAMMPS dumps.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "jamkit/core/run_store.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;

namespace {
std::string write_lattice_run(const test::TempDir& dir) {
  const std::string path = dir.file("lattice.h5");
  auto w = core::RunWriter::create(path, "# hand-made lattice\n", core::Provenance::current(1));
  core::StateInfo info;
  info.mean_overlap = 1e-3;
  w.append_state(test::triangular_lattice(6, 6, 1e-3, 0.5), info);
  return path;
}
}  // namespace

TEST_CASE("jamkit rigidity reports the lattice counts", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto r = test::run_jamkit("rigidity " + run + " --state 0 --json " + dir.file("r.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  CHECK(j["frictional"]["rank"] == 106);         // 3N - 2, N = 36
  CHECK(j["frictional"]["indeterminacy"] == 110);  // 2Nc - rank = 3N + 2
  CHECK(j["frictionless"]["indeterminacy"] == 38);
  CHECK(j["n_contacts"] == 108);
}

TEST_CASE("jamkit analyze --rigidity adds the lattice counts to the state's analysis", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto r = test::run_jamkit("analyze " + run + " --all --rigidity --no-hist --json " + dir.file("a.json") +
                                  " --csv " + dir.file("a.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("indet"));
  const auto j = nlohmann::json::parse(test::read_text(dir.file("a.json")));
  const auto& g = j["states"][0]["rigidity"];
  CHECK(g["n_nonrattlers"] == 36);
  CHECK(g["n_contacts"] == 108);
  CHECK(g["equations"] == 108);
  CHECK(g["unknowns"] == 216);
  CHECK(g["rank"] == 106);                       // 3N - 2 (two translations), counted by hand
  CHECK(g["indeterminacy"] == 110);              // 2Nc - rank
  CHECK(g["frictionless_indeterminacy"] == 38);  // Nc - (2N - 2)
  CHECK(g["floppy_modes"] == 0);
  CHECK(g["residual"].get<double>() < 1e-12);
  CHECK_THAT(test::read_text(dir.file("a.csv")), Catch::Contains("rigidity.indeterminacy"));
  // One state without --all prints the rigidity line; without --rigidity there is no key.
  const auto one = test::run_jamkit("analyze " + run + " --state 0 --rigidity --no-hist");
  CHECK_THAT(one.output, Catch::Contains("rigidity: rank 106 of 108 equations, indeterminacy 110"));
  const auto plain = test::run_jamkit("analyze " + run + " --state 0 --no-hist --json " + dir.file("b.json"));
  REQUIRE(plain.exit_code == 0);
  CHECK_FALSE(nlohmann::json::parse(test::read_text(dir.file("b.json"))).contains("rigidity"));
}

TEST_CASE("jamkit indeterminacy brackets the observed forces", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto r = test::run_jamkit("indeterminacy " + run + " --state 0 --contacts 3 --seed 2 --json " + dir.file("i.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(test::read_text(dir.file("i.json")));
  CHECK(j["n_sampled"] == 3);
  CHECK(j["observed_feasible"] == true);
  for (const auto& c : j["ranges"]) {
    CHECK(c["relative_min"].get<double>() <= 1.0 + 1e-6);
    CHECK(c["relative_max"].get<double>() >= 1.0 - 1e-6);
  }
}

TEST_CASE("jamkit indeterminacy: both LP solvers and two factorizations from the command line, bad solver flags named", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto ipm = test::run_jamkit("indeterminacy " + run + " --contacts 3 --seed 2 --threads 2 --json " + dir.file("a.json"));
  const auto ipopt = test::run_jamkit("indeterminacy " + run + " --contacts 3 --seed 2 --solver ipopt --json " + dir.file("b.json"));
  const auto chol = test::run_jamkit("indeterminacy " + run + " --contacts 3 --seed 2 --factor cholmod --json " + dir.file("c.json"));
  INFO(ipm.output << ipopt.output << chol.output);
  REQUIRE(ipm.exit_code == 0);
  REQUIRE(ipopt.exit_code == 0);
  REQUIRE(chol.exit_code == 0);
  const auto c = nlohmann::json::parse(test::read_text(dir.file("c.json")));
  CHECK(c["lp_factor"] == "cholmod");
  const auto a = nlohmann::json::parse(test::read_text(dir.file("a.json")));
  const auto b = nlohmann::json::parse(test::read_text(dir.file("b.json")));
  CHECK(a["range_solver"] == "ipm");
  CHECK(a["lp_factor"] == "supernodal");
  CHECK(a["threads"] == 2);
  CHECK(b["range_solver"] == "ipopt");
  const double scale = a["mean_fn"].get<double>();
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(a["ranges"][k]["contact"] == b["ranges"][k]["contact"]);
    CHECK(a["ranges"][k]["fn_max"].get<double>() == Approx(b["ranges"][k]["fn_max"].get<double>()).margin(1e-5 * scale));
    CHECK(a["ranges"][k]["fn_max"].get<double>() == Approx(c["ranges"][k]["fn_max"].get<double>()).margin(1e-6 * scale));
    CHECK(a["ranges"][k]["fn_min"].get<double>() == Approx(c["ranges"][k]["fn_min"].get<double>()).margin(1e-6 * scale));
  }
  auto f = test::run_jamkit("indeterminacy " + run + " --factor lu");
  CHECK(f.exit_code == 2);
  CHECK_THAT(f.output, Catch::Contains("--factor") && Catch::Contains("lu"));
  auto r = test::run_jamkit("indeterminacy " + run + " --solver simplex");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--solver") && Catch::Contains("simplex"));
  r = test::run_jamkit("indeterminacy " + run + " --threads -1");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--threads"));
  r = test::run_jamkit("indeterminacy " + run + " --tol 0");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--tol"));
}

TEST_CASE("jamkit rigidity rejects a state that does not exist", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto r = test::run_jamkit("rigidity " + run + " --state 5");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--state") != std::string::npos);
}

// The same commands on the LAMMPS fixture (data/lammps, N = 200, mu = 0.5), read as `jamkit
// analyze` reads it. LAMMPS relaxed it to about 1e-6 relative force balance, so the reported
// ||Af|| / ||f|| of its own forces must be small; the counts must obey indeterminacy =
// unknowns - rank with unknowns = 2 Nc (frictional) and Nc (frictionless).
namespace {
const std::string kAtoms = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/atoms.dump";
const std::string kContacts = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/contacts.dump";
const std::string kLammps = " --lammps-atoms " + kAtoms + " --lammps-contacts " + kContacts;
}  // namespace

TEST_CASE("jamkit analyze --rigidity on the LAMMPS fixture equals jamkit rigidity", "[cli]") {
  test::TempDir dir;
  const auto a = test::run_jamkit("analyze" + kLammps + " --mu 0.5 --rigidity --json " + dir.file("a.json"));
  const auto r = test::run_jamkit("rigidity" + kLammps + " --mu 0.5 --json " + dir.file("r.json"));
  INFO(a.output << r.output);
  REQUIRE(a.exit_code == 0);
  REQUIRE(r.exit_code == 0);
  const auto g = nlohmann::json::parse(test::read_text(dir.file("a.json")))["rigidity"];
  const auto j = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  CHECK(g["n_contacts"] == j["n_contacts"]);
  CHECK(g["rank"] == j["frictional"]["rank"]);
  CHECK(g["indeterminacy"] == 2 * j["n_contacts"].get<int>() - j["frictional"]["rank"].get<int>());
  CHECK(g["frictionless_rank"] == j["frictionless"]["rank"]);
}

TEST_CASE("jamkit analyze --rigidity uses the analysis's rattler rule: one network per JSON", "[cli]") {
  // Was: the rigidity part of `analyze --rigidity` ignored --rattler-min-contacts (default
  // RigidityOptions), so one JSON mixed two networks. Rule 3 removes more disks than rule 2 here.
  test::TempDir dir;
  const std::string opt = " --mu 0.5 --rattler-min-contacts 3 --mobilized-threshold 0.9";
  const auto a = test::run_jamkit("analyze" + kLammps + opt + " --rigidity --no-fits --json " + dir.file("a.json"));
  const auto r = test::run_jamkit("rigidity" + kLammps + opt + " --json " + dir.file("r.json"));
  const auto d = test::run_jamkit("rigidity" + kLammps + " --mu 0.5 --json " + dir.file("d.json"));
  INFO(a.output << r.output << d.output);
  REQUIRE(a.exit_code == 0);
  REQUIRE(r.exit_code == 0);
  REQUIRE(d.exit_code == 0);
  const auto s = nlohmann::json::parse(test::read_text(dir.file("a.json")));
  const auto j = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  const auto def = nlohmann::json::parse(test::read_text(dir.file("d.json")));
  REQUIRE(j["n_nonrattlers"].get<int>() < def["n_nonrattlers"].get<int>());  // the option matters here
  CHECK(j["rattler_rule"] == s["rattler_rule"]);
  CHECK(j["n_nonrattlers"] == s["n_nonrattlers"]);
  CHECK(j["n_contacts"] == s["n_contacts"]);
  CHECK(j["n_mobilized"] == s["n_mobilized"]);
  const auto& g = s["rigidity"];
  CHECK(g["rattler_rule"] == s["rattler_rule"]);
  CHECK(g["n_nonrattlers"] == s["n_nonrattlers"]);
  CHECK(g["n_contacts"] == s["n_contacts"]);
  CHECK(g["rank"] == j["frictional"]["rank"]);
  CHECK(g["indeterminacy"] == j["frictional"]["indeterminacy"]);
  CHECK(g["floppy_modes"] == j["frictional"]["floppy_modes"]);
  CHECK(g["frictionless_rank"] == j["frictionless"]["rank"]);
  CHECK(g["frictionless_indeterminacy"] == j["frictionless"]["indeterminacy"]);
}

TEST_CASE("jamkit rigidity and indeterminacy: a --json path that cannot be written is bad input naming it", "[cli]") {
  // Was: the unchecked write wrote nothing and the command exited 0.
  test::TempDir dir;
  const std::string missing = dir.file("no/such/folder/out.json");
  for (const std::string cmd : {"rigidity", "indeterminacy"}) {
    for (const std::string& path : {missing, dir.path().string()}) {  // a missing folder; a folder itself
      const std::string extra = cmd == "indeterminacy" ? " --contacts 1" : "";
      const auto r = test::run_jamkit(cmd + kLammps + " --mu 0.5" + extra + " --json " + path);
      INFO(cmd << " " << path << ": " << r.output);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.output, Catch::Contains(path));
      CHECK_THAT(r.output, Catch::Contains("--json"));
    }
  }
}

TEST_CASE("jamkit rigidity reads the LAMMPS fixture", "[cli]") {
  test::TempDir dir;
  const auto r = test::run_jamkit("rigidity" + kLammps + " --mu 0.5 --json " + dir.file("r.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("LAMMPS, timestep 12200"));
  const auto j = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  CHECK(j["source"] == kContacts);
  CHECK(j["state"].is_null());
  CHECK(j["lammps_atoms"] == kAtoms);
  CHECK(j["lammps_timestep"] == 12200);
  CHECK(j["friction"] == 0.5);
  CHECK(j["n_particles"] == 200);
  const int nc = j["n_contacts"].get<int>(), n_nr = j["n_nonrattlers"].get<int>();
  CHECK(nc > 0);
  CHECK(nc <= 346);  // rows of the local dump
  CHECK(n_nr + j["n_rattlers"].get<int>() == 200);
  const auto& fr = j["frictional"];
  CHECK(fr["unknowns"] == 2 * nc);
  CHECK(fr["equations"] == 3 * n_nr);
  CHECK(fr["indeterminacy"] == 2 * nc - fr["rank"].get<int>());
  CHECK(fr["floppy_modes_total"] == 3 * n_nr - fr["rank"].get<int>());
  CHECK(fr["residual"].get<double>() < 1e-4);
  const auto& fl = j["frictionless"];
  CHECK(fl["unknowns"] == nc);
  CHECK(fl["indeterminacy"] == nc - fl["rank"].get<int>());
  CHECK(j["z"].get<double>() == Approx(2.0 * nc / n_nr));
  // Maxwell-Calladine: self-stresses minus floppy motions = unknowns - equations, for any rank.
  CHECK(fr["indeterminacy"].get<int>() - fr["floppy_modes_total"].get<int>() == 2 * nc - 3 * n_nr);
}

TEST_CASE("jamkit indeterminacy reads the LAMMPS fixture", "[cli]") {
  test::TempDir dir;
  const auto r = test::run_jamkit("indeterminacy" + kLammps + " --mu 0.5 --contacts 3 --json " + dir.file("i.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(test::read_text(dir.file("i.json")));
  CHECK(j["source"] == kContacts);
  CHECK(j["state"].is_null());
  CHECK(j["friction"] == 0.5);
  CHECK(j["n_sampled"] == 3);
  CHECK(j["n_failed"] == 0);
  CHECK(j["observed_residual"].get<double>() < 1e-4);
  for (const auto& c : j["ranges"]) {
    // The observed force is admissible up to its own imbalance, so it lies in its range; fn >= 0.
    CHECK(c["relative_min"].get<double>() <= 1.0 + 1e-4);
    CHECK(c["relative_max"].get<double>() >= 1.0 - 1e-4);
    CHECK(c["relative_min"].get<double>() >= -1e-6);
  }
}

TEST_CASE("jamkit rigidity and indeterminacy reject incomplete LAMMPS input", "[cli]") {
  for (const std::string cmd : {"rigidity", "indeterminacy --contacts 3"}) {
    INFO(cmd);
    auto r = test::run_jamkit(cmd + kLammps);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("give --mu"));
    r = test::run_jamkit(cmd + " --lammps-atoms /no/such/atoms.dump --lammps-contacts " + kContacts + " --mu 0.5");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("/no/such/atoms.dump"));
    r = test::run_jamkit(cmd + " --lammps-atoms " + kAtoms + " --mu 0.5");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("both LAMMPS dumps"));
    r = test::run_jamkit(cmd + kLammps + " --mu 0.5 --state 0");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("run files only"));
  }
}

TEST_CASE("jamkit rigidity --clusters and analyze --rigidity --clusters: the lattice is one rigid cluster", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  auto r = test::run_jamkit("rigidity " + run + " --state 0 --clusters --json " + dir.file("r.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("clusters ("));
  const auto j = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  REQUIRE(j.contains("clusters"));
  const auto& c = j["clusters"];
  CHECK(c["n_clusters"] == 1);  // a periodic triangular lattice: every disk in one rigid body
  CHECK(c["largest_fraction"].get<double>() == 1.0);
  CHECK(c["largest_size"] == 36);
  CHECK(c["floppy_modes"] == 0);
  // the pebble game's count is the rank of the same network's equilibrium matrix (docs/rigidity.md)
  CHECK(c["independent_bonds"] == j["mobilized"]["rank"]);
  REQUIRE(c["contact_cluster"].size() == 108);  // the cluster of every contact, here all the same
  for (const auto& k : c["contact_cluster"]) CHECK(k == c["contact_cluster"][0]);
  // without --clusters there is no key
  r = test::run_jamkit("rigidity " + run + " --state 0 --json " + dir.file("plain.json"));
  REQUIRE(r.exit_code == 0);
  CHECK_FALSE(nlohmann::json::parse(test::read_text(dir.file("plain.json"))).contains("clusters"));
  // analyze: the same counts under the state's "clusters", without the per-contact arrays
  r = test::run_jamkit("analyze " + run + " --all --rigidity --clusters --no-hist --json " + dir.file("a.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto a = nlohmann::json::parse(test::read_text(dir.file("a.json")));
  const auto& ac = a["states"][0]["clusters"];
  for (const char* key : {"n_clusters", "largest_fraction", "floppy_modes", "independent_bonds"}) CHECK(ac[key] == c[key]);
  CHECK_FALSE(ac.contains("contact_cluster"));
}

TEST_CASE("jamkit rigidity and indeterminacy take mu from the stored scene when the state has none, as analyze does",
          "[cli]") {
  test::TempDir dir;
  const std::string path = dir.file("nomu.h5");
  {
    auto w = core::RunWriter::create(path, "[contact]\nfriction = 0.5\n", core::Provenance::current(1));
    core::Packing p = test::triangular_lattice(6, 6, 1e-3, 0.5);
    p.friction = core::kNaN;  // no friction attribute: written before states carried it
    core::StateInfo info;
    info.mean_overlap = 1e-3;
    w.append_state(p, info);
  }
  const auto a = test::run_jamkit("analyze " + path + " --state 0 --no-hist --no-fits --json " + dir.file("a.json"));
  INFO(a.output);
  REQUIRE(a.exit_code == 0);
  const auto r = test::run_jamkit("rigidity " + path + " --state 0 --json " + dir.file("r.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto jr = nlohmann::json::parse(test::read_text(dir.file("r.json")));
  CHECK(jr["friction"] == 0.5);
  CHECK(jr["friction_source"] == "scene text");
  CHECK(jr["frictional"]["rank"] == 106);  // the frictional variant, with the scene's mu
  const auto i = test::run_jamkit("indeterminacy " + path + " --state 0 --contacts 2 --json " + dir.file("i.json"));
  INFO(i.output);
  REQUIRE(i.exit_code == 0);  // was exit 2: "not recorded in the run: give --mu"
  const auto ji = nlohmann::json::parse(test::read_text(dir.file("i.json")));
  CHECK(ji["friction"] == 0.5);
  CHECK(ji["friction_source"] == "scene text");
}
