// Equilibrium matrix and its rank. Signs (docs/run-file.md; derivation in docs/rigidity.md): for a
// contact (i, j) with n from i to j and t = z x n, the force on i is -fn n + ft t and on j
// +fn n - ft t; the torque on each is r ft, so the row tau/r of either disk gets +1 * ft.
//   column fn:  rows of i: (-n_x, -n_y, 0)    rows of j: (+n_x, +n_y, 0)
//   column ft:  rows of i: (+t_x, +t_y, +1)   rows of j: (-t_x, -t_y, +1)
#include "jamkit/network/rigidity.hpp"
#include "jamkit/core/timer.hpp"

#include <chrono>
#include <cmath>

#include "jamkit/core/error.hpp"

namespace jamkit::network {

const char* to_string(EquilibriumVariant v) {
  switch (v) {
    case EquilibriumVariant::frictional: return "frictional";
    case EquilibriumVariant::frictionless: return "frictionless";
    case EquilibriumVariant::mobilized: return "mobilized";
  }
  return "unknown";
}

void RigidityOptions::validate() const { rank.validate(); }

EquilibriumMatrix build_equilibrium_matrix(const core::Packing& p, const RattlerReport& rattlers,
                                           EquilibriumVariant variant, double mu, double mobilized_threshold) {
  EquilibriumMatrix m;
  m.variant = variant;
  m.rows_per_particle = variant == EquilibriumVariant::frictionless ? 2 : 3;
  const std::size_t n = p.size();
  std::vector<std::int64_t> block(n, -1);
  for (std::size_t k = 0; k < n; ++k)
    if (!rattlers.is_rattler[k]) {
      block[k] = static_cast<std::int64_t>(m.row_particle.size());
      m.row_particle.push_back(static_cast<std::int64_t>(k));
    }
  const bool can_mobilize = variant == EquilibriumVariant::mobilized && mu > 0.0 && std::isfinite(mu);
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    if (!rattlers.contact_active[c]) continue;
    const auto& ct = p.contacts[c];
    if (variant == EquilibriumVariant::frictionless) {
      m.column_contact.push_back(static_cast<std::int64_t>(c)), m.column_kind.push_back('n');
      m.column_sign.push_back(0.0), m.forces.push_back(ct.fn);
    } else if (can_mobilize && mobilization(ct.fn, ct.ft, mu) > mobilized_threshold) {
      const double s = ct.ft >= 0.0 ? 1.0 : -1.0;
      m.column_contact.push_back(static_cast<std::int64_t>(c)), m.column_kind.push_back('m');
      m.column_sign.push_back(s), m.forces.push_back(ct.fn);
    } else {
      m.column_contact.push_back(static_cast<std::int64_t>(c)), m.column_kind.push_back('n');
      m.column_sign.push_back(0.0), m.forces.push_back(ct.fn);
      m.column_contact.push_back(static_cast<std::int64_t>(c)), m.column_kind.push_back('t');
      m.column_sign.push_back(0.0), m.forces.push_back(ct.ft);
    }
  }
  const std::int64_t rpp = m.rows_per_particle;
  m.a = solvers::SparseMatrix(static_cast<std::int64_t>(m.row_particle.size()) * rpp,
                              static_cast<std::int64_t>(m.column_contact.size()));
  m.a.reserve(m.column_contact.size() * 6);
  for (std::size_t col = 0; col < m.column_contact.size(); ++col) {
    const auto& ct = p.contacts[static_cast<std::size_t>(m.column_contact[col])];
    const core::Vec2 d = p.box.minimum_image(p.x[static_cast<std::size_t>(ct.j)] - p.x[static_cast<std::size_t>(ct.i)],
                                             p.y[static_cast<std::size_t>(ct.j)] - p.y[static_cast<std::size_t>(ct.i)]);
    const double len = std::hypot(d.x, d.y);
    const double nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;  // t = z x n
    const std::int64_t ri = block[static_cast<std::size_t>(ct.i)] * rpp, rj = block[static_cast<std::size_t>(ct.j)] * rpp;
    const auto c = static_cast<std::int64_t>(col);
    // Coefficients of this column's unknown in (Fx, Fy, tau/r) of i; j gets the opposite force
    // and the same torque/r.
    double fx = 0.0, fy = 0.0, tq = 0.0;
    switch (m.column_kind[col]) {
      case 'n': fx = -nx, fy = -ny; break;
      case 't': fx = tx, fy = ty, tq = 1.0; break;
      default: {  // 'm': fn (-n + s mu t), torque/r s mu
        const double smu = m.column_sign[col] * mu;
        fx = -nx + smu * tx, fy = -ny + smu * ty, tq = smu;
      }
    }
    m.a.add(ri, c, fx), m.a.add(ri + 1, c, fy);
    m.a.add(rj, c, -fx), m.a.add(rj + 1, c, -fy);
    if (rpp == 3 && tq != 0.0) m.a.add(ri + 2, c, tq), m.a.add(rj + 2, c, tq);
  }
  return m;
}

EquilibriumMatrix build_equilibrium_matrix(const ForceNetwork& net, EquilibriumVariant variant) {
  return build_equilibrium_matrix(net.p(), net.rattlers, variant, net.friction, net.mobilized_threshold);
}

namespace {

using core::seconds_since;

VariantReport analyze_variant(const ForceNetwork& net, EquilibriumVariant v, const RigidityOptions& opt) {
  const double mu = net.friction;
  VariantReport r;
  r.variant = to_string(v);
  if (v == EquilibriumVariant::mobilized && !(mu > 0.0 && std::isfinite(mu))) {
    r.skipped_because = std::isnan(mu) ? "friction coefficient unknown (give --mu)" : "frictionless packing (mu = 0)";
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const EquilibriumMatrix m = build_equilibrium_matrix(net, v);
  r.build_s = seconds_since(t0);
  r.equations = m.a.rows();
  r.unknowns = m.a.cols();
  const std::vector<double> af = m.a.multiply(m.forces);
  const double fnorm = solvers::norm2(m.forces);
  r.residual = fnorm > 0.0 ? solvers::norm2(af) / fnorm : 0.0;
  const auto t1 = std::chrono::steady_clock::now();
  solvers::RankOptions ro = opt.rank;
  ro.null_space = false;
  const solvers::RankReport rr = solvers::compute_rank(m.a, ro);
  r.rank_s = seconds_since(t1);
  r.termination = rr.termination;
  r.tolerance_used = rr.tolerance_used;
  r.tolerance_rule = rr.tolerance_rule;
  r.computed = rr.rank >= 0;
  if (!r.computed) return r;
  r.rank = rr.rank;
  r.indeterminacy = r.unknowns - r.rank;
  r.floppy_modes_total = r.equations - r.rank;
  // Each column's Fx entries (and Fy entries) sum to zero: uniform translations of all
  // non-rattlers are always in the left null space of A (periodic box, no walls).
  r.trivial_modes = (r.equations > 0 && r.unknowns > 0) ? 2 : 0;
  r.floppy_modes = r.floppy_modes_total - r.trivial_modes;
  r.counting_estimate = r.unknowns - r.equations + r.trivial_modes;
  r.computed = true;
  return r;
}

}  // namespace

RigidityReport analyze_rigidity(const core::Packing& p, const RigidityOptions& opt, const NetworkOptions& network) {
  return analyze_rigidity(build_force_network(p, network), opt);
}

RigidityReport analyze_rigidity(const ForceNetwork& net, const RigidityOptions& opt) {
  opt.validate();
  const auto t0 = std::chrono::steady_clock::now();
  RigidityReport r;
  const double mu = net.friction;
  r.friction = mu;
  r.friction_source = net.friction_source;
  r.mobilized_threshold = net.mobilized_threshold;
  r.rank_backend = solvers::to_string(opt.rank.backend);
  r.rattler_rule = net.rattler_rule;
  r.n_particles = net.n_particles;
  r.n_rattlers = net.n_rattlers;
  r.n_nonrattlers = net.n_nonrattlers;
  r.n_contacts = net.n_contacts;
  r.n_mobilized = net.frictional ? net.n_mobilized : mu == 0.0 ? 0 : -1;
  r.z = net.z;
  r.z_iso = net.z_iso;
  r.delta_z = net.delta_z;
  r.frictional = analyze_variant(net, EquilibriumVariant::frictional, opt);
  r.frictionless = analyze_variant(net, EquilibriumVariant::frictionless, opt);
  r.mobilized = analyze_variant(net, EquilibriumVariant::mobilized, opt);
  r.total_s = seconds_since(t0);
  return r;
}

}  // namespace jamkit::network
