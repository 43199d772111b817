#include "jamkit/core/net_loads.hpp"

#include <cmath>

namespace jamkit::core {

Vec2 contact_branch(const Packing& p, const Contact& c) {
  if (c.branch_x != 0.0 || c.branch_y != 0.0) return {c.branch_x, c.branch_y};
  return p.box.minimum_image(p.x[c.j] - p.x[c.i], p.y[c.j] - p.y[c.i]);
}

NetLoads net_contact_loads(const Packing& p) {
  NetLoads l;
  l.force.assign(p.size(), Vec2{});
  l.torque.assign(p.size(), 0.0);
  l.coordination.assign(p.size(), 0);
  for (const auto& c : p.contacts) {
    const Vec2 d = contact_branch(p, c);
    const double len = std::hypot(d.x, d.y);
    if (!(len > 0.0)) continue;  // coincident centres: no direction, no force to assign
    const double nx = d.x / len, ny = d.y / len;
    const double tx = -ny, ty = nx;  // t = z x n
    // Force on i: -fn n + ft t; on j the opposite (docs/run-file.md).
    const double fx = -c.fn * nx + c.ft * tx, fy = -c.fn * ny + c.ft * ty;
    l.force[c.i].x += fx, l.force[c.i].y += fy;
    l.force[c.j].x -= fx, l.force[c.j].y -= fy;
    // Torque r * ft on both disks, same sign, each with its own radius.
    l.torque[c.i] += p.radius[c.i] * c.ft;
    l.torque[c.j] += p.radius[c.j] * c.ft;
    if (c.fn > 0.0) ++l.coordination[c.i], ++l.coordination[c.j];
  }
  return l;
}

}  // namespace jamkit::core
