// core::validate_packing — the one semantic check of a packing, run by every reader (run files,
// LAMMPS dumps, LAMMPS data files). The rules are listed in docs/run-file.md ("What a reader
// accepts") and in packing.hpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/packing.hpp"

namespace jamkit::core {

namespace {

void check_array(const std::vector<double>& v, const char* name, std::size_t n,
                 const std::string& source, bool optional) {
  if (optional && v.empty()) return;
  if (v.size() != n)
    throw InputError(source, 0, name, fmt::format("{} entries", v.size()),
                     fmt::format("x has {}: x, y, radius (and angle, vx, vy, omega when stored) "
                                 "need one entry per particle",
                                 n));
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k]))
      throw InputError(source, 0, fmt::format("{}[{}]", name, k), format_value(v[k]),
                       "must be finite");
}

std::string num(double v) { return fmt::format("{:.17g}", v); }

}  // namespace

double position_slack(const Box& box) { return kPositionSlack * std::max(box.lx, box.ly); }

double contact_length_tolerance(const Box& box, double radius_sum) {
  return kContactRelTolerance * radius_sum + 1e-12 * std::max(box.lx, box.ly);
}

void validate_packing(const Packing& p, const std::string& source, const ValidateOptions& opt) {
  if (!(std::isfinite(p.box.lx) && p.box.lx > 0.0))
    throw InputError(source, 0, "Lx", format_value(p.box.lx), "box length must be finite and > 0");
  if (!(std::isfinite(p.box.ly) && p.box.ly > 0.0))
    throw InputError(source, 0, "Ly", format_value(p.box.ly), "box length must be finite and > 0");
  const std::size_t n = p.x.size();
  check_array(p.x, "x", n, source, false);
  check_array(p.y, "y", n, source, false);
  check_array(p.radius, "radius", n, source, false);
  check_array(p.angle, "angle", n, source, true);
  check_array(p.vx, "vx", n, source, true);
  check_array(p.vy, "vy", n, source, true);
  check_array(p.omega, "omega", n, source, true);
  for (std::size_t k = 0; k < n; ++k)
    if (!(p.radius[k] > 0.0))
      throw InputError(source, 0, fmt::format("radius[{}]", k), format_value(p.radius[k]),
                       "must be > 0");
  // Positions: [0, L) as jamkit writes them; a writer's rounding (x == L, x = -1e-17) within
  // kPositionSlack * L is tolerated — every consumer uses the minimum image or wraps.
  const double slack = position_slack(p.box);
  for (auto [name, v, l] : {std::tuple{"x", &p.x, p.box.lx}, std::tuple{"y", &p.y, p.box.ly}})
    for (std::size_t k = 0; k < n; ++k)
      if (!((*v)[k] >= -slack && (*v)[k] <= l + slack))
        throw InputError(source, 0, fmt::format("{}[{}]", name, k), format_value((*v)[k]),
                         fmt::format("position outside the box [0, {}) ({} = {})", format_value(l),
                                     name == std::string("x") ? "Lx" : "Ly", format_value(l)));
  if (!std::isnan(p.friction) && !(std::isfinite(p.friction) && p.friction >= 0.0))
    throw InputError(source, 0, "friction", format_value(p.friction), "must be finite and >= 0");

  const double lmin = std::min(p.box.lx, p.box.ly);
  std::vector<std::uint64_t> pairs;
  pairs.reserve(p.contacts.size());
  for (std::size_t k = 0; k < p.contacts.size(); ++k) {
    const Contact& c = p.contacts[k];
    const auto field = [&](const char* f) { return fmt::format("contacts/{}[{}]", f, k); };
    if (c.i < 0 || static_cast<std::size_t>(c.i) >= n)
      throw InputError(source, 0, field("i"), std::to_string(c.i),
                       fmt::format("particle index out of range [0, {})", n));
    if (c.j < 0 || static_cast<std::size_t>(c.j) >= n)
      throw InputError(source, 0, field("j"), std::to_string(c.j),
                       fmt::format("particle index out of range [0, {})", n));
    if (c.i == c.j)
      throw InputError(source, 0, field("j"), std::to_string(c.j), "a disk cannot touch itself");
    for (auto [name, v] : {std::pair{"fn", c.fn}, std::pair{"ft", c.ft}, std::pair{"overlap", c.overlap},
                           std::pair{"spring", c.spring}, std::pair{"branch_x", c.branch_x},
                           std::pair{"branch_y", c.branch_y}})
      if (!std::isfinite(v)) throw InputError(source, 0, field(name), format_value(v), "must be finite");
    const auto ui = static_cast<std::size_t>(c.i), uj = static_cast<std::size_t>(c.j);
    pairs.push_back(static_cast<std::uint64_t>(std::min(ui, uj)) << 32 | std::max(ui, uj));

    // Geometry: the contact must be a touching pair of the positions (docs/run-file.md).
    const double rs = p.radius[ui] + p.radius[uj];
    if (!(2.0 * rs < lmin))
      throw InputError(source, 0, field("i") + " " + field("j"), fmt::format("{} {}", c.i, c.j),
                       fmt::format("r_i + r_j = {} is not below half the box ({} x {}): the "
                                   "minimum image is ambiguous (box too small?)",
                                   num(rs), format_value(p.box.lx), format_value(p.box.ly)));
    const Vec2 d = p.box.minimum_image(p.x[uj] - p.x[ui], p.y[uj] - p.y[ui]);
    const double dist = std::hypot(d.x, d.y);
    const double xi = rs - dist;
    const double tol = opt.length_tolerance >= 0.0 ? opt.length_tolerance
                                                   : contact_length_tolerance(p.box, rs);
    if (!(xi >= -tol))
      throw InputError(source, 0, field("i") + " " + field("j"), fmt::format("{} {}", c.i, c.j),
                       fmt::format("the disks do not touch: distance {} > r_i + r_j = {} "
                                   "(tolerance {:.3g})",
                                   num(dist), num(rs), tol));
    if (opt.check_overlap) {
      if (!(c.overlap >= -tol))
        throw InputError(source, 0, field("overlap"), format_value(c.overlap),
                         fmt::format("a contact's overlap must be >= 0 (tolerance {:.3g})", tol));
      if (!(std::abs(c.overlap - xi) <= tol))
        throw InputError(source, 0, field("overlap"), format_value(c.overlap),
                         fmt::format("disagrees with the positions: r_i + r_j - |d_ij| = {} "
                                     "(tolerance {:.3g})",
                                     num(xi), tol));
    }
    if (opt.check_branch) {
      // The branch vector is d_ij = x_j - x_i for the stored order of the pair.
      const Vec2 e = p.box.minimum_image(p.x[uj] - p.x[ui], p.y[uj] - p.y[ui]);
      for (auto [name, stored, pos] : {std::tuple{"branch_x", c.branch_x, e.x},
                                       std::tuple{"branch_y", c.branch_y, e.y}})
        if (!(std::abs(stored - pos) <= tol))
          throw InputError(source, 0, field(name), format_value(stored),
                           fmt::format("disagrees with the positions: minimum image {} "
                                       "(tolerance {:.3g})",
                                       num(pos), tol));
    }
  }
  std::vector<std::size_t> order(pairs.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return pairs[a] != pairs[b] ? pairs[a] < pairs[b] : a < b; });
  for (std::size_t q = 1; q < order.size(); ++q)
    if (pairs[order[q]] == pairs[order[q - 1]]) {
      const Contact& c = p.contacts[order[q]];
      throw InputError(source, 0, fmt::format("contacts[{}]", order[q]), fmt::format("({}, {})", c.i, c.j),
                       fmt::format("the pair is listed twice (also contacts[{}])", order[q - 1]));
    }
}

}  // namespace jamkit::core
