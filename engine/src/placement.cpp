#include "jamkit/engine/placement.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/random.hpp"

namespace jamkit::engine {

core::Packing random_placement(const core::Scene& scene) {
  const core::SystemParams& sp = scene.system;
  const auto n = static_cast<std::size_t>(sp.n_particles);
  core::SplitMix64 rng{sp.seed};
  core::Packing p;
  p.radius.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (sp.radius_distribution == core::RadiusDistribution::bidisperse)
      p.radius[k] = k % 2 == 0 ? sp.radius_min : sp.radius_max;
    else
      p.radius[k] = sp.radius_min + (sp.radius_max - sp.radius_min) * rng.uniform();
  }
  double area = 0.0;
  for (double r : p.radius) area += std::numbers::pi * r * r;
  const double box_area = area / sp.initial_packing_fraction;
  p.box.lx = std::sqrt(box_area / sp.aspect_ratio);
  p.box.ly = sp.aspect_ratio * p.box.lx;
  p.x.assign(n, 0.0), p.y.assign(n, 0.0), p.angle.assign(n, 0.0);
  p.friction = scene.contact.friction;

  // Cell grid of side >= 2 r_max: an overlap can only be with a disk in the 3x3 neighbourhood.
  const double rmax = *std::max_element(p.radius.begin(), p.radius.end());
  // Counts bounded in double before the cast (a box of 1e12 r would overflow an int) and to
  // 4 cells per disk (larger cells stay correct: only the candidates checked change, not the
  // placement).
  const double max_cells = 4.0 * static_cast<double>(n) + 16.0;
  const double side = std::sqrt(max_cells);
  auto count = [&](double l) {
    const double c = std::floor(l / (2.0 * rmax));
    return c >= 1.0 ? static_cast<int>(std::min(c, side)) : 1;
  };
  const int ncx = count(p.box.lx);
  const int ncy = count(p.box.ly);
  const bool grid = ncx >= 3 && ncy >= 3;
  std::vector<std::vector<std::int32_t>> cells(static_cast<std::size_t>(ncx * ncy));
  auto cell_of = [&](double x, double y) {
    const int cx = std::min(static_cast<int>(x / p.box.lx * ncx), ncx - 1);
    const int cy = std::min(static_cast<int>(y / p.box.ly * ncy), ncy - 1);
    return std::pair{cx, cy};
  };
  auto overlaps = [&](std::size_t k, double x, double y, std::int32_t j) {
    const core::Vec2 d = p.box.minimum_image(p.x[j] - x, p.y[j] - y);
    const double s = p.radius[k] + p.radius[static_cast<std::size_t>(j)];
    return d.x * d.x + d.y * d.y < s * s;
  };
  constexpr long kAttempts = 1000000;  // per disk; RSA below phi ~ 0.5 needs far fewer
  for (std::size_t k = 0; k < n; ++k) {
    bool placed = false;
    for (long a = 0; a < kAttempts && !placed; ++a) {
      const double x = p.box.lx * rng.uniform();
      const double y = p.box.ly * rng.uniform();
      bool free = true;
      if (grid) {
        const auto [cx, cy] = cell_of(x, y);
        for (int oy = -1; oy <= 1 && free; ++oy)
          for (int ox = -1; ox <= 1 && free; ++ox) {
            const int qx = (cx + ox + ncx) % ncx, qy = (cy + oy + ncy) % ncy;
            for (std::int32_t j : cells[static_cast<std::size_t>(qy * ncx + qx)])
              if (overlaps(k, x, y, j)) {
                free = false;
                break;
              }
          }
      } else {
        for (std::size_t j = 0; j < k && free; ++j)
          if (overlaps(k, x, y, static_cast<std::int32_t>(j))) free = false;
      }
      if (!free) continue;
      p.x[k] = x, p.y[k] = y;
      const auto [cx, cy] = cell_of(x, y);
      cells[static_cast<std::size_t>(cy * ncx + cx)].push_back(static_cast<std::int32_t>(k));
      placed = true;
    }
    if (!placed)
      throw core::InputError(scene.source, 0, "system.initial_packing_fraction",
                             core::format_value(sp.initial_packing_fraction),
                             fmt::format("random sequential addition could not place disk {} of {} in {} "
                                         "attempts; lower the packing fraction",
                                         k, n, kAttempts));
  }
  return p;
}

}  // namespace jamkit::engine
