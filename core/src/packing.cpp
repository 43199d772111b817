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

}  // namespace jamkit::core
