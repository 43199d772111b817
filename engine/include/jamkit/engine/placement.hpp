// jamkit::engine random placement — random sequential addition of non-overlapping disks at a
// dilute packing fraction (docs/engine.md, Protocol 1), with a cell grid, deterministic from the seed.
//
//   core::Packing p = engine::random_placement(scene);   // box from phi0 and the aspect ratio
//
// Random numbers: splitmix64 (Steele, Lea, Flood, OOPSLA 2014) seeded from the scene, mapped to
// doubles in [0, 1) by the top 53 bits, so the same scene gives the same packing everywhere.
#pragma once

#include <cstdint>

#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::engine {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1): the top 53 bits times 2^-53.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t state_;
};

// Radii from the scene's distribution, then random sequential addition. Throws InputError
// (scene file, system.initial_packing_fraction) when a disk cannot be placed within the
// attempt budget, instead of hanging.
core::Packing random_placement(const core::Scene& scene);

}  // namespace jamkit::engine
