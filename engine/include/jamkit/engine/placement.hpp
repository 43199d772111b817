// jamkit::engine random placement — random sequential addition of non-overlapping disks at a
// dilute packing fraction (docs/engine.md, Protocol 1), with a cell grid, deterministic from the seed.
//
//   core::Packing p = engine::random_placement(scene);   // box from phi0 and the aspect ratio
//
// Random numbers: core::SplitMix64 (core/random.hpp) seeded from the scene, mapped to doubles in
// [0, 1) by the top 53 bits, so the same scene gives the same packing everywhere.
#pragma once

#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::engine {


// Radii from the scene's distribution, then random sequential addition. Throws InputError
// (scene file, system.initial_packing_fraction) when a disk cannot be placed within the
// attempt budget, instead of hanging.
core::Packing random_placement(const core::Scene& scene);

}  // namespace jamkit::engine
