// jamkit rigidity / indeterminacy on a run file written with the run store.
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

TEST_CASE("jamkit rigidity rejects a state that does not exist", "[cli]") {
  test::TempDir dir;
  const std::string run = write_lattice_run(dir);
  const auto r = test::run_jamkit("rigidity " + run + " --state 5");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--state") != std::string::npos);
}
