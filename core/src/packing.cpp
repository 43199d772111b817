#include "jamkit/core/packing.hpp"

#include <algorithm>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"

namespace jamkit::core {

double Packing::packing_fraction() const {
  double a = 0.0;
  for (double r : radius) a += std::numbers::pi * r * r;
  return box.area() > 0.0 ? a / box.area() : kNaN;
}

double Packing::mean_overlap() const {
  if (contacts.empty()) return 0.0;
  double s = 0.0;
  for (const auto& c : contacts) s += c.overlap;
  return s / static_cast<double>(contacts.size());
}

double Packing::mean_normal_force() const {
  if (contacts.empty()) return 0.0;
  double s = 0.0;
  for (const auto& c : contacts) s += c.fn;
  return s / static_cast<double>(contacts.size());
}

void Packing::update_contact_geometry() {
  for (auto& c : contacts) {
    const Vec2 d = box.minimum_image(x[c.j] - x[c.i], y[c.j] - y[c.i]);
    c.branch_x = d.x;
    c.branch_y = d.y;
    c.overlap = radius[c.i] + radius[c.j] - std::hypot(d.x, d.y);
  }
}

void Packing::canonicalize_contacts() {
  for (auto& c : contacts) {
    if (c.i > c.j) {
      std::swap(c.i, c.j);
      c.branch_x = -c.branch_x;
      c.branch_y = -c.branch_y;
      // n and t = z x n both flip, and the force on the new i (the old j) is the opposite of
      // the old i's: -fn n' + ft' t' = fn n - ft t requires ft' = ft. The torque r*ft on each
      // disk and the spring s_t along t are unchanged likewise: only the branch vector flips.
    }
  }
  std::sort(contacts.begin(), contacts.end(), [](const Contact& a, const Contact& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
}

namespace {
void check_array(const std::vector<double>& v, const char* name, std::size_t n,
                 const std::string& source, bool optional) {
  if (optional && v.empty()) return;
  if (v.size() != n)
    throw InputError(source, 0, name, fmt::format("{} entries", v.size()),
                     fmt::format("expected {} (one per particle)", n));
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k]))
      throw InputError(source, 0, fmt::format("{}[{}]", name, k), format_value(v[k]),
                       "must be finite");
}
}  // namespace

void validate_packing(const Packing& p, const std::string& source) {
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
    for (auto [name, v] : {std::pair{"fn", c.fn}, std::pair{"ft", c.ft},
                           std::pair{"overlap", c.overlap}, std::pair{"spring", c.spring}})
      if (!std::isfinite(v)) throw InputError(source, 0, field(name), format_value(v), "must be finite");
  }
  if (!std::isfinite(p.friction) && !std::isnan(p.friction))
    throw InputError(source, 0, "friction", format_value(p.friction), "must be finite");
}

}  // namespace jamkit::core
