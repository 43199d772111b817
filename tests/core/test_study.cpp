// Study files (core/study.hpp, docs/study.md): the bundled studies parse, overrides and seeds
// reach each run's scene, and bad studies are refused before any run naming file, line and key.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/study.hpp"

using namespace jamkit;

namespace {

const std::string kStudies = std::string(JAMKIT_SOURCE_DIR) + "/data/studies/";

// Parses `text` as a study in `dir` (scene paths relative to it) and returns the error.
core::InputError study_error(const std::string& text, const std::string& dir) {
  try {
    core::parse_study(text, "s.toml", dir);
  } catch (const core::InputError& e) {
    return e;
  }
  FAIL("no error for:\n" << text);
  return core::InputError("", 0, "", "", "");
}

}  // namespace

TEST_CASE("the CI study: two scenes of N = 200, two seeds, overrides applied", "[unit]") {
  const core::Study st = core::load_study(kStudies + "ci.toml");
  REQUIRE(st.name == "ci");
  REQUIRE(st.scenes.size() == 2);
  REQUIRE(st.n_runs() == 4);
  for (const auto& sc : st.scenes) {
    REQUIRE(sc.seeds == std::vector<std::uint64_t>{1, 2});
    for (std::size_t i = 0; i < sc.runs.size(); ++i) {
      const core::Scene& s = sc.runs[i].scene;
      CHECK(s.system.seed == sc.seeds[i]);
      CHECK(s.system.n_particles == 200);                  // study.set
      CHECK(s.protocol.target_mean_overlap == 1e-3);
      CHECK(s.contact.friction == 0.5);                    // from the scene file
      // The run's scene text is a complete scene: parsing it again gives the same scene.
      const core::Scene again = core::parse_scene(sc.runs[i].text, "again");
      CHECK(again.system.seed == s.system.seed);
      CHECK(again.contact.law == s.contact.law);
    }
  }
  CHECK(st.scenes[0].runs[0].scene.contact.law == core::ContactLaw::linear);
  CHECK(st.scenes[1].runs[0].scene.contact.law == core::ContactLaw::hertz);  // scenes.set
  CHECK(st.scenes[1].label == "Hertz-Mindlin, mu = 0.5");
}

TEST_CASE("the paper study: four systems, three seeds each", "[unit]") {
  const core::Study st = core::load_study(kStudies + "paper.toml");
  REQUIRE(st.scenes.size() == 4);
  REQUIRE(st.n_runs() == 12);
  for (const auto& sc : st.scenes) CHECK(sc.runs.front().scene.system.n_particles == 14200);
  CHECK(st.scenes[1].runs[0].scene.contact.kt_over_kn == 1.0);
  CHECK(st.scenes[2].runs[0].scene.contact.friction == 0.3);
  CHECK(st.scenes[3].runs[0].scene.contact.law == core::ContactLaw::hertz);
}

TEST_CASE("the finite-size and relaxer studies: the paper's scene with N and the relaxer overridden",
          "[unit]") {
  const core::Study fs = core::load_study(kStudies + "finite-size.toml");
  REQUIRE(fs.scenes.size() == 2);
  REQUIRE(fs.n_runs() == 6);
  CHECK(fs.scenes[0].runs[2].scene.system.n_particles == 1000);
  CHECK(fs.scenes[1].runs[0].scene.system.n_particles == 4000);
  CHECK(fs.scenes[1].runs[2].scene.system.seed == 3);
  CHECK(fs.scenes[0].runs[0].scene.protocol.target_mean_overlap == 2e-2);  // the paper's protocol
  const core::Study rx = core::load_study(kStudies + "relaxer.toml");
  REQUIRE(rx.scenes.size() == 2);
  REQUIRE(rx.n_runs() == 10);
  for (const auto& sc : rx.scenes) CHECK(sc.runs.front().scene.system.n_particles == 500);
  CHECK(rx.scenes[0].runs[0].scene.protocol.relaxer == core::Relaxer::fire);
  CHECK(rx.scenes[1].runs[4].scene.protocol.relaxer == core::Relaxer::damped);
}

TEST_CASE("bad studies are refused naming file, line, key and value", "[unit]") {
  const std::string dir = kStudies;
  const std::string head = "[study]\nseeds = [1, 2]\n";
  SECTION("missing scene file") {
    const auto e = study_error(head + "[[scenes]]\nname = \"a\"\nfile = \"nope.toml\"\n", dir);
    CHECK(e.file() == "s.toml");
    CHECK(e.line() == 5);
    CHECK(e.field() == "scenes[0].file");
    CHECK(e.value() == "\"nope.toml\"");
    CHECK(std::string(e.what()).find("no such scene file") != std::string::npos);
  }
  SECTION("duplicate seed") {
    const auto e = study_error("[study]\nseeds = [1, 2, 1]\n[[scenes]]\nname = \"a\"\nfile = \"../scenes/default.toml\"\n", dir);
    CHECK(e.line() == 2);
    CHECK(e.field() == "study.seeds");
    CHECK(e.value() == "1");
    CHECK(std::string(e.what()).find("duplicate seed") != std::string::npos);
  }
  SECTION("unknown key") {
    const auto e = study_error(head + "[[scenes]]\nname = \"a\"\nfile = \"../scenes/default.toml\"\nsedes = [3]\n", dir);
    CHECK(e.line() == 6);
    CHECK(e.field() == "scenes[0].sedes");
    CHECK(std::string(e.what()).find("unknown key") != std::string::npos);
  }
  SECTION("unknown table") {
    const auto e = study_error(head + "[sudy]\nx = 1\n", dir);
    CHECK(e.line() == 3);
    CHECK(e.field() == "sudy");
  }
  SECTION("an override of an unknown scene key, named where the study sets it") {
    const auto e = study_error(head + "[[scenes]]\nname = \"a\"\nfile = \"../scenes/default.toml\"\n"
                                      "[scenes.set]\nsystem.n_partcles = 200\n", dir);
    CHECK(e.file() == "s.toml");
    CHECK(e.line() == 7);
    CHECK(e.field() == "system.n_partcles");
    CHECK(e.value() == "200");
  }
  SECTION("an override the scene refuses") {
    const auto e = study_error(head + "[study.set]\ncontact.friction = -0.5\n[[scenes]]\nname = \"a\"\n"
                                      "file = \"../scenes/default.toml\"\n", dir);
    CHECK(e.line() == 4);
    CHECK(e.field() == "contact.friction");
    CHECK(e.value() == "-0.5");
  }
  SECTION("a seed cannot be overridden") {
    const auto e = study_error(head + "[study.set]\nsystem.seed = 4\n[[scenes]]\nname = \"a\"\nfile = \"x\"\n", dir);
    CHECK(e.line() == 4);
    CHECK(e.field() == "study.set.system.seed");
  }
  SECTION("duplicate and unsafe scene names") {
    const std::string sc = "file = \"../scenes/default.toml\"\n";
    auto e = study_error(head + "[[scenes]]\nname = \"a\"\n" + sc + "[[scenes]]\nname = \"a\"\n" + sc, dir);
    CHECK(e.line() == 7);
    CHECK(e.field() == "scenes[1].name");
    e = study_error(head + "[[scenes]]\nname = \"../a\"\n" + sc, dir);
    CHECK(e.field() == "scenes[0].name");
    CHECK(e.value() == "\"../a\"");
  }
  SECTION("no seeds") {
    const auto e = study_error("[[scenes]]\nname = \"a\"\nfile = \"../scenes/default.toml\"\n", dir);
    CHECK(e.field() == "scenes[0].seeds");
  }
  SECTION("no scenes") {
    CHECK(study_error(head, dir).field() == "scenes");
  }
  SECTION("a negative or non-integer seed") {
    CHECK(study_error("[study]\nseeds = [-1]\n", dir).value() == "-1");
    CHECK(study_error("[study]\nseeds = [1.5]\n", dir).value() == "1.5");
  }
}
