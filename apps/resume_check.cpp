#include "resume_check.hpp"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/engine/protocol.hpp"

namespace jamkit::apps {

namespace {

std::string num(double v) { return fmt::format("{}", v); }

// Every key of a scene with its value, in docs/scenes.md's names.
std::vector<std::pair<std::string, std::string>> scene_fields(const core::Scene& s) {
  const auto& y = s.system;
  const auto& c = s.contact;
  const auto& p = s.protocol;
  return {{"system.n_particles", std::to_string(y.n_particles)},
          {"system.radius_distribution", core::to_string(y.radius_distribution)},
          {"system.radius_min", num(y.radius_min)},
          {"system.radius_max", num(y.radius_max)},
          {"system.aspect_ratio", num(y.aspect_ratio)},
          {"system.initial_packing_fraction", num(y.initial_packing_fraction)},
          {"system.seed", std::to_string(y.seed)},
          {"contact.law", core::to_string(c.law)},
          {"contact.kn", num(c.kn)},
          {"contact.kt_over_kn", num(c.kt_over_kn)},
          {"contact.friction", num(c.friction)},
          {"contact.damping_normal", num(c.damping_normal)},
          {"contact.damping_tangential", num(c.damping_tangential)},
          {"protocol.tol", num(p.tol)},
          {"protocol.target_mean_overlap", num(p.target_mean_overlap)},
          {"protocol.first_mean_overlap", num(p.first_mean_overlap)},
          {"protocol.first_state_max_overlap", num(p.first_state_max_overlap)},
          {"protocol.states_per_decade", std::to_string(p.states_per_decade)},
          {"protocol.relaxer", core::to_string(p.relaxer)},
          {"protocol.dt", num(p.dt)},
          {"protocol.max_relax_steps", std::to_string(p.max_relax_steps)},
          {"protocol.max_states", std::to_string(p.max_states)},
          {"start.from", s.start.from},
          {"start.state", std::to_string(s.start.state)}};
}

}  // namespace

std::vector<std::pair<std::string, std::string>> scene_key_values(const core::Scene& s) { return scene_fields(s); }

ResumePlan verify_resume(const core::RunReader& run, const core::Scene* given) {
  const std::string& path = run.path();
  const std::string why = "--resume continues only a run written by jamkit generate, with its own scene";
  const auto text = run.stored_scene();
  if (!text) throw core::InputError(path, 0, "/@scene", "", "missing or not a string: " + why);
  ResumePlan plan;
  plan.scene = core::parse_scene(*text, path + ":/@scene");
  const core::Scene& scene = plan.scene;

  if (given && given->text != *text) {
    const auto a = scene_fields(scene), b = scene_fields(*given);
    for (std::size_t q = 0; q < a.size(); ++q)
      if (a[q].second != b[q].second)
        throw core::InputError(given->source, 0, b[q].first, b[q].second,
                               fmt::format("differs from the scene of {} ({} = {}): a run is continued with "
                                           "the scene it was started with",
                                           path, a[q].first, a[q].second));
  }

  const auto prov = run.provenance();
  if (!prov) throw core::InputError(path, 0, "/@jamkit_version", "", "missing: " + why);
  const auto seed = run.stored_seed();
  if (!seed) throw core::InputError(path, 0, "/@seed", "", "missing or not an integer: " + why);
  if (*seed != scene.system.seed)
    throw core::InputError(path, 0, "/@seed", std::to_string(*seed),
                           fmt::format("differs from the scene's system.seed = {}", scene.system.seed));

  const std::size_t n = run.n_states();
  if (n == 0) return plan;  // interrupted before the first state: start again from the scene

  // The grid of stored <xi_n> (docs/engine.md, Protocol): first * 10^(k / states_per_decade),
  // k = 0 .. expected_states - 1. A stored state lies within [-1/2, +3/4) grid spacings of its
  // grid value (+-1/4 when stored normally; up to 3/4 above for a first state stored where it
  // landed), so a grid_index off by one or more is recognised.
  const auto& pr = scene.protocol;
  const std::int64_t last_k = engine::expected_states(scene) - 1;
  const double spd = pr.states_per_decade;
  std::int64_t previous = -1;
  const std::string digest = core::scene_digest(*text);
  for (std::size_t k = 0; k < n; ++k) {
    const core::StateInfo in = run.read_state_info(k);
    const std::string base = fmt::format("/states/{}", k);
    const auto it = in.extra.find("grid_index");
    if (it == in.extra.end()) throw core::InputError(path, 0, base + "@grid_index", "", "missing: " + why);
    const double g = it->second;
    if (!std::isfinite(g) || g != std::floor(g) || g < 0.0 || g > static_cast<double>(last_k))
      throw core::InputError(path, 0, base + "@grid_index", num(g),
                             fmt::format("must be an integer in [0, {}] (the scene's grid)", last_k));
    const auto gi = static_cast<std::int64_t>(g);
    if (gi <= previous)
      throw core::InputError(path, 0, base + "@grid_index", num(g),
                             fmt::format("must exceed the previous state's grid_index = {}", previous));
    previous = gi;
    const double xi = in.mean_overlap;
    const double grid = pr.first_mean_overlap * std::pow(10.0, static_cast<double>(gi) / spd);
    const double t = std::log10(xi / grid) * spd;
    if (!(xi > 0.0) || !(t >= -0.5 && t < 0.75))
      throw core::InputError(path, 0, base + "@grid_index", num(g),
                             fmt::format("inconsistent with mean_overlap = {} (grid value {:.6g}; a stored state "
                                         "lies within [-1/2, 3/4) grid spacings of its own)",
                                         num(xi), grid));
    if (!in.scene_digest.empty() && in.scene_digest != digest)
      throw core::InputError(path, 0, "/@scene", "",
                             fmt::format("changed after state {} was written (its scene_digest {} is not the "
                                         "stored scene's {}): the states were made with another scene",
                                         k, in.scene_digest, digest));
  }

  plan.last = run.read_state(n - 1);
  const core::StoredState& last = *plan.last;
  const std::string base = fmt::format("/states/{}", n - 1);
  if (static_cast<long>(last.packing.size()) != scene.system.n_particles)
    throw core::InputError(path, 0, base + "/x", fmt::format("{} particles", last.packing.size()),
                           fmt::format("the scene has system.n_particles = {}", scene.system.n_particles));
  if (std::isfinite(last.packing.friction) && last.packing.friction != scene.contact.friction)
    throw core::InputError(path, 0, base + "@friction", num(last.packing.friction),
                           fmt::format("the scene has contact.friction = {}", num(scene.contact.friction)));
  if (last.info.tol != pr.tol)
    throw core::InputError(path, 0, base + "@tol", num(last.info.tol),
                           fmt::format("the scene has protocol.tol = {}", num(pr.tol)));
  return plan;
}

}  // namespace jamkit::apps
