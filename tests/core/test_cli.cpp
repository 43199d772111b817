#include <catch2/catch.hpp>

#include "helpers.hpp"

using namespace jamkit;

TEST_CASE("every subcommand has --help", "[unit][cli]") {
  for (const char* sub : {"generate", "analyze", "rigidity", "indeterminacy", "report", "bench", "info"}) {
    INFO(sub);
    const auto r = test::run_jamkit(std::string(sub) + " --help");
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains(sub));
  }
  CHECK(test::run_jamkit("--help").exit_code == 0);
  CHECK_THAT(test::run_jamkit("--version").output, Catch::Contains("jamkit"));
}

TEST_CASE("bad arguments exit with code 2 and one line saying why", "[unit][cli]") {
  auto r = test::run_jamkit("");
  CHECK(r.exit_code == 2);
  r = test::run_jamkit("frobnicate");
  CHECK(r.exit_code == 2);
  r = test::run_jamkit("generate /no/such/scene.toml");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("/no/such/scene.toml"));
  r = test::run_jamkit("info /no/such/run.h5");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("no such file"));
}

TEST_CASE("info lists the states of a run file", "[unit][cli]") {
  test::TempDir dir;
  const std::string path = dir.file("user.h5");
  const auto w = test::run_command(std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR +
                                   "/tests/python/write_minimal_run.py " + path);
  REQUIRE(w.exit_code == 0);
  const auto r = test::run_jamkit("info " + path);
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("1 stored states"));
}
