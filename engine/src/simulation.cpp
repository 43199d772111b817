#include "jamkit/engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/engine/contact_laws.hpp"

namespace jamkit::engine {

namespace {

// Reductions run over fixed blocks of this many pairs (or particles) and the block results
// are combined serially in block order: the result does not depend on the thread count.
constexpr std::size_t kBlock = 1024;
// Below this many particles (pairs) a loop runs serially: a parallel region costs more.
constexpr std::size_t kParallelMin = 4096;

std::uint64_t pair_key(std::int32_t a, std::int32_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

}  // namespace

void SimulationOptions::validate() const {
  if (!(skin > 0.0) || !std::isfinite(skin))
    throw core::InputError("", 0, "skin", core::format_value(skin), "must be finite and > 0");
}

// The force loop, one instantiation per composed law. Each pair writes only its own slots
// (force on i, ft, history), so the loop is parallel without atomics; per-particle sums are
// gathered afterwards in the fixed incidence order.
template <class Law>
void pair_forces(Simulation& s, const Law& law, double dt) {
  const std::size_t np = s.pi_.size();
  const std::size_t nb = (np + kBlock - 1) / kBlock;
  const double* x = s.x.data();
  const double* y = s.y.data();
  const double* vx = s.vx.data();
  const double* vy = s.vy.data();
  const double* om = s.omega.data();
  const double* r = s.radius.data();
  const double* im = s.inv_mass.data();
  const std::int32_t* pi = s.pi_.data();
  const std::int32_t* pj = s.pj_.data();
  const double* shx = s.shx_.data();
  const double* shy = s.shy_.data();
  double* hx = s.hx_.data();
  double* hy = s.hy_.data();
  double* pfx = s.pfx_.data();
  double* pfy = s.pfy_.data();
  double* pft = s.pft_.data();
  double* bfn = s.block_fn_.data();
  double* bov = s.block_ov_.data();
  double* bmax = s.block_max_.data();
  std::int64_t* bnc = s.block_nc_.data();

#pragma omp parallel for schedule(static) if (np > kParallelMin)
  for (std::ptrdiff_t b = 0; b < static_cast<std::ptrdiff_t>(nb); ++b) {
    double sfn = 0.0, sov = 0.0, mov = 0.0;
    std::int64_t nc = 0;
    const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
    const std::size_t end = std::min(np, begin + kBlock);
    for (std::size_t p = begin; p < end; ++p) {
      const std::int32_t i = pi[p], j = pj[p];
      const double dx = x[j] - x[i] + shx[p];
      const double dy = y[j] - y[i] + shy[p];
      const double rs = r[i] + r[j];
      const double r2 = dx * dx + dy * dy;
      // Touching exactly (xi = 0) or apart: no force, and a friction history ends.
      if (r2 >= rs * rs || r2 == 0.0) {
        pfx[p] = 0.0;
        pfy[p] = 0.0;
        if constexpr (Law::needs_history) {
          pft[p] = 0.0;
          hx[p] = 0.0;
          hy[p] = 0.0;
        }
        continue;
      }
      const double d = std::sqrt(r2);
      const double inv_d = 1.0 / d;
      const double nx = dx * inv_d, ny = dy * inv_d;
      const double xi = rs - d;
      const double sc = decltype(law.normal)::scale(xi, r[i] * r[j] / rs);
      double fn = law.normal.elastic(xi, sc);
      double ft = 0.0;
      if constexpr (Law::needs_velocity) {
        const double dvx = vx[j] - vx[i], dvy = vy[j] - vy[i];
        const double m_eff = 1.0 / (im[i] + im[j]);  // m_i m_j / (m_i + m_j)
        if constexpr (Law::damped) {
          const double vn = dvx * nx + dvy * ny;  // > 0: separating
          fn -= m_eff * law.damping.gamma_n * sc * vn;
          fn = std::max(fn, 0.0);
        }
        if constexpr (Law::needs_history) {
          const double tx = -ny, ty = nx;
          const double wt = -(dvx * tx + dvy * ty) + om[i] * r[i] + om[j] * r[j];
          double h = hx[p] * tx + hy[p] * ty;  // projection into the current tangent line
          h -= law.tangential.kt * sc * wt * dt;
          const double limit = law.tangential.mu * fn;
          // Coulomb limit on the total tangential force, as LAMMPS gran/*/history: when
          // |ft| > mu fn the force is scaled back to mu fn and the spring is reset so that
          // elastic minus damping gives exactly that force. The force is continuous in the
          // state, so evaluating the same state twice gives the same force; at rest
          // (no damping term) it is |kt s_t| = mu fn.
          double damp = 0.0;
          if constexpr (Law::damped) damp = m_eff * law.damping.gamma_t * sc * wt;
          ft = h - damp;
          if (std::abs(ft) > limit) {
            ft = std::copysign(limit, ft);
            h = ft + damp;
          }
          hx[p] = h * tx;
          hy[p] = h * ty;
          pft[p] = ft;
        }
      }
      pfx[p] = -fn * nx - ft * ny;  // -fn n + ft t, t = (-n_y, n_x)
      pfy[p] = -fn * ny + ft * nx;
      sfn += fn;
      sov += xi;
      mov = std::max(mov, xi);
      ++nc;
    }
    bfn[b] = sfn;
    bov[b] = sov;
    bmax[b] = mov;
    bnc[b] = nc;
  }
  ContactSums sums;
  for (std::size_t b = 0; b < nb; ++b) {
    sums.sum_fn += bfn[b];
    sums.sum_overlap += bov[b];
    sums.max_overlap = std::max(sums.max_overlap, bmax[b]);
    sums.n_contacts += bnc[b];
  }
  s.sums_ = sums;
}

namespace {

template <class Normal, class Tangential, class Damping>
void run_kernel(Simulation& s, double dt) {
  const core::ContactParams& c = s.contact();
  ContactLaw<Normal, Tangential, Damping> law{};
  law.normal.kn = c.kn;
  if constexpr (Tangential::needs_history) {
    law.tangential.kt = c.kt_over_kn * c.kn;
    law.tangential.mu = c.friction;
  }
  if constexpr (Damping::active) {
    law.damping.gamma_n = c.damping_normal;
    law.damping.gamma_t = c.damping_tangential;
  }
  pair_forces(s, law, dt);
}

template <class Normal>
auto select_kernel_for(bool frictional, bool damped) -> void (*)(Simulation&, double) {
  if (frictional)
    return damped ? &run_kernel<Normal, CoulombSpring, ViscousDamping>
                  : &run_kernel<Normal, CoulombSpring, NoDamping>;
  return damped ? &run_kernel<Normal, Frictionless, ViscousDamping>
                : &run_kernel<Normal, Frictionless, NoDamping>;
}

}  // namespace

Simulation::Simulation(const core::Packing& p, const core::ContactParams& contact, SimulationOptions o)
    : box_(p.box), contact_(contact), opt_(o) {
  opt_.validate();
  frictional_ = contact.friction > 0.0;
  const bool damped = contact.damping_normal > 0.0 || (frictional_ && contact.damping_tangential > 0.0);
  kernel_ = contact.law == core::ContactLaw::hertz ? select_kernel_for<HertzNormal>(frictional_, damped)
                                                   : select_kernel_for<LinearNormal>(frictional_, damped);
  const std::size_t n = p.size();
  x.resize(n), y.resize(n), radius = p.radius;
  vx.assign(n, 0.0), vy.assign(n, 0.0), fx.assign(n, 0.0), fy.assign(n, 0.0);
  inv_mass.resize(n), inv_inertia.resize(n), label.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = core::Box::wrap(p.x[k], box_.lx);
    y[k] = core::Box::wrap(p.y[k], box_.ly);
    const double m = p.mass(k);  // m = r^2, I = m r^2 / 2 (SPEC.md, Units)
    inv_mass[k] = 1.0 / m;
    inv_inertia[k] = 2.0 / (m * radius[k] * radius[k]);
    label[k] = static_cast<std::int32_t>(k);
  }
  if (p.vx.size() == n && p.vy.size() == n) vx = p.vx, vy = p.vy;
  if (frictional_) {
    angle = p.angle.size() == n ? p.angle : std::vector<double>(n, 0.0);
    omega = p.omega.size() == n ? p.omega : std::vector<double>(n, 0.0);
    torque.assign(n, 0.0);
  }
  std::vector<KeyedHistory> hist;
  if (frictional_) {
    // The history of a stored contact is its elastic ft along t (lower label -> higher).
    for (const auto& c : p.contacts) {
      if (c.ft == 0.0) continue;
      const std::int32_t lo = std::min(c.i, c.j), hi = std::max(c.i, c.j);
      const core::Vec2 d = box_.minimum_image(x[hi] - x[lo], y[hi] - y[lo]);
      const double len = std::hypot(d.x, d.y);
      if (len == 0.0) continue;
      const double tx = -d.y / len, ty = d.x / len;
      hist.push_back({pair_key(lo, hi), c.ft * tx, c.ft * ty});
    }
  }
  build_pairs_with(hist);
}

double Simulation::packing_fraction() const {
  double a = 0.0;
  for (double r : radius) a += std::numbers::pi * r * r;
  return a / box_.area();
}

double Simulation::min_mass() const {
  double m = radius.empty() ? 1.0 : radius[0] * radius[0];
  for (double r : radius) m = std::min(m, r * r);
  return m;
}

double Simulation::max_radius() const {
  double m = 0.0;
  for (double r : radius) m = std::max(m, r);
  return m;
}

void Simulation::compute_forces(double dt) {
  kernel_(*this, dt);
  gather_forces();
}

void Simulation::gather_forces() {
  const std::size_t n = size();
  const std::int32_t* start = inc_start_.data();
  const std::int32_t* inc = inc_.data();
  const double* pfx = pfx_.data();
  const double* pfy = pfy_.data();
  const double* pft = pft_.data();
  const bool fr = frictional_;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::ptrdiff_t k = 0; k < static_cast<std::ptrdiff_t>(n); ++k) {
    double sx = 0.0, sy = 0.0, st = 0.0;
    for (std::int32_t e = start[k]; e < start[k + 1]; ++e) {
      const std::int32_t p = inc[e] >> 1;
      const double sign = (inc[e] & 1) ? -1.0 : 1.0;  // j receives the opposite force
      sx += sign * pfx[p];
      sy += sign * pfy[p];
      if (fr) st += pft[p];  // torque r ft on both disks, same sign
    }
    fx[k] = sx;
    fy[k] = sy;
    if (fr) torque[k] = radius[k] * st;
  }
}

bool Simulation::maybe_rebuild() {
  const double lim2 = 0.25 * opt_.skin * opt_.skin;
  const std::size_t n = size();
  bool need = false;
  for (std::size_t k = 0; k < n; ++k) {
    const double dx = x[k] - x_ref_[k], dy = y[k] - y_ref_[k];
    if (dx * dx + dy * dy > lim2) {
      need = true;
      break;
    }
  }
  if (need) rebuild();
  return need;
}

void Simulation::rebuild() {
  std::vector<KeyedHistory> hist;
  if (frictional_) {
    hist.reserve(pi_.size() / 2);
    for (std::size_t p = 0; p < pi_.size(); ++p) {
      if (hx_[p] == 0.0 && hy_[p] == 0.0) continue;
      const double sign = label[pi_[p]] < label[pj_[p]] ? 1.0 : -1.0;
      hist.push_back({pair_key(label[pi_[p]], label[pj_[p]]), sign * hx_[p], sign * hy_[p]});
    }
  }
  build_pairs_with(hist);
}

void Simulation::build_pairs_with(std::vector<Simulation::KeyedHistory>& hist) {
  ++rebuilds_;
  const std::size_t n = size();
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = core::Box::wrap(x[k], box_.lx);
    y[k] = core::Box::wrap(y[k], box_.ly);
  }
  const double rmax = max_radius();
  const double cutoff_cell = 2.0 * rmax + opt_.skin;
  const int ncx = static_cast<int>(std::floor(box_.lx / cutoff_cell));
  const int ncy = static_cast<int>(std::floor(box_.ly / cutoff_cell));
  const bool cells = ncx >= 3 && ncy >= 3;

  // Counting sort of particles by cell (row-major), stable in the current order.
  std::vector<std::int32_t> order(n);
  std::vector<std::int32_t> cell_start;
  std::vector<std::int32_t> cell_of(n, 0);
  if (cells) {
    const double wx = box_.lx / ncx, wy = box_.ly / ncy;
    const std::size_t nc = static_cast<std::size_t>(ncx) * static_cast<std::size_t>(ncy);
    cell_start.assign(nc + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const int cx = std::min(static_cast<int>(x[k] / wx), ncx - 1);
      const int cy = std::min(static_cast<int>(y[k] / wy), ncy - 1);
      cell_of[k] = cy * ncx + cx;
      ++cell_start[static_cast<std::size_t>(cell_of[k]) + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) cell_start[c + 1] += cell_start[c];
    std::vector<std::int32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) order[static_cast<std::size_t>(fill[cell_of[k]]++)] = static_cast<std::int32_t>(k);
  } else {
    for (std::size_t k = 0; k < n; ++k) order[k] = static_cast<std::int32_t>(k);
  }

  if (cells && opt_.spatial_sort) {
    auto permute = [&](auto& v) {
      if (v.empty()) return;
      auto tmp = v;
      for (std::size_t k = 0; k < n; ++k) v[k] = tmp[static_cast<std::size_t>(order[k])];
    };
    permute(x), permute(y), permute(vx), permute(vy), permute(fx), permute(fy);
    permute(angle), permute(omega), permute(torque);
    permute(radius), permute(inv_mass), permute(inv_inertia), permute(label), permute(cell_of);
    for (std::size_t k = 0; k < n; ++k) order[k] = static_cast<std::int32_t>(k);
  }

  pi_.clear(), pj_.clear(), shx_.clear(), shy_.clear();
  auto consider = [&](std::int32_t i, std::int32_t j) {
    const double rawx = x[j] - x[i], rawy = y[j] - y[i];
    const double sx = -box_.lx * std::nearbyint(rawx / box_.lx);
    const double sy = -box_.ly * std::nearbyint(rawy / box_.ly);
    const double dx = rawx + sx, dy = rawy + sy;
    const double cut = radius[i] + radius[j] + opt_.skin;
    if (dx * dx + dy * dy < cut * cut) {
      pi_.push_back(i), pj_.push_back(j), shx_.push_back(sx), shy_.push_back(sy);
    }
  };
  if (cells) {
    // Every particle i looks at the 9 cells around its own (distinct since ncx, ncy >= 3)
    // and keeps partners j > i: each pair once, ordered by i then by stencil position.
    std::vector<std::int32_t> inv_order(n);
    for (std::size_t k = 0; k < n; ++k) inv_order[static_cast<std::size_t>(order[k])] = static_cast<std::int32_t>(k);
    for (std::size_t i = 0; i < n; ++i) {
      const int c = cell_of[i];
      const int cx = c % ncx, cy = c / ncx;
      for (int oy = -1; oy <= 1; ++oy) {
        for (int ox = -1; ox <= 1; ++ox) {
          const int qx = (cx + ox + ncx) % ncx, qy = (cy + oy + ncy) % ncy;
          const std::size_t q = static_cast<std::size_t>(qy * ncx + qx);
          for (std::int32_t e = cell_start[q]; e < cell_start[q + 1]; ++e) {
            const std::int32_t j = order[static_cast<std::size_t>(e)];
            if (j > static_cast<std::int32_t>(i)) consider(static_cast<std::int32_t>(i), j);
          }
        }
      }
    }
  } else {
    // Box narrower than 3 cells: all pairs with the minimum image.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) consider(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j));
  }

  const std::size_t np = pi_.size();
  pfx_.assign(np, 0.0), pfy_.assign(np, 0.0);
  pft_.assign(frictional_ ? np : 0, 0.0);
  hx_.assign(frictional_ ? np : 0, 0.0);
  hy_.assign(frictional_ ? np : 0, 0.0);
  if (frictional_ && !hist.empty()) {
    std::sort(hist.begin(), hist.end(), [](const KeyedHistory& a, const KeyedHistory& b) { return a.key < b.key; });
    for (std::size_t p = 0; p < np; ++p) {
      const std::uint64_t key = pair_key(label[pi_[p]], label[pj_[p]]);
      auto it = std::lower_bound(hist.begin(), hist.end(), key,
                                 [](const KeyedHistory& h, std::uint64_t k) { return h.key < k; });
      if (it == hist.end() || it->key != key) continue;
      const double sign = label[pi_[p]] < label[pj_[p]] ? 1.0 : -1.0;
      hx_[p] = sign * it->hx;
      hy_[p] = sign * it->hy;
    }
  }
  const std::size_t nb = (np + kBlock - 1) / kBlock;
  block_fn_.assign(nb, 0.0), block_ov_.assign(nb, 0.0), block_max_.assign(nb, 0.0);
  block_nc_.assign(nb, 0);

  inc_start_.assign(n + 1, 0);
  for (std::size_t p = 0; p < np; ++p) {
    ++inc_start_[static_cast<std::size_t>(pi_[p]) + 1];
    ++inc_start_[static_cast<std::size_t>(pj_[p]) + 1];
  }
  for (std::size_t k = 0; k < n; ++k) inc_start_[k + 1] += inc_start_[k];
  inc_.assign(2 * np, 0);
  std::vector<std::int32_t> fill(inc_start_.begin(), inc_start_.end() - 1);
  for (std::size_t p = 0; p < np; ++p) {
    const auto pp = static_cast<std::int32_t>(p);
    inc_[static_cast<std::size_t>(fill[static_cast<std::size_t>(pi_[p])]++)] = 2 * pp;
    inc_[static_cast<std::size_t>(fill[static_cast<std::size_t>(pj_[p])]++)] = 2 * pp + 1;
  }
  x_ref_ = x;
  y_ref_ = y;
}

void Simulation::compress_to(double phi) {
  const double s = std::sqrt(packing_fraction() / phi);
  box_.lx *= s;
  box_.ly *= s;
  for (std::size_t k = 0; k < size(); ++k) {
    x[k] = core::Box::wrap(x[k] * s, box_.lx);
    y[k] = core::Box::wrap(y[k] * s, box_.ly);
  }
  zero_velocities();
  rebuild();
}

void Simulation::zero_velocities() {
  std::fill(vx.begin(), vx.end(), 0.0);
  std::fill(vy.begin(), vy.end(), 0.0);
  std::fill(omega.begin(), omega.end(), 0.0);
}

core::Packing Simulation::to_packing() const {
  const std::size_t n = size();
  core::Packing out;
  out.box = box_;
  out.x.resize(n), out.y.resize(n), out.radius.resize(n), out.angle.assign(n, 0.0);
  out.vx.resize(n), out.vy.resize(n);
  if (frictional_) out.omega.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto o = static_cast<std::size_t>(label[k]);
    out.x[o] = core::Box::wrap(x[k], box_.lx);
    out.y[o] = core::Box::wrap(y[k], box_.ly);
    out.radius[o] = radius[k];
    out.vx[o] = vx[k];
    out.vy[o] = vy[k];
    if (frictional_) {
      out.angle[o] = angle[k];
      out.omega[o] = omega[k];
    }
  }
  const double kt = contact_.kt_over_kn * contact_.kn;
  const bool hertz = contact_.law == core::ContactLaw::hertz;
  for (std::size_t p = 0; p < pi_.size(); ++p) {
    const std::int32_t i = pi_[p], j = pj_[p];
    const double dx = x[j] - x[i] + shx_[p], dy = y[j] - y[i] + shy_[p];
    const double rs = radius[i] + radius[j];
    const double r2 = dx * dx + dy * dy;
    if (r2 >= rs * rs || r2 == 0.0) continue;
    const double d = std::sqrt(r2);
    const double xi = rs - d;
    const double reff = radius[i] * radius[j] / rs;
    const double sc = hertz ? HertzNormal::scale(xi, reff) : LinearNormal::scale(xi, reff);
    core::Contact c;
    c.i = label[i];
    c.j = label[j];
    c.overlap = xi;
    c.fn = contact_.kn * sc * xi;
    c.branch_x = dx;
    c.branch_y = dy;
    if (frictional_) {
      const double tx = -dy / d, ty = dx / d;
      c.ft = hx_[p] * tx + hy_[p] * ty;
      // The loop caps the total force with the total fn; for the elastic parts stored here
      // (equal at rest up to the residual) the cap is applied with the elastic fn, so a stored
      // state always satisfies |ft| <= mu fn exactly (mobilization <= 1).
      const double cap = contact_.friction * c.fn;
      if (std::abs(c.ft) > cap) c.ft = std::copysign(cap, c.ft);
      c.spring = -c.ft / (kt * sc);
    }
    out.contacts.push_back(c);
  }
  out.canonicalize_contacts();
  out.friction = contact_.friction;
  return out;
}

}  // namespace jamkit::engine
