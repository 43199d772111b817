// jamkit::core::Study — an ensemble of runs, read from TOML and validated before any run starts.
//
// A study lists scenes (each a scene file, optionally with overridden keys) and seeds; every
// (scene, seed) pair is one ordinary run. The file format is documented in docs/study.md:
//
//   [study]
//   name = "ci"
//   seeds = [1, 2]                       # default seeds of every scene
//   [study.set]                          # overrides applied to every scene
//   system.n_particles = 200
//   [[scenes]]
//   name = "linear"                      # folder name of its runs: DIR/linear/seed-<k>.h5
//   file = "../scenes/default.toml"      # relative to the study file
//   label = "linear, mu = 0.5"           # legend text in figures (default: name)
//   [scenes.set]                         # overrides of this scene (after study.set)
//   contact.friction = 0.3
//
//   core::Study st = core::load_study("data/studies/ci.toml");
//   for (const auto& sc : st.scenes) for (const auto& run : sc.runs) { /* run.scene, run.text */ }
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "jamkit/core/scene.hpp"

namespace jamkit::core {

// One (scene, seed): the scene text with every override and system.seed applied, parsed.
struct StudyRun {
  std::uint64_t seed = 0;
  std::string text;  // a complete scene file (written as DIR/<scene>/seed-<k>.toml)
  Scene scene;
};

struct StudyScene {
  std::string name;   // [A-Za-z0-9_.-]+, unique within the study
  std::string label;  // for legends
  std::string file;   // scene file, as resolved against the study file's folder
  std::vector<std::uint64_t> seeds;
  std::vector<StudyRun> runs;  // one per seed, in the order of `seeds`
};

struct Study {
  std::string source;  // the study file (for messages)
  std::string name;
  std::vector<StudyScene> scenes;

  std::size_t n_runs() const;
};

// Reads and validates a study and every scene it names (with its overrides), so that a bad
// scene or override fails before any run starts. Throws InputError naming file, line, key and
// value: unknown keys, a missing scene file, a duplicate seed or scene name, overrides of
// unknown scene keys or with values the scene would refuse.
Study load_study(const std::string& path);
Study parse_study(std::string_view text, const std::string& source, const std::string& base_dir);

}  // namespace jamkit::core
