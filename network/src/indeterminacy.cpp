// Extent of force indeterminacy: bounds on fn_k over the admissible force states, as LPs.
//
// Unknowns x = f / <fn> (the equilibrium matrix's columns: fn, ft per contact; fn only when
// mu = 0), so that Ipopt's absolute tolerances mean the same at <xi_n> = 1e-6 and 1e-2.
// Constraints (docs/rigidity.md):
//   balance      A x = 0, without the Fx and Fy rows of one disk: the columns of A sum to zero
//                over all Fx rows and over all Fy rows, so those two rows are implied;
//   stress       (1/Nc) sum_c |d_c| n_a (fn n_b - ft t_b) = same for the observed state, for
//                (a, b) = (x, x), (y, y) and the symmetric part of (x, y). The antisymmetric
//                part is sum_c |d_c| ft / V = -sum_c xi_c ft / V once torque balance holds
//                (|d| = r_i + r_j - xi), i.e. O(xi) and nearly dependent on A: left out;
//   Coulomb      ft - mu fn <= 0 and -ft - mu fn <= 0 (the linear form of |ft| <= mu fn);
//   bounds       fn >= 0, ft free.
#include "jamkit/network/indeterminacy.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "jamkit/core/error.hpp"
#include "jamkit/network/rattlers.hpp"
#include "jamkit/network/rigidity.hpp"

namespace jamkit::network {

void IndeterminacyOptions::validate() const {
  if (contacts < -1 || contacts == 0)
    throw core::InputError("", 0, "contacts", std::to_string(contacts), "must be > 0 (-1: all)");
  if (!std::isnan(friction) && !(friction >= 0.0 && std::isfinite(friction)))
    throw core::InputError("", 0, "friction", core::format_value(friction), "must be finite and >= 0");
  if (!(feasibility_tol > 0.0 && std::isfinite(feasibility_tol)))
    throw core::InputError("", 0, "feasibility_tol", core::format_value(feasibility_tol), "must be finite and > 0");
  if (rattler_min_contacts < -1)
    throw core::InputError("", 0, "rattler_min_contacts", std::to_string(rattler_min_contacts), "must be >= 0 (-1: default)");
  optimizer.validate();
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// splitmix64 (Steele, Lea, Flood 2014): the same stream on every platform.
std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

bool solved(solvers::OptimizeStatus s) {
  return s == solvers::OptimizeStatus::optimal || s == solvers::OptimizeStatus::acceptable;
}

}  // namespace

IndeterminacyReport analyze_indeterminacy(const core::Packing& p, const IndeterminacyOptions& opt,
                                          const std::function<void(std::size_t, std::size_t)>& progress) {
  opt.validate();
  const auto t0 = std::chrono::steady_clock::now();
  IndeterminacyReport r;
  const double mu = std::isnan(opt.friction) ? p.friction : opt.friction;
  if (std::isnan(mu))
    throw core::InputError("", 0, "friction", "nan", "unknown for this packing: give --mu");
  r.friction = mu;
  r.seed = opt.seed;
  r.n_requested = opt.contacts;
  r.optimizer_tol = opt.optimizer.tol;
  r.warm_start = opt.optimizer.warm_start;
  RattlerOptions ropt = default_rattler_options(mu);
  if (opt.rattler_min_contacts >= 0) ropt.min_contacts = opt.rattler_min_contacts;
  r.rattler_rule = ropt.rule();
  const RattlerReport rat = find_rattlers(p, ropt);
  r.n_particles = static_cast<std::int64_t>(p.size());
  r.n_nonrattlers = r.n_particles - rat.n_rattlers;
  r.n_contacts = rat.n_active_contacts;
  {
    double s = 0.0;
    std::int64_t k = 0;
    for (const auto& c : p.contacts)
      if (c.fn > 0.0) s += c.fn, ++k;
    r.mean_fn = k > 0 ? s / static_cast<double>(k) : core::kNaN;
  }
  const bool frictional = mu > 0.0;
  const EquilibriumMatrix m = build_equilibrium_matrix(
      p, rat, frictional ? EquilibriumVariant::frictional : EquilibriumVariant::frictionless);
  const std::size_t nv = m.column_contact.size();
  r.n_variables = static_cast<std::int64_t>(nv);
  {
    const double fnorm = solvers::norm2(m.forces);
    r.observed_residual = fnorm > 0.0 ? solvers::norm2(m.a.multiply(m.forces)) / fnorm : 0.0;
  }
  if (r.n_contacts <= 0) {  // nothing bears force (rattlers only): no program to solve
    r.n_sampled = 0, r.n_failed = 0, r.n_weak = 0, r.n_strong = 0;
    r.total_s = seconds_since(t0);
    return r;
  }
  const double scale = r.mean_fn;
  std::vector<double> x_obs(nv);
  for (std::size_t c = 0; c < nv; ++c) x_obs[c] = m.forces[c] / scale;

  // --- the constraint matrix G -------------------------------------------------------------
  solvers::Program prog;
  prog.n_variables = nv;
  const std::int64_t balance_rows = m.a.rows() - 2;
  const std::int64_t n_active = r.n_contacts;
  const std::int64_t coulomb_rows = frictional ? 2 * n_active : 0;
  const std::int64_t rows = balance_rows + 3 + coulomb_rows;
  prog.constraints = solvers::SparseMatrix(rows, static_cast<std::int64_t>(nv));
  prog.constraints.reserve(m.a.triplets().size() + 6 * nv);
  const std::int64_t last_block_row = m.a.rows() - m.rows_per_particle;  // Fx of the last disk
  for (const auto& t : m.a.triplets()) {
    if (t.row == last_block_row || t.row == last_block_row + 1) continue;
    const std::int64_t row = t.row < last_block_row ? t.row : t.row - 2;
    prog.constraints.add(row, t.col, t.value);
  }
  // Stress rows, and the observed stress (in physical units for the report).
  double sxx = 0.0, syy = 0.0, sxy = 0.0, syx = 0.0;
  const double inv_nc = 1.0 / static_cast<double>(n_active);
  std::int64_t coulomb = 0;
  for (std::size_t col = 0; col < nv; ++col) {
    const auto& ct = p.contacts[static_cast<std::size_t>(m.column_contact[col])];
    const core::Vec2 d = p.box.minimum_image(p.x[static_cast<std::size_t>(ct.j)] - p.x[static_cast<std::size_t>(ct.i)],
                                             p.y[static_cast<std::size_t>(ct.j)] - p.y[static_cast<std::size_t>(ct.i)]);
    const double len = std::hypot(d.x, d.y), nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;
    // Force on j per unit of this unknown: +n for fn, -t for ft; stress weight |d| n_b.
    const double ux = m.column_kind[col] == 'n' ? nx : -tx, uy = m.column_kind[col] == 'n' ? ny : -ty;
    const double cxx = len * ux * nx, cyy = len * uy * ny, cxy = 0.5 * len * (ux * ny + uy * nx);
    prog.constraints.add(balance_rows + 0, static_cast<std::int64_t>(col), cxx * inv_nc);
    prog.constraints.add(balance_rows + 1, static_cast<std::int64_t>(col), cyy * inv_nc);
    prog.constraints.add(balance_rows + 2, static_cast<std::int64_t>(col), cxy * inv_nc);
    sxx += cxx * m.forces[col], syy += cyy * m.forces[col];
    sxy += len * ux * ny * m.forces[col], syx += len * uy * nx * m.forces[col];
    if (frictional && m.column_kind[col] == 'n') {
      // Columns come in (fn, ft) pairs: col is fn, col + 1 is ft.
      const auto cf = static_cast<std::int64_t>(col);
      prog.constraints.add(balance_rows + 3 + coulomb, cf + 1, 1.0);
      prog.constraints.add(balance_rows + 3 + coulomb, cf, -mu);
      prog.constraints.add(balance_rows + 4 + coulomb, cf + 1, -1.0);
      prog.constraints.add(balance_rows + 4 + coulomb, cf, -mu);
      coulomb += 2;
    }
  }
  const double area = p.box.area();
  r.stress_xx = sxx / area, r.stress_yy = syy / area, r.stress_xy = sxy / area, r.stress_yx = syx / area;
  prog.constraint_lower.assign(static_cast<std::size_t>(rows), 0.0);
  prog.constraint_upper.assign(static_cast<std::size_t>(rows), 0.0);
  const double target[3] = {sxx * inv_nc / scale, syy * inv_nc / scale, 0.5 * (sxy + syx) * inv_nc / scale};
  for (int k = 0; k < 3; ++k)
    prog.constraint_lower[static_cast<std::size_t>(balance_rows + k)] =
        prog.constraint_upper[static_cast<std::size_t>(balance_rows + k)] = target[k];
  for (std::int64_t k = 0; k < coulomb_rows; ++k)
    prog.constraint_lower[static_cast<std::size_t>(balance_rows + 3 + k)] = -solvers::kInf;
  prog.lower.assign(nv, -solvers::kInf);
  prog.upper.assign(nv, solvers::kInf);
  for (std::size_t col = 0; col < nv; ++col)
    if (m.column_kind[col] == 'n') prog.lower[col] = 0.0;
  r.n_equalities = balance_rows + 3;
  r.n_inequalities = coulomb_rows;
  r.observed_coulomb_excess = 0.0;
  if (frictional)
    for (std::size_t col = 0; col + 1 < nv; col += 2)
      r.observed_coulomb_excess = std::max(r.observed_coulomb_excess,
                                           (std::abs(m.forces[col + 1]) - mu * m.forces[col]) / scale);
  r.build_s = seconds_since(t0);

  // --- distance of the observed state: min 1/2 |x - x_obs|^2 over the admissible set --------
  solvers::WarmStart start{x_obs, {}, {}, {}};
  if (opt.distance) {
    const auto t1 = std::chrono::steady_clock::now();
    solvers::Program qp = prog;
    qp.quadratic_diagonal.assign(nv, 1.0);
    qp.linear.resize(nv);
    for (std::size_t c = 0; c < nv; ++c) qp.linear[c] = -x_obs[c];
    const solvers::OptimizeReport d = solvers::optimize(qp, opt.optimizer, &start);
    r.distance_status = solvers::to_string(d.status);
    r.admissible_set_empty = d.status == solvers::OptimizeStatus::infeasible;
    if (solved(d.status)) {
      std::vector<double> diff(nv);
      for (std::size_t c = 0; c < nv; ++c) diff[c] = d.x[c] - x_obs[c];
      r.observed_distance = solvers::norm2(diff) / solvers::norm2(x_obs);
      r.observed_feasible = r.observed_distance <= opt.feasibility_tol;
    }
    r.distance_s = seconds_since(t1);
  } else {
    r.observed_feasible = r.observed_residual <= opt.feasibility_tol && r.observed_coulomb_excess <= opt.feasibility_tol;
  }

  // --- the sample of contacts ---------------------------------------------------------------
  std::vector<std::size_t> fn_columns;  // the fn column of each active contact, canonical order
  for (std::size_t col = 0; col < nv; ++col)
    if (m.column_kind[col] == 'n') fn_columns.push_back(col);
  std::vector<std::size_t> sample = fn_columns;
  if (opt.contacts > 0 && static_cast<std::size_t>(opt.contacts) < sample.size()) {
    std::uint64_t state = opt.seed;
    const std::size_t want = static_cast<std::size_t>(opt.contacts);
    for (std::size_t k = 0; k < want; ++k) {  // partial Fisher-Yates
      const std::size_t left = sample.size() - k;
      const std::size_t pick = k + static_cast<std::size_t>(splitmix64(state) % left);
      std::swap(sample[k], sample[pick]);
    }
    sample.resize(want);
    std::sort(sample.begin(), sample.end());
  }
  r.n_sampled = static_cast<std::int64_t>(sample.size());

  const auto t2 = std::chrono::steady_clock::now();
  r.n_failed = 0;
  r.total_iterations = 0;
  std::vector<solvers::WarmStart> previous(2);  // last solution of the min and of the max LP
  for (std::size_t q = 0; q < sample.size(); ++q) {
    const std::size_t col = sample[q];
    const auto t3 = std::chrono::steady_clock::now();
    ContactRange cr;
    cr.contact = m.column_contact[col];
    const auto& ct = p.contacts[static_cast<std::size_t>(cr.contact)];
    cr.i = ct.i, cr.j = ct.j;
    cr.fn_observed = ct.fn;
    cr.weak = ct.fn <= r.mean_fn;
    if (r.admissible_set_empty) {
      cr.status_min = cr.status_max = "skipped: admissible set empty";
      ++r.n_failed;
    } else {
      for (int sense = 0; sense < 2; ++sense) {  // 0: min fn_k, 1: max fn_k (min -fn_k)
        solvers::Program& lp = prog;  // same constraints every time: only c changes
        lp.linear.assign(nv, 0.0);
        lp.linear[col] = sense == 0 ? 1.0 : -1.0;
        const solvers::WarmStart& ws = previous[static_cast<std::size_t>(sense)].x.empty()
                                           ? start : previous[static_cast<std::size_t>(sense)];
        const solvers::OptimizeReport o = solvers::optimize(lp, opt.optimizer, &ws);
        r.total_iterations += std::max<std::int64_t>(o.iterations, 0);
        const double value = solved(o.status) ? o.x[col] * scale : core::kNaN;
        if (sense == 0) cr.fn_min = value, cr.status_min = solvers::to_string(o.status), cr.iterations_min = o.iterations;
        else cr.fn_max = value, cr.status_max = solvers::to_string(o.status), cr.iterations_max = o.iterations;
        if (solved(o.status) && opt.optimizer.warm_start) previous[static_cast<std::size_t>(sense)] = o.warm_start();
      }
      if (std::isnan(cr.fn_min) || std::isnan(cr.fn_max)) ++r.n_failed;
      cr.relative_min = cr.fn_min / cr.fn_observed;
      cr.relative_max = cr.fn_max / cr.fn_observed;
      cr.relative_width = (cr.fn_max - cr.fn_min) / cr.fn_observed;
    }
    cr.seconds = seconds_since(t3);
    r.ranges.push_back(cr);
    if (progress) progress(q + 1, sample.size());
  }
  r.ranges_s = seconds_since(t2);
  r.mean_range_s = sample.empty() ? core::kNaN : r.ranges_s / static_cast<double>(sample.size());
  double ww = 0.0, ws = 0.0;
  r.n_weak = 0, r.n_strong = 0;
  for (const auto& cr : r.ranges) {
    if (std::isnan(cr.relative_width)) continue;
    if (cr.weak) ww += cr.relative_width, ++r.n_weak;
    else ws += cr.relative_width, ++r.n_strong;
  }
  if (r.n_weak > 0) r.mean_relative_width_weak = ww / static_cast<double>(r.n_weak);
  if (r.n_strong > 0) r.mean_relative_width_strong = ws / static_cast<double>(r.n_strong);
  if (r.n_weak + r.n_strong > 0) r.mean_relative_width = (ww + ws) / static_cast<double>(r.n_weak + r.n_strong);
  r.total_s = seconds_since(t0);
  return r;
}

}  // namespace jamkit::network
