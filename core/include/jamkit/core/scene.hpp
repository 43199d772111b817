// jamkit::core::Scene — one run, read from TOML and validated before any work starts.
//
// A scene names the physics it wants; what it does not name is never built (a frictionless
// scene allocates no tangential springs and integrates no rotations). Every key has a default;
// unknown keys, wrong types and out-of-range values raise InputError naming file, line, key
// and value.
//
//   core::Scene s = core::load_scene("data/scenes/default.toml");
//   if (s.contact.friction == 0.0) { /* frictionless: no springs, no rotation */ }
//
// The keys and their meaning are documented in docs/scenes.md.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>

namespace jamkit::core {

enum class ContactLaw { linear, hertz };
enum class Relaxer { fire, damped };
enum class RadiusDistribution { uniform, bidisperse };

struct SystemParams {
  int n_particles = 1000;                 // N
  RadiusDistribution radius_distribution = RadiusDistribution::uniform;
  double radius_min = 0.8;                // uniform: [min, max]; bidisperse: the two radii
  double radius_max = 1.2;
  double aspect_ratio = 1.0;              // Ly / Lx
  double initial_packing_fraction = 0.45; // phi0 of random sequential addition
  std::uint64_t seed = 1;                 // every random draw of the run comes from this
};

struct ContactParams {
  ContactLaw law = ContactLaw::linear;
  double kn = 1.0;                // normal stiffness (linear) or Hertz prefactor
  double kt_over_kn = 0.5;        // tangential / normal stiffness
  double friction = 0.5;          // Coulomb mu; 0 = frictionless (no springs, no rotation)
  double damping_normal = 0.5;    // gamma_n, per unit effective mass [1/time] (LAMMPS convention)
  double damping_tangential = 0.25;  // gamma_t, per unit effective mass [1/time]
};

struct ProtocolParams {
  double tol = 1e-8;                  // relaxed: max|F_i| <= tol <fn> and max|tau_i|/r_i <= tol <fn>
  double target_mean_overlap = 1e-2;  // stop once <xi_n> exceeds this
  double first_mean_overlap = 1e-6;   // first stored jammed state at about this <xi_n>
  // 0: the first stored state must land within a quarter grid spacing of first_mean_overlap.
  // > 0: the first jammed state found with first_mean_overlap <= <xi_n> <= this is stored as it
  // is and the grid continues above it (with friction phi_J moves with every relaxation below
  // jamming, so hitting a narrow window can take many trials; see docs/engine.md).
  double first_state_max_overlap = 0.0;
  int states_per_decade = 8;          // stored states per decade of <xi_n>
  Relaxer relaxer = Relaxer::fire;    // path-dependent with friction: part of the physics
  double dt = 0.0;                    // MD timestep; 0 = automatic from stiffest contact, lightest disk
  long max_relax_steps = 2000000;     // cap per relaxation; a state that hits it is reported
  int max_states = 1000;              // safety cap on stored states
};

struct StartParams {
  std::string from;   // "" = random placement; else a jamkit run (.h5) or LAMMPS data file
  int state = -1;     // state of a jamkit run to start from (-1 = last)
};

struct Scene {
  std::string source;  // file the scene was read from (for messages)
  std::string text;    // the scene text, stored verbatim in every run file
  SystemParams system;
  ContactParams contact;
  ProtocolParams protocol;
  StartParams start;

  bool frictional() const { return contact.friction > 0.0; }
  // Line of a key ("protocol.dt") in `text`, 0 when the scene does not set it: for checks made
  // after parsing (engine::check_scene) to name the line as parse errors do.
  long line_of(std::string_view key) const;
  // The value of a key as written on its line ("" when the scene does not set it).
  std::string value_text(std::string_view key) const;
  std::map<std::string, long, std::less<>> key_lines;
};

// Reads and validates a scene file. Throws InputError (file, line, key, value).
Scene load_scene(const std::string& path);
// Parses and validates scene text; `source` names it in error messages.
Scene parse_scene(std::string_view text, const std::string& source);

const char* to_string(ContactLaw law);
const char* to_string(Relaxer relaxer);
const char* to_string(RadiusDistribution d);

// Largest packing fraction random sequential addition of disks reliably reaches (the RSA
// jamming limit in 2D is about 0.547); scenes asking for more are rejected.
inline constexpr double kMaxRandomPlacementFraction = 0.5;

}  // namespace jamkit::core
