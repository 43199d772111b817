// What `jamkit generate --resume RUN.h5` verifies before it continues a run (docs/run-file.md,
// "What --resume verifies"): the stored scene (present, a string, parses, and equal key by key
// to a scene given on the command line), the seed, and the grid state of every stored state
// (grid_index integral, increasing, on the scene's grid and consistent with mean_overlap), and
// that the last state was written under this very scene (scene_digest, N, mu, tol).
// A mismatch is a core::InputError (exit code 2) naming the attribute or key.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::apps {

struct ResumePlan {
  core::Scene scene;                       // the run's own scene
  std::optional<core::StoredState> last;   // the state to continue from (none: start from the scene)
};

ResumePlan verify_resume(const core::RunReader& run, const core::Scene* given);

// Every key of a scene with its value (docs/scenes.md's names), in a fixed order: two scene
// texts describe the same run iff these are equal, whatever their comments and layout.
std::vector<std::pair<std::string, std::string>> scene_key_values(const core::Scene& s);

}  // namespace jamkit::apps
