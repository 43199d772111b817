#include <catch2/catch.hpp>

#include <filesystem>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/scene.hpp"

using namespace jamkit;
using namespace jamkit::core;

TEST_CASE("every bundled scene loads", "[unit]") {
  const auto dir = std::filesystem::path(JAMKIT_SOURCE_DIR) / "data" / "scenes";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    INFO(e.path());
    REQUIRE_NOTHROW(load_scene(e.path().string()));
    ++n;
  }
  CHECK(n >= 5);
  const Scene paper = load_scene((dir / "paper-linear.toml").string());
  CHECK(paper.system.n_particles == 14200);
  CHECK(paper.contact.friction == 0.5);
  CHECK(paper.contact.kt_over_kn == 0.5);
  CHECK(paper.contact.law == ContactLaw::linear);
  CHECK(load_scene((dir / "paper-hertz.toml").string()).contact.law == ContactLaw::hertz);
  CHECK(load_scene((dir / "paper-linear-kt1.toml").string()).contact.kt_over_kn == 1.0);
}

TEST_CASE("defaults and the scene text are kept", "[unit]") {
  const std::string text = "[contact]\nfriction = 0\n";
  const Scene s = parse_scene(text, "x.toml");
  CHECK(s.text == text);
  CHECK_FALSE(s.frictional());
  CHECK(s.system.n_particles == 1000);
  CHECK(s.protocol.tol == 1e-8);
  CHECK(parse_scene("[contact]\nkn = 2\n", "x.toml").contact.kn == 2.0);  // integer accepted
}

namespace {
struct BadScene {
  const char* text;
  const char* key;
  const char* value;
  long line;
};
// Each bad scene of issue 2: the error names file, line, key and value.
const BadScene kBad[] = {
    {"[system]\nradius_min = -0.5\n", "system.radius_min", "-0.5", 2},
    {"[system]\nradius_max = 0\n", "system.radius_max", "0", 2},
    {"[system]\nradius_min = 1.5\nradius_max = 1.2\n", "system.radius_min", "1.5", 2},
    {"[contact]\nfriction = -0.1\n", "contact.friction", "-0.1", 2},
    {"[contact]\nkt_over_kn = 0.0\n", "contact.kt_over_kn", "0.0", 2},
    {"[contact]\nkt_over_kn = -1\n", "contact.kt_over_kn", "-1", 2},
    {"[protocol]\ntol = 0\n", "protocol.tol", "0", 2},
    {"[protocol]\ntol = -1e-8\n", "protocol.tol", "-1e-8", 2},
    {"[system]\nn_particles = 1\n", "system.n_particles", "1", 2},
    {"[system]\ninitial_packing_fraction = 0.7\n", "system.initial_packing_fraction", "0.7", 2},
    {"[protocol]\ntarget_mean_overlap = -0.01\n", "protocol.target_mean_overlap", "-0.01", 2},
    {"[contact]\nfrction = 0.5\n", "contact.frction", "0.5", 2},          // unknown key
    {"[sytem]\nn_particles = 10\n", "sytem", "", 1},                      // unknown table
    {"[system]\nn_particles = \"many\"\n", "system.n_particles", "\"many\"", 2},  // wrong type
    {"[system]\nn_particles = 10.5\n", "system.n_particles", "10.5", 2},  // wrong type
    {"[contact]\nlaw = \"hooke\"\n", "contact.law", "\"hooke\"", 2},
    {"[contact]\nfriction = nan\n", "contact.friction", "nan", 2},
    {"[contact]\nkn = inf\n", "contact.kn", "inf", 2},
    {"[protocol]\nfirst_state_max_overlap = 1e-7\n", "protocol.first_state_max_overlap", "1e-7", 2},  // below first_mean_overlap
    {"[protocol]\nfirst_state_max_overlap = -1\n", "protocol.first_state_max_overlap", "-1", 2},
};
}  // namespace

TEST_CASE("bad scenes name file; line; key and value", "[unit]") {
  for (const auto& b : kBad) {
    INFO(b.text);
    try {
      (void)parse_scene(b.text, "bad.toml");
      FAIL("accepted a bad scene");
    } catch (const InputError& e) {
      CHECK(e.file() == "bad.toml");
      CHECK(e.line() == b.line);
      CHECK(e.field() == b.key);
      CHECK(e.value() == b.value);
      CHECK_THAT(e.what(), Catch::Contains(b.key));
    }
  }
}

TEST_CASE("a TOML syntax error names the line", "[unit]") {
  try {
    (void)parse_scene("[system]\nn_particles = = 3\n", "syntax.toml");
    FAIL("accepted broken TOML");
  } catch (const InputError& e) {
    CHECK(e.line() == 2);
    CHECK_THAT(e.what(), Catch::StartsWith("syntax.toml:2"));
  }
}

TEST_CASE("bad scenes exit the CLI with code 2 and name key and value", "[unit][cli]") {
  test::TempDir dir;
  for (const auto& b : kBad) {
    INFO(b.text);
    const std::string path = dir.file("bad.toml");
    test::write_text(path, b.text);
    const auto r = test::run_jamkit("generate " + path + " -o " + dir.file("run.h5"));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(b.key));
    CHECK_THAT(r.output, Catch::Contains(b.value));
    CHECK_THAT(r.output, Catch::Contains(path + ":" + std::to_string(b.line)));
    CHECK_FALSE(std::filesystem::exists(dir.file("run.h5")));
  }
}
