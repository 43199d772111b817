// Extent of force indeterminacy: bounds on fn_k over the admissible force states, as LPs.
//
// Unknowns x = f / <fn> (the equilibrium matrix's columns: fn, ft per contact; fn only when
// mu = 0), so that Ipopt's absolute tolerances mean the same at <xi_n> = 1e-6 and 1e-2.
// Constraints (docs/rigidity.md):
//   balance      A x = 0 (of [A; stress] only a maximal independent set of rows is kept: A's
//                columns sum to zero over the Fx and over the Fy rows, so 2 rows always go);
//   stress       (1/Nc) sum_c |d_c| n_a (fn n_b - ft t_b) = same for the observed state, for
//                (a, b) = (x, x), (y, y) and the symmetric part of (x, y). The antisymmetric
//                part is sum_c |d_c| ft / V = -sum_c xi_c ft / V once torque balance holds
//                (|d| = r_i + r_j - xi), i.e. O(xi) and nearly dependent on A: left out.
//                These three rows have one entry per contact, and in Ipopt's KKT matrix a
//                dense row couples every unknown: MUMPS's ordering then fills. Since
//                sum_c f_c,a (x_j - x_i)_b = sum_p x_p,b (net force on p)_a, the row minus a
//                combination of balance rows involves only the contacts that cross the
//                periodic boundary (StressRows::boundary, O(sqrt N) entries): the same row
//                space, the same targets, the same LP;
//   Coulomb      ft - mu fn <= 0 and -ft - mu fn <= 0 (the linear form of |ft| <= mu fn);
//   bounds       fn >= 0, ft free.
#include "jamkit/network/indeterminacy.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>


#include "jamkit/core/error.hpp"
#include "jamkit/network/rattlers.hpp"
#include "jamkit/network/rigidity.hpp"
#include "jamkit/solvers/min_norm.hpp"
#include "jamkit/core/random.hpp"
#include "jamkit/core/timer.hpp"

namespace jamkit::network {

const char* to_string(StressRows s) {
  switch (s) {
    case StressRows::boundary: return "boundary";
    case StressRows::dense: return "dense";
  }
  return "unknown";
}

const char* to_string(RangeSolver s) {
  switch (s) {
    case RangeSolver::ipm: return "ipm";
    case RangeSolver::ipopt: return "ipopt";
  }
  return "unknown";
}

RangeSolver parse_range_solver(const std::string& name) {
  if (name == "ipm") return RangeSolver::ipm;
  if (name == "ipopt") return RangeSolver::ipopt;
  throw core::InputError("", 0, "range_solver", name, "must be ipm or ipopt");
}

void IndeterminacyOptions::validate() const {
  if (contacts < -1 || contacts == 0)
    throw core::InputError("", 0, "contacts", std::to_string(contacts), "must be > 0 (-1: all)");
  if (!(feasibility_tol > 0.0 && std::isfinite(feasibility_tol)))
    throw core::InputError("", 0, "feasibility_tol", core::format_value(feasibility_tol), "must be finite and > 0");
  if (threads < 0)
    throw core::InputError("", 0, "threads", std::to_string(threads), "must be >= 0 (0: all cores)");
  optimizer.validate();
  lp.validate();
  if (range_solver == RangeSolver::ipm && !coulomb_as_bounds)
    throw core::InputError("", 0, "range_solver", "ipm", "needs coulomb_as_bounds (the standard form)");
}

namespace {

using core::seconds_since;

bool solved(solvers::OptimizeStatus s) {
  return s == solvers::OptimizeStatus::optimal || s == solvers::OptimizeStatus::acceptable;
}

// ---- stage 1: the admissible set {balance, stress, Coulomb, fn >= 0} of one network ----------
//
// Unknowns x = f / <fn> in the equilibrium matrix's column order; E = [A; stress] all rows with
// targets b, only an independent subset of them in the programs (prog: (fn, ft) with Coulomb
// rows; cone: cone variables u, v >= 0 with the Coulomb rows as bounds).
struct AdmissibleSet {
  const core::Packing* p = nullptr;
  double mu = core::kNaN, scale = core::kNaN;
  bool frictional = false, cone_form = false;
  EquilibriumMatrix m;
  std::size_t nv = 0;
  std::vector<double> x_obs;             // the observed state
  solvers::SparseMatrix eq;              // E, every row
  std::vector<double> eq_target;         // b
  std::int64_t eq_rows = 0;
  solvers::CscMatrix eq_csc;
  double consistency_tol = 0.0;
  solvers::Program prog, cone;

  std::vector<double> to_forces(const std::vector<double>& z) const {  // x = T z
    std::vector<double> x(nv);
    for (std::size_t col = 0; col + 1 < nv; col += 2)
      x[col] = (z[col] + z[col + 1]) / (2.0 * mu), x[col + 1] = 0.5 * (z[col + 1] - z[col]);
    return x;
  }
  // A solution must also satisfy the dropped rows (they are combinations of the kept ones only
  // if their targets are consistent): the worst equality residual over all rows, each relative
  // to 1 + sum_k |e_rk x_k| (a dropped row is a sum of thousands of kept rows: their residuals
  // add up, ~1e-9 each for a converged LP, ~1e-5 in the sum at N = 14,200).
  bool consistent(const std::vector<double>& x) const {
    std::vector<double> ex(eq_target.size(), 0.0), mag(eq_target.size(), 0.0);
    for (std::int64_t c = 0; c < eq_csc.cols; ++c)
      for (auto k = eq_csc.col_start[static_cast<std::size_t>(c)]; k < eq_csc.col_start[static_cast<std::size_t>(c) + 1]; ++k) {
        const double v = eq_csc.value[static_cast<std::size_t>(k)] * x[static_cast<std::size_t>(c)];
        const auto row = static_cast<std::size_t>(eq_csc.row_index[static_cast<std::size_t>(k)]);
        ex[row] += v, mag[row] += std::abs(v);
      }
    double worst = 0.0;
    for (std::size_t k = 0; k < ex.size(); ++k) worst = std::max(worst, std::abs(ex[k] - eq_target[k]) / (1.0 + mag[k]));
    return worst <= consistency_tol;
  }
};

// The balance and stress rows of E and their targets; the observed stress into the report.
void add_stress_rows(AdmissibleSet& s, const IndeterminacyOptions& opt, IndeterminacyReport& r) {
  const core::Packing& p = *s.p;
  const EquilibriumMatrix& m = s.m;
  const std::size_t nv = s.nv;
  s.eq = solvers::SparseMatrix(s.eq_rows, static_cast<std::int64_t>(nv));
  s.eq.reserve(m.a.triplets().size() + 3 * nv);
  for (const auto& t : m.a.triplets()) s.eq.add(t.row, t.col, t.value);
  s.eq_target.assign(static_cast<std::size_t>(s.eq_rows), 0.0);
  double sxx = 0.0, syy = 0.0, sxy = 0.0, syx = 0.0;
  const double inv_nc = 1.0 / static_cast<double>(r.n_contacts);
  const std::int64_t srow = m.a.rows();
  for (std::size_t col = 0; col < nv; ++col) {
    const auto& ct = p.contacts[static_cast<std::size_t>(m.column_contact[col])];
    const core::Vec2 d = p.box.minimum_image(p.x[static_cast<std::size_t>(ct.j)] - p.x[static_cast<std::size_t>(ct.i)],
                                             p.y[static_cast<std::size_t>(ct.j)] - p.y[static_cast<std::size_t>(ct.i)]);
    const double len = std::hypot(d.x, d.y), nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;
    // Force on j per unit of this unknown: +n for fn, -t for ft; stress weight |d| n_b.
    const double ux = m.column_kind[col] == 'n' ? nx : -tx, uy = m.column_kind[col] == 'n' ? ny : -ty;
    const double cxx = len * ux * nx, cyy = len * uy * ny, cxy = 0.5 * len * (ux * ny + uy * nx);
    const auto c = static_cast<std::int64_t>(col);
    if (opt.stress_rows == StressRows::boundary) {
      // d = (x_j - x_i) + s with s the periodic image shift (a multiple of the box lengths, 0
      // for a contact inside the box). The row u_a d_b minus the balance rows combined with the
      // positions, sum_p x_p,b (A row F_a of p) = u_a (x_j - x_i)_b, leaves u_a s_b.
      const double dx = p.x[static_cast<std::size_t>(ct.j)] - p.x[static_cast<std::size_t>(ct.i)];
      const double dy = p.y[static_cast<std::size_t>(ct.j)] - p.y[static_cast<std::size_t>(ct.i)];
      const double sx = -p.box.lx * std::nearbyint(dx / p.box.lx), sy = -p.box.ly * std::nearbyint(dy / p.box.ly);
      const double bxx = ux * sx, byy = uy * sy, bxy = 0.5 * (ux * sy + uy * sx);
      if (bxx != 0.0) s.eq.add(srow + 0, c, bxx * inv_nc);
      if (byy != 0.0) s.eq.add(srow + 1, c, byy * inv_nc);
      if (bxy != 0.0) s.eq.add(srow + 2, c, bxy * inv_nc);
    } else {
      if (cxx != 0.0) s.eq.add(srow + 0, c, cxx * inv_nc);
      if (cyy != 0.0) s.eq.add(srow + 1, c, cyy * inv_nc);
      if (cxy != 0.0) s.eq.add(srow + 2, c, cxy * inv_nc);
    }
    sxx += cxx * m.forces[col], syy += cyy * m.forces[col];
    sxy += len * ux * ny * m.forces[col], syx += len * uy * nx * m.forces[col];
  }
  const double area = p.box.area();
  r.stress_xx = sxx / area, r.stress_yy = syy / area, r.stress_xy = sxy / area, r.stress_yx = syx / area;
  s.eq_target[static_cast<std::size_t>(srow + 0)] = sxx * inv_nc / s.scale;
  s.eq_target[static_cast<std::size_t>(srow + 1)] = syy * inv_nc / s.scale;
  s.eq_target[static_cast<std::size_t>(srow + 2)] = 0.5 * (sxy + syx) * inv_nc / s.scale;
}

// The programs over a maximal independent subset of E's rows (SPQR). Ipopt refuses more
// equalities than unknowns and struggles with dependent ones; A always has two dependent rows
// (translations) and more in degenerate packings (rings, chains). The dropped rows are checked
// after each solve (consistent), so an inconsistent target (an unattainable stress) shows up.
void build_programs(AdmissibleSet& s, const IndeterminacyOptions& opt, IndeterminacyReport& r) {
  const std::size_t nv = s.nv;
  const double mu = s.mu;
  solvers::RankOptions ro;
  ro.independent_rows = true;
  const solvers::RankReport eq_rank = solvers::compute_rank(s.eq, ro);
  const std::vector<std::int64_t>& keep = eq_rank.independent_rows;
  std::vector<std::int64_t> new_row(static_cast<std::size_t>(s.eq_rows), -1);
  for (std::size_t k = 0; k < keep.size(); ++k) new_row[static_cast<std::size_t>(keep[k])] = static_cast<std::int64_t>(k);

  // The constraint matrix G: kept equalities, then Coulomb.
  solvers::Program& prog = s.prog;
  prog.n_variables = nv;
  const auto n_keep = static_cast<std::int64_t>(keep.size());
  const std::int64_t coulomb_rows = s.frictional ? 2 * r.n_contacts : 0;
  const std::int64_t rows = n_keep + coulomb_rows;
  prog.constraints = solvers::SparseMatrix(rows, static_cast<std::int64_t>(nv));
  prog.constraints.reserve(s.eq.triplets().size() + 4 * nv);
  for (const auto& t : s.eq.triplets())
    if (new_row[static_cast<std::size_t>(t.row)] >= 0) prog.constraints.add(new_row[static_cast<std::size_t>(t.row)], t.col, t.value);
  prog.constraint_lower.assign(static_cast<std::size_t>(rows), 0.0);
  prog.constraint_upper.assign(static_cast<std::size_t>(rows), 0.0);
  for (std::size_t k = 0; k < keep.size(); ++k)
    prog.constraint_lower[k] = prog.constraint_upper[k] = s.eq_target[static_cast<std::size_t>(keep[k])];
  if (s.frictional) {
    std::int64_t row = n_keep;
    for (std::size_t col = 0; col + 1 < nv; col += 2) {  // columns come in (fn, ft) pairs
      const auto cf = static_cast<std::int64_t>(col);
      prog.constraints.add(row, cf + 1, 1.0), prog.constraints.add(row, cf, -mu);      //  ft - mu fn <= 0
      prog.constraints.add(row + 1, cf + 1, -1.0), prog.constraints.add(row + 1, cf, -mu);  // -ft - mu fn <= 0
      prog.constraint_lower[static_cast<std::size_t>(row)] = prog.constraint_lower[static_cast<std::size_t>(row + 1)] = -solvers::kInf;
      row += 2;
    }
  }
  prog.lower.assign(nv, -solvers::kInf);
  prog.upper.assign(nv, solvers::kInf);
  for (std::size_t col = 0; col < nv; ++col)
    if (s.m.column_kind[col] == 'n') prog.lower[col] = 0.0;
  r.n_equalities = n_keep;
  r.n_dropped_equalities = s.eq_rows - n_keep;
  r.n_inequalities = coulomb_rows;
  // The LPs of the ranges in cone variables (frictional, opt.coulomb_as_bounds): per contact
  // u = mu fn - ft >= 0 and v = mu fn + ft >= 0, i.e. fn = (u + v) / (2 mu), ft = (v - u) / 2.
  // A bijective linear change of unknowns, so the same LP; but the 2 Nc Coulomb rows become
  // simple bounds (fn >= 0 follows), which an interior-point method handles in its diagonal:
  // no slack rows in Ipopt's KKT system (143k -> 92k rows at N = 14,200).
  s.cone_form = s.frictional && opt.coulomb_as_bounds;
  if (s.cone_form) {
    solvers::Program& cone = s.cone;
    cone.n_variables = nv;
    cone.constraints = solvers::SparseMatrix(n_keep, static_cast<std::int64_t>(nv));
    cone.constraints.reserve(2 * s.eq.triplets().size());
    for (const auto& t : s.eq.triplets()) {
      const std::int64_t row = new_row[static_cast<std::size_t>(t.row)];
      if (row < 0) continue;
      const std::int64_t cu = t.col - t.col % 2;  // the contact's u column; v is cu + 1
      const bool is_fn = s.m.column_kind[static_cast<std::size_t>(t.col)] == 'n';
      cone.constraints.add(row, cu, is_fn ? t.value / (2.0 * mu) : -0.5 * t.value);
      cone.constraints.add(row, cu + 1, is_fn ? t.value / (2.0 * mu) : 0.5 * t.value);
    }
    cone.constraint_lower.assign(prog.constraint_lower.begin(), prog.constraint_lower.begin() + n_keep);
    cone.constraint_upper.assign(prog.constraint_upper.begin(), prog.constraint_upper.begin() + n_keep);
    cone.lower.assign(nv, 0.0);
    cone.upper.assign(nv, solvers::kInf);
  }
  s.consistency_tol = 1e3 * opt.optimizer.constraint_tol + 1e-9;
  s.eq_csc = s.eq.to_csc();
}

// ---- stage 2: the distance of the observed state to the admissible set ------------------------
//
// Not the interior-point QP alone: Ipopt keeps every inequality strictly slack, by ~sqrt(mu)
// at its final barrier parameter mu or more, and in a relaxed frictional state some contacts
// sit on the Coulomb cone (sliding: |ft| = mu fn to 1e-8) with zero multipliers in the QP, so
// its "nearest" state lies 1e-5..1e-3 inside the cone: a distance of the solver, not of the
// state (measured: 3.2e-5 against 1.2e-8 at N = 100, 1.5e-5 against 1.7e-9 at N = 1000, by an
// independent numpy projection; docs/rigidity.md). Instead, in two exact parts:
//  1. equality part: the minimum-norm dx with E dx = b - E x_obs (CHOLMOD, E = [A; stress],
//     all rows). ||dx|| is the distance to the affine set {E x = b}, which contains the
//     admissible set: a lower bound (observed_distance_equality).
//  2. inequality part: x_obs + dx can leave the cone at the contacts on it, by about ||dx||.
//     Each violated inequality becomes an equality (ft = s mu fn with s the sign of ft, or
//     fn = 0) and the projection of x_obs is redone, until none is violated (rows are only
//     added, so a few rounds): an admissible state, hence an upper bound (observed_distance).
//  Only if that fails (inconsistent equalities, no admissible point within the rounds) or
//  leaves the answer open (upper bound above feasibility_tol, lower bound below) does the QP
//  run; its solution is admissible too, and the smaller distance is reported.

// Part 2's active-set projection: the admissible point found (empty when none).
std::vector<double> project_observed(const AdmissibleSet& s, IndeterminacyReport& r) {
  const std::size_t nv = s.nv;
  const double mu = s.mu, xnorm = solvers::norm2(s.x_obs);
  constexpr double kSlack = 1e-12;  // inequality violation still admissible [<fn>]: rounding
  constexpr int kMaxRounds = 10;
  std::vector<std::pair<std::size_t, double>> working;  // (column, s): x[col+1] - s mu x[col] = 0
  std::vector<std::size_t> zero_fn;                       // columns with fn = 0
  std::vector<char> in_set(nv, 0);
  std::vector<double> xp;
  bool admissible = false;
  r.projection_rounds = 0;
  for (int round = 0; round < kMaxRounds; ++round) {
    const auto extra = static_cast<std::int64_t>(working.size() + zero_fn.size());
    solvers::SparseMatrix ew(s.eq_rows + extra, static_cast<std::int64_t>(nv));
    ew.reserve(s.eq.triplets().size() + 2 * working.size() + zero_fn.size());
    for (const auto& t : s.eq.triplets()) ew.add(t.row, t.col, t.value);
    std::int64_t row = s.eq_rows;
    for (const auto& [col, sgn] : working) {
      ew.add(row, static_cast<std::int64_t>(col) + 1, 1.0);
      ew.add(row++, static_cast<std::int64_t>(col), -sgn * mu);
    }
    for (std::size_t col : zero_fn) ew.add(row++, static_cast<std::int64_t>(col), 1.0);
    std::vector<double> rhs = ew.multiply(s.x_obs);
    for (std::size_t k = 0; k < rhs.size(); ++k)
      rhs[k] = (k < s.eq_target.size() ? s.eq_target[k] : 0.0) - rhs[k];
    const solvers::MinNormReport c = solvers::solve_min_norm(ew, rhs, {});
    ++r.projection_rounds;
    if (c.termination != "ok") break;
    xp = s.x_obs;
    for (std::size_t k = 0; k < nv; ++k) xp[k] += c.x[k];
    if (round == 0) r.observed_distance_equality = solvers::norm2(c.x) / xnorm;
    if (!s.consistent(xp)) break;  // the observed stress is not attainable by balanced forces
    bool added = false;
    for (std::size_t col = 0; col < nv; ++col) {
      if (s.m.column_kind[col] != 'n' || in_set[col]) continue;
      const double fn = xp[col], ft = s.frictional ? xp[col + 1] : 0.0;
      if (s.frictional && std::abs(ft) - mu * fn > kSlack) {
        working.emplace_back(col, ft >= 0.0 ? 1.0 : -1.0), in_set[col] = 1, added = true;
      } else if (fn < -kSlack) {
        zero_fn.push_back(col), in_set[col] = 1, added = true;
      }
    }
    if (!added) {
      admissible = true;
      break;
    }
  }
  r.projection_added = static_cast<std::int64_t>(working.size() + zero_fn.size());
  return admissible ? xp : std::vector<double>{};
}

void observed_distance(const AdmissibleSet& s, const IndeterminacyOptions& opt, const solvers::WarmStart& start,
                       IndeterminacyReport& r) {
  const std::size_t nv = s.nv;
  const double xnorm = solvers::norm2(s.x_obs);
  const auto t1 = core::Clock::now();
  const std::vector<double> xp = project_observed(s, r);
  const bool admissible = !xp.empty();
  r.projection_s = seconds_since(t1);
  if (admissible) {
    std::vector<double> diff(nv);
    for (std::size_t c = 0; c < nv; ++c) diff[c] = xp[c] - s.x_obs[c];
    r.observed_distance = solvers::norm2(diff) / xnorm;
    r.distance_method = "projection";
    r.distance_status = solvers::to_string(solvers::OptimizeStatus::not_run);
  }
  const bool open = !admissible || (r.observed_distance > opt.feasibility_tol &&
                                    !(r.observed_distance_equality > opt.feasibility_tol));
  if (open) {
    solvers::Program qp = s.prog;
    qp.quadratic_diagonal.assign(nv, 1.0);
    qp.linear.resize(nv);
    for (std::size_t c = 0; c < nv; ++c) qp.linear[c] = -s.x_obs[c];
    solvers::OptimizeReport d = solvers::optimize(qp, opt.optimizer, &start);
    if (solved(d.status) && !s.consistent(d.x)) d.status = solvers::OptimizeStatus::infeasible;
    r.distance_status = solvers::to_string(d.status);
    r.admissible_set_empty = !admissible && d.status == solvers::OptimizeStatus::infeasible;
    if (solved(d.status)) {
      std::vector<double> diff(nv);
      for (std::size_t c = 0; c < nv; ++c) diff[c] = d.x[c] - s.x_obs[c];
      const double dq = solvers::norm2(diff) / xnorm;
      if (!(r.observed_distance <= dq)) r.observed_distance = dq, r.distance_method = "qp";
    }
  }
  r.observed_feasible = r.observed_distance <= opt.feasibility_tol;
  r.distance_s = seconds_since(t1);
}

// ---- stage 3: the per-contact ranges ---------------------------------------------------------

// The fn columns of a seeded sample of the active contacts (all with contacts = -1), sorted:
// partial Fisher-Yates with core::SplitMix64's unbiased bounded draw.
std::vector<std::size_t> sample_contacts(const EquilibriumMatrix& m, const IndeterminacyOptions& opt) {
  std::vector<std::size_t> sample;  // the fn column of each active contact, canonical order
  for (std::size_t col = 0; col < m.column_kind.size(); ++col)
    if (m.column_kind[col] == 'n') sample.push_back(col);
  if (!opt.contact_list.empty()) {  // exactly the contacts asked for
    std::vector<std::size_t> chosen;
    for (const std::int64_t c : opt.contact_list) {
      const auto it = std::find_if(sample.begin(), sample.end(),
                                   [&](std::size_t col) { return m.column_contact[col] == c; });
      if (it == sample.end())
        throw core::InputError("", 0, "contacts", std::to_string(c),
                               "not an active contact of the network (out of range, a rattler's, or without force)");
      if (std::find(chosen.begin(), chosen.end(), *it) != chosen.end())
        throw core::InputError("", 0, "contacts", std::to_string(c), "listed twice");
      chosen.push_back(*it);
    }
    std::sort(chosen.begin(), chosen.end());
    return chosen;
  }
  if (opt.contacts > 0 && static_cast<std::size_t>(opt.contacts) < sample.size()) {
    core::SplitMix64 rng{opt.seed};
    const std::size_t want = static_cast<std::size_t>(opt.contacts);
    for (std::size_t k = 0; k < want; ++k) {
      const std::size_t pick = k + static_cast<std::size_t>(rng.bounded(sample.size() - k));
      std::swap(sample[k], sample[pick]);
    }
    sample.resize(want);
    std::sort(sample.begin(), sample.end());
  }
  return sample;
}

// One contact's range: the min and the max LP, by `lps` (ipm) or Ipopt (lps null). Every LP is
// solved cold by default, so a range does not depend on the thread that solved it nor on the order.
struct RangeContext {
  const AdmissibleSet& s;
  const IndeterminacyOptions& opt;
  const solvers::WarmStart& start;       // the observed state
  solvers::WarmStart cone_start;         // the same in cone variables
  std::vector<solvers::WarmStart> previous = std::vector<solvers::WarmStart>(2);  // Ipopt warm starts
  solvers::Program* ipopt_program = nullptr;  // the program Ipopt solves (only c changes)
};

std::int64_t solve_range(RangeContext& ctx, std::size_t col, double mean_fn, ContactRange& cr, solvers::LpSolver* lps) {
  const AdmissibleSet& s = ctx.s;
  const std::size_t nv = s.nv;
  const auto t3 = core::Clock::now();
  std::int64_t iterations = 0;
  cr.contact = s.m.column_contact[col];
  const auto& ct = s.p->contacts[static_cast<std::size_t>(cr.contact)];
  cr.i = ct.i, cr.j = ct.j;
  cr.fn_observed = ct.fn;
  cr.weak = ct.fn <= mean_fn;
  std::vector<double> c(nv, 0.0);
  for (int sense = 0; sense < 2; ++sense) {  // 0: min fn_k, 1: max fn_k (min -fn_k)
    if (s.cone_form) c[col] = c[col + 1] = (sense == 0 ? 1.0 : -1.0) / (2.0 * s.mu);
    else c[col] = sense == 0 ? 1.0 : -1.0;
    solvers::OptimizeReport o;
    if (lps) {
      solvers::LpReport l = lps->solve(c);
      o.status = l.status, o.iterations = l.iterations, o.x = std::move(l.x);
    } else {
      solvers::Program& lp = *ctx.ipopt_program;
      lp.linear = c;
      auto& prev = ctx.previous[static_cast<std::size_t>(sense)];
      const solvers::WarmStart& ws = prev.x.empty() ? (s.cone_form ? ctx.cone_start : ctx.start) : prev;
      o = solvers::optimize(lp, ctx.opt.optimizer, &ws);
      if (solved(o.status) && ctx.opt.optimizer.warm_start) prev = o.warm_start();
    }
    const std::vector<double> xs = s.cone_form && o.x.size() == nv ? s.to_forces(o.x) : o.x;
    // An optimum that misses a dropped row: the stress is unattainable (infeasible). An
    // iterate the solver only called acceptable (stalled short of tol) that misses a row
    // is a solver failure, not a property of the packing.
    if (solved(o.status) && !s.consistent(xs))
      o.status = o.status == solvers::OptimizeStatus::acceptable ? solvers::OptimizeStatus::failed
                                                                 : solvers::OptimizeStatus::infeasible;
    iterations += std::max<std::int64_t>(o.iterations, 0);
    const double value = solved(o.status) ? xs[col] * s.scale : core::kNaN;
    if (sense == 0) cr.fn_min = value, cr.status_min = solvers::to_string(o.status), cr.iterations_min = o.iterations;
    else cr.fn_max = value, cr.status_max = solvers::to_string(o.status), cr.iterations_max = o.iterations;
  }
  cr.relative_min = cr.fn_min / cr.fn_observed;
  cr.relative_max = cr.fn_max / cr.fn_observed;
  cr.relative_width = (cr.fn_max - cr.fn_min) / cr.fn_observed;
  cr.seconds = seconds_since(t3);
  return iterations;
}

// The ranges of the sampled contacts: ipm in parallel through solvers::for_each_lp (one
// LpSolver per thread), Ipopt serially.
void solve_ranges(AdmissibleSet& s, const std::vector<std::size_t>& sample, const IndeterminacyOptions& opt,
                  const solvers::WarmStart& start, IndeterminacyReport& r,
                  const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto t2 = core::Clock::now();
  r.n_failed = 0;
  r.total_iterations = 0;
  RangeContext ctx{s, opt, start, {}};
  if (s.cone_form) {
    ctx.cone_start.x.resize(s.nv);
    for (std::size_t col = 0; col + 1 < s.nv; col += 2)
      ctx.cone_start.x[col] = s.mu * s.x_obs[col] - s.x_obs[col + 1],
      ctx.cone_start.x[col + 1] = s.mu * s.x_obs[col] + s.x_obs[col + 1];
  }
  ctx.ipopt_program = s.cone_form ? &s.cone : &s.prog;
  r.ranges.assign(sample.size(), ContactRange{});
  std::vector<std::int64_t> iterations(sample.size(), 0);
  std::size_t done = 0;
  auto report_progress = [&] {
    ++done;
    if (progress) progress(done, sample.size());
  };
  if (r.admissible_set_empty) {
    for (std::size_t q = 0; q < sample.size(); ++q) {
      ContactRange& cr = r.ranges[q];
      cr.contact = s.m.column_contact[sample[q]];
      const auto& ct = s.p->contacts[static_cast<std::size_t>(cr.contact)];
      cr.i = ct.i, cr.j = ct.j, cr.fn_observed = ct.fn, cr.weak = ct.fn <= r.mean_fn;
      cr.status_min = cr.status_max = "skipped: admissible set empty";
      cr.seconds = 0.0;
      report_progress();
    }
    r.threads = 1;
  } else if (opt.range_solver == RangeSolver::ipm && !sample.empty()) {
    // The standard form: cone variables (frictional) or fn >= 0 and equalities (frictionless).
    const solvers::Program& std_form = s.cone_form ? s.cone : s.prog;
    const solvers::ParallelLpReport pr = solvers::for_each_lp(
        std_form.constraints, std_form.constraint_lower, opt.lp, sample.size(), opt.threads,
        [&](std::size_t q, solvers::LpSolver& lps) { iterations[q] = solve_range(ctx, sample[q], r.mean_fn, r.ranges[q], &lps); },
        report_progress);
    r.threads = pr.threads;
    r.analyse_s = pr.analyse_s;
  } else {
    r.threads = 1;
    for (std::size_t q = 0; q < sample.size(); ++q) {
      iterations[q] = solve_range(ctx, sample[q], r.mean_fn, r.ranges[q], nullptr);
      report_progress();
    }
  }
  for (std::size_t q = 0; q < sample.size(); ++q) {
    r.total_iterations += iterations[q];
    if (std::isnan(r.ranges[q].fn_min) || std::isnan(r.ranges[q].fn_max)) ++r.n_failed;
  }
  r.ranges_s = seconds_since(t2);
  r.mean_range_s = sample.empty() ? core::kNaN : r.ranges_s / static_cast<double>(sample.size());
}

WidthStatistics statistics(std::vector<double> w) {  // two passes for the variance
  WidthStatistics st;
  st.n = static_cast<std::int64_t>(w.size());
  if (w.empty()) return st;
  const double n = static_cast<double>(w.size());
  st.mean = 0.0;
  for (double v : w) st.mean += v;
  st.mean /= n;
  if (w.size() >= 2) {
    double ss = 0.0;
    for (double v : w) ss += (v - st.mean) * (v - st.mean);
    st.standard_error = std::sqrt(ss / (n - 1.0) / n);
  }
  const std::size_t h = w.size() / 2;
  std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(h), w.end());
  st.median = w[h];
  if (w.size() % 2 == 0) st.median = 0.5 * (st.median + *std::max_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(h)));
  return st;
}

// Width statistics (weak, strong, all): relative to each contact's fn and in units of <fn>.
void width_statistics(IndeterminacyReport& r) {
  std::array<std::vector<double>, 3> rel, abs;
  for (const auto& cr : r.ranges) {
    if (std::isnan(cr.relative_width)) continue;
    for (int g : {cr.weak ? 0 : 1, 2}) {
      rel[static_cast<std::size_t>(g)].push_back(cr.relative_width);
      abs[static_cast<std::size_t>(g)].push_back((cr.fn_max - cr.fn_min) / r.mean_fn);
    }
  }
  for (std::size_t g = 0; g < 3; ++g) {
    r.relative_width_stats[g] = statistics(rel[g]);
    r.width_stats[g] = statistics(abs[g]);
  }
  r.n_weak = r.relative_width_stats[0].n, r.n_strong = r.relative_width_stats[1].n;
  r.mean_relative_width_weak = r.relative_width_stats[0].mean;
  r.mean_relative_width_strong = r.relative_width_stats[1].mean;
  r.mean_relative_width = r.relative_width_stats[2].mean;
}

}  // namespace

IndeterminacyReport analyze_indeterminacy(const core::Packing& p, const IndeterminacyOptions& opt,
                                          const NetworkOptions& network,
                                          const std::function<void(std::size_t, std::size_t)>& progress) {
  return analyze_indeterminacy(build_force_network(p, network), opt, progress);
}

IndeterminacyReport analyze_indeterminacy(const ForceNetwork& net, const IndeterminacyOptions& opt,
                                          const std::function<void(std::size_t, std::size_t)>& progress) {
  opt.validate();
  if (!net.friction_known())
    throw core::InputError("", 0, "friction", "nan", "unknown for this packing: give --mu");
  const auto t0 = core::Clock::now();
  IndeterminacyReport r;
  const double mu = net.friction;
  r.friction = mu;
  r.friction_source = net.friction_source;
  r.seed = opt.seed;
  r.n_requested = opt.contacts;
  r.range_solver = to_string(opt.range_solver);
  if (opt.range_solver == RangeSolver::ipm) r.lp_factor = solvers::to_string(opt.lp.backend);
  r.optimizer_tol = opt.range_solver == RangeSolver::ipm ? opt.lp.tol : opt.optimizer.tol;
  r.warm_start = opt.optimizer.warm_start;
  r.rattler_rule = net.rattler_rule;
  r.n_particles = net.n_particles;
  r.n_nonrattlers = net.n_nonrattlers;
  r.n_contacts = net.n_contacts;
  r.mean_fn = net.mean_fn;

  // ---- stage 1: the admissible set ----
  AdmissibleSet s;
  s.p = &net.p();
  s.mu = mu;
  s.frictional = mu > 0.0;
  s.m = build_equilibrium_matrix(net, s.frictional ? EquilibriumVariant::frictional : EquilibriumVariant::frictionless);
  s.nv = s.m.column_contact.size();
  r.n_variables = static_cast<std::int64_t>(s.nv);
  {
    const double fnorm = solvers::norm2(s.m.forces);
    r.observed_residual = fnorm > 0.0 ? solvers::norm2(s.m.a.multiply(s.m.forces)) / fnorm : 0.0;
  }
  if (r.n_contacts <= 0) {  // nothing bears force (rattlers only): no program to solve
    r.n_sampled = 0, r.n_failed = 0, r.n_weak = 0, r.n_strong = 0;
    r.total_s = seconds_since(t0);
    return r;
  }
  s.scale = r.mean_fn;
  s.x_obs.resize(s.nv);
  for (std::size_t c = 0; c < s.nv; ++c) s.x_obs[c] = s.m.forces[c] / s.scale;
  s.eq_rows = s.m.a.rows() + 3;
  add_stress_rows(s, opt, r);
  build_programs(s, opt, r);
  r.observed_coulomb_excess = 0.0;
  if (s.frictional)
    for (std::size_t col = 0; col + 1 < s.nv; col += 2)
      r.observed_coulomb_excess = std::max(r.observed_coulomb_excess,
                                           (std::abs(s.m.forces[col + 1]) - mu * s.m.forces[col]) / s.scale);
  r.build_s = seconds_since(t0);

  // ---- stage 2: the distance of the observed state ----
  const solvers::WarmStart start{s.x_obs, {}, {}, {}};
  if (opt.distance) observed_distance(s, opt, start, r);
  else r.observed_feasible = r.observed_residual <= opt.feasibility_tol && r.observed_coulomb_excess <= opt.feasibility_tol;

  // ---- stage 3: the per-contact ranges ----
  const std::vector<std::size_t> sample = sample_contacts(s.m, opt);
  r.n_sampled = static_cast<std::int64_t>(sample.size());
  solve_ranges(s, sample, opt, start, r, progress);
  width_statistics(r);
  r.total_s = seconds_since(t0);
  return r;
}

}  // namespace jamkit::network
