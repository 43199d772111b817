// Stress and fabric tensors (docs/analysis.md, "Stress and fabric"). Signs as in
// docs/rigidity.md: n from i to j, t = z x n, force on i = -fn n + ft t, so the force on j is
// F = fn n - ft t and d . F = |d| fn > 0 for a repulsive contact.
#include "jamkit/network/stress.hpp"

#include <cmath>

namespace jamkit::network {

StressFabric stress_fabric(const ForceNetwork& net) {
  const core::Packing& p = net.p();
  StressFabric s;
  const double area = p.box.lx * p.box.ly;
  double sxx = 0.0, sxy = 0.0, syx = 0.0, syy = 0.0;
  for (const auto& c : p.contacts) {
    const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
    const core::Vec2 d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
    const double len = std::hypot(d.x, d.y);
    if (!(len > 0.0)) continue;  // coincident centres: no direction (validate_packing rejects them)
    const double nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;
    const double fx = c.fn * nx - c.ft * tx, fy = c.fn * ny - c.ft * ty;  // force on j
    sxx += d.x * fx, sxy += d.x * fy, syx += d.y * fx, syy += d.y * fy;
  }
  s.n_stress_contacts = static_cast<std::int64_t>(p.contacts.size());
  if (area > 0.0) {
    s.xx = sxx / area, s.xy = sxy / area, s.yx = syx / area, s.yy = syy / area;
    s.pressure = 0.5 * (s.xx + s.yy);
    const double dev = 0.5 * (s.xx - s.yy), sym = 0.5 * (s.xy + s.yx);
    s.shear_stress = std::hypot(dev, sym);
  }
  if (!net.contacts.empty()) {
    double rxx = 0.0, rxy = 0.0, ryy = 0.0;
    for (std::size_t k : net.contacts) {
      const auto& c = p.contacts[k];
      const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
      const core::Vec2 d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
      const double len = std::hypot(d.x, d.y);
      const double nx = d.x / len, ny = d.y / len;
      rxx += nx * nx, rxy += nx * ny, ryy += ny * ny;
    }
    const double nc = static_cast<double>(net.contacts.size());
    s.fabric_xx = rxx / nc, s.fabric_xy = rxy / nc, s.fabric_yy = ryy / nc;
    // Eigenvalues (tr +- sqrt((xx - yy)^2 + 4 xy^2)) / 2.
    s.fabric_anisotropy = 2.0 * std::hypot(s.fabric_xx - s.fabric_yy, 2.0 * s.fabric_xy);
    s.fabric_angle = 0.5 * std::atan2(2.0 * s.fabric_xy, s.fabric_xx - s.fabric_yy);
  }
  return s;
}

}  // namespace jamkit::network
