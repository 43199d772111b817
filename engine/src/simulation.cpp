#include "jamkit/core/timer.hpp"
#include "jamkit/engine/simulation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/engine/contact_laws.hpp"

namespace jamkit::engine {

namespace {

// Below this many particles (pairs) a loop runs serially: a parallel region costs more.
constexpr std::size_t kParallelMin = 4096;

// Pairs evaluated per vectorised chunk (a multiple of 8, see the lane sums).
constexpr std::size_t kChunk = 256;

double combine_lanes(const double* acc) {
  return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
}

// Cells per particle above which cells are made larger (build_pairs).
constexpr double kMaxCellsPerParticle = 64.0;

// floor(cells) as an int in [0, 2^20 + n], 0 for NaN or negative: the number of cells of side
// >= the cutoff along a box side of `cells` cutoffs.
int cell_count(double cells, std::size_t n) {
  const double cap = 1048576.0 + static_cast<double>(n);
  if (!(cells >= 0.0)) return 0;
  return static_cast<int>(std::floor(std::min(cells, cap)));
}

// The cell of a coordinate given in cell widths, clamped into [0, nc - 1]; NaN -> 0.
int cell_index(double c, int nc) {
  if (!(c >= 0.0)) return 0;
  if (!(c < static_cast<double>(nc))) return nc - 1;
  return static_cast<int>(c);
}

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

// The force loop, one instantiation per composed law.
//
// Pairs are grouped in blocks, one per cell row (particles are sorted along the cell grid, so a
// row's particles and its pairs are contiguous). A pair of block R joins a particle of row R
// (its i) to one of row R or of row R+1 (mod rows). Forces are accumulated into two arrays
// per component: A (contributions from pairs of the particle's own block) and B (from the block
// of the row below). Each block is processed by one thread in ascending pair order and is the
// only writer of A on its row and of B on the next row, so blocks run in parallel without
// atomics and every sum is taken in an order fixed by the pair list alone: the thread count
// changes no bit. The force on particle k is A_k + B_k (Simulation::force_parts).
//
// Within a block, chunks of pairs are evaluated by a branch-free loop that vectorises
// (gathers of the particle data, masks instead of the contact test): a pair that does not
// overlap (or sits exactly at touching, xi = 0) evaluates the same arithmetic on a stand-in
// distance and has its results masked to zero, which also ends its friction history. Built
// with -ffp-contract=off, the vector body and a scalar remainder give the same bits, and so do
// the two instantiations: Simd = true runs the body in a packed loop, Simd = false one pair at
// a time (Simulation::pair_pass keeps whichever is faster on the machine). The chunk's forces
// are then added to the accumulators by a scalar loop.
template <bool Simd, class Law>
void pair_forces(Simulation& s, const Law& law, double dt) {
  const std::size_t n = s.size();
  const std::size_t nblocks = s.block_first_.size() - 1;
  const double* __restrict ux = s.ux.data();
  const double* __restrict uy = s.uy.data();
  const double* __restrict vx = s.vx.data();
  const double* __restrict vy = s.vy.data();
  const double* __restrict om = s.omega.data();
  const double* __restrict r = s.radius.data();
  const double* __restrict im = s.inv_mass.data();
  const std::int32_t* __restrict pi = s.pi_.data();
  const std::int32_t* __restrict pj = s.pj_.data();
  const std::int32_t* __restrict jslot = s.jslot_.data();
  const double* __restrict cx = s.cx_.data();
  const double* __restrict cy = s.cy_.data();
  double* __restrict hx = s.hx_.data();
  double* __restrict hy = s.hy_.data();
  double* __restrict ax = s.acc_x_.data();
  double* __restrict ay = s.acc_y_.data();
  double* __restrict at = s.acc_t_.data();
  const std::int32_t* first = s.block_first_.data();
  const std::int32_t* next_first = s.block_next_first_.data();
  const std::int32_t* pstart = s.istart_.data();
  double* bfn = s.block_fn_.data();
  double* bov = s.block_ov_.data();
  double* bmax = s.block_max_.data();
  std::int64_t* bnc = s.block_nc_.data();
  const bool fr = Law::needs_history;

#pragma omp parallel for schedule(static) if (s.pi_.size() > kParallelMin)
  for (std::ptrdiff_t bb = 0; bb < static_cast<std::ptrdiff_t>(nblocks); ++bb) {
    const auto b = static_cast<std::size_t>(bb);
    // This block is the only writer of A on its own row and of B on the next row.
    for (std::int32_t k = first[b]; k < first[b + 1]; ++k) {
      ax[k] = 0.0, ay[k] = 0.0;
      if (fr) at[k] = 0.0;
    }
    for (std::int32_t k = next_first[2 * b]; k < next_first[2 * b + 1]; ++k) {
      ax[n + k] = 0.0, ay[n + k] = 0.0;
      if (fr) at[n + k] = 0.0;
    }
    // fn and xi per pair go to chunk buffers and are summed in fixed lanes (element e of the
    // block in lane e % 8): a floating-point reduction in the simd loop would be split into
    // lanes by where the compiler's vector body starts, i.e. by memory alignment.
    alignas(64) double cfx[kChunk], cfy[kChunk], cft[kChunk], cfn[kChunk], cxi[kChunk];
    double lane_fn[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double lane_xi[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double mov = 0.0;
    std::int64_t nc = 0;
    const auto block_begin = static_cast<std::size_t>(pstart[first[b]]);
    const auto block_end = static_cast<std::size_t>(pstart[first[b + 1]]);
    for (std::size_t begin = block_begin; begin < block_end; begin += kChunk) {
      const std::size_t end = std::min(block_end, begin + kChunk);
      // One pair: its forces into the chunk buffers; returns whether it touches. Inlined into
      // both loops below, so the packed and the one-at-a-time loop run the same arithmetic.
      auto pair = [&](std::size_t p) __attribute__((always_inline)) -> bool {
        const std::int32_t i = pi[p], j = pj[p];
        const double dx = cx[p] + (ux[j] - ux[i]);
        const double dy = cy[p] + (uy[j] - uy[i]);
        const double rs = r[i] + r[j];
        const double r2 = dx * dx + dy * dy;
        const bool touch = r2 < rs * rs && r2 > 0.0;
        const double d = std::sqrt(touch ? r2 : rs * rs);  // stand-in when apart: d = rs, xi = 0
        const double inv_d = 1.0 / d;
        const double nx = dx * inv_d, ny = dy * inv_d;
        const double xi = touch ? rs - d : 0.0;
        const double sc = decltype(law.normal)::scale(xi, r[i] * r[j] / rs);
        double fn = law.normal.elastic(xi, sc);
        double ft = 0.0;
        if constexpr (Law::needs_velocity) {
          const double dvx = vx[j] - vx[i], dvy = vy[j] - vy[i];
          const double m_eff = 1.0 / (im[i] + im[j]);  // m_i m_j / (m_i + m_j)
          if constexpr (Law::damped) {
            const double vn = dvx * nx + dvy * ny;  // > 0: separating
            const double fd = fn - m_eff * law.damping.gamma_n * sc * vn;
            fn = touch && fd > 0.0 ? fd : 0.0;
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
            const bool slide = std::abs(ft) > limit;
            ft = slide ? std::copysign(limit, ft) : ft;
            h = slide ? ft + damp : h;
            h = touch ? h : 0.0;
            ft = touch ? ft : 0.0;
            hx[p] = h * tx;
            hy[p] = h * ty;
            cft[p - begin] = ft;
          }
        }
        cfx[p - begin] = -fn * nx - ft * ny;  // force on i: -fn n + ft t, t = (-n_y, n_x)
        cfy[p - begin] = -fn * ny + ft * nx;
        cfn[p - begin] = fn;
        cxi[p - begin] = xi;
        return touch;
      };
      if constexpr (Simd) {
#pragma omp simd reduction(+ : nc) reduction(max : mov)
        for (std::size_t p = begin; p < end; ++p) {
          nc += pair(p) ? 1 : 0;
          mov = std::max(mov, cxi[p - begin]);
        }
      } else {
        for (std::size_t p = begin; p < end; ++p) {
          // The empty asm makes p opaque to the compiler, so this loop is never vectorised.
          asm("" : "+r"(p));
          nc += pair(p) ? 1 : 0;
          mov = std::max(mov, cxi[p - begin]);
        }
      }
      for (std::size_t p = begin; p < end; ++p) {
        const std::size_t e = p - begin;
        const std::int32_t i = pi[p], js = jslot[p];
        ax[i] += cfx[e];
        ay[i] += cfy[e];
        ax[js] -= cfx[e];  // j receives the opposite force
        ay[js] -= cfy[e];
        if constexpr (Law::needs_history) {
          at[i] += cft[e];  // torque r ft on both disks, same sign
          at[js] += cft[e];
        }
      }
      // kChunk is a multiple of 8, so lane e % 8 of the chunk is lane (p - block_begin) % 8.
      const std::size_t m = end - begin;
      std::size_t e = 0;
      for (; e + 8 <= m; e += 8)
        for (std::size_t q = 0; q < 8; ++q) lane_fn[q] += cfn[e + q], lane_xi[q] += cxi[e + q];
      for (std::size_t q = 0; e + q < m; ++q) lane_fn[q] += cfn[e + q], lane_xi[q] += cxi[e + q];
    }
    bfn[b] = combine_lanes(lane_fn);
    bov[b] = combine_lanes(lane_xi);
    bmax[b] = mov;
    bnc[b] = nc;
  }
  ContactSums sums;
  for (std::size_t b = 0; b < nblocks; ++b) {
    sums.sum_fn += bfn[b];
    sums.sum_overlap += bov[b];
    sums.max_overlap = std::max(sums.max_overlap, bmax[b]);
    sums.n_contacts += bnc[b];
  }
  s.sums_ = sums;
}

namespace {

template <bool Simd, class Normal, class Tangential, class Damping>
void run_kernel(Simulation& s, double dt) {
  const core::ContactParams& c = s.contact();
  PairLaw<Normal, Tangential, Damping> law{};
  law.normal.kn = c.kn;
  if constexpr (Tangential::needs_history) {
    law.tangential.kt = c.kt_over_kn * c.kn;
    law.tangential.mu = c.friction;
  }
  if constexpr (Damping::active) {
    law.damping.gamma_n = c.damping_normal;
    law.damping.gamma_t = c.damping_tangential;
  }
  pair_forces<Simd>(s, law, dt);
}

template <bool Simd, class Normal>
auto select_kernel_for(bool frictional, bool damped) -> void (*)(Simulation&, double) {
  if (frictional)
    return damped ? &run_kernel<Simd, Normal, CoulombSpring, ViscousDamping>
                  : &run_kernel<Simd, Normal, CoulombSpring, NoDamping>;
  return damped ? &run_kernel<Simd, Normal, Frictionless, ViscousDamping>
                : &run_kernel<Simd, Normal, Frictionless, NoDamping>;
}

template <bool Simd>
auto select_kernel(core::ContactLaw law, bool frictional, bool damped) -> void (*)(Simulation&, double) {
  return law == core::ContactLaw::hertz ? select_kernel_for<Simd, HertzNormal>(frictional, damped)
                                        : select_kernel_for<Simd, LinearNormal>(frictional, damped);
}

}  // namespace

Simulation::Simulation(const core::Packing& p, const core::ContactParams& contact, SimulationOptions o)
    : box_(p.box), contact_(contact), opt_(o) {
  opt_.validate();
  frictional_ = contact.friction > 0.0;
  const bool damped = contact.damping_normal > 0.0 || (frictional_ && contact.damping_tangential > 0.0);
  kernels_[0] = select_kernel<true>(contact.law, frictional_, damped);
  kernels_[1] = select_kernel<false>(contact.law, frictional_, damped);
  if (opt_.kernel != PairKernel::automatic) kernel_choice_ = opt_.kernel == PairKernel::simd ? 0 : 1;
  const std::size_t n = p.size();
  x0_.resize(n), y0_.resize(n), radius = p.radius;
  ux.assign(n, 0.0), uy.assign(n, 0.0);
  vx.assign(n, 0.0), vy.assign(n, 0.0), fx.assign(n, 0.0), fy.assign(n, 0.0);
  inv_mass.resize(n), inv_inertia.resize(n), label.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    x0_[k] = core::Box::wrap(p.x[k], box_.lx);
    y0_[k] = core::Box::wrap(p.y[k], box_.ly);
    const double m = p.mass(k);  // m = r^2, I = m r^2 / 2 (docs/run-file.md, Units)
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
      const core::Vec2 d = box_.minimum_image(x0_[hi] - x0_[lo], y0_[hi] - y0_[lo]);
      const double len = std::hypot(d.x, d.y);
      if (len == 0.0) continue;
      const double tx = -d.y / len, ty = d.x / len;
      hist.push_back({pair_key(lo, hi), c.ft * tx, c.ft * ty});
    }
  }
  build_pairs(&hist);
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
  pair_pass(dt);
  assemble_forces();
}

// The automatic choice of the force loop (docs/engine.md, "The force loop"): the first
// 2 + 2 kKernelProbes pair passes alternate between the packed and the one-at-a-time loop (the
// same bits either way, so the run does not depend on it); the first pass of each is a
// warm-up, then the loop with the lower median time is kept for the simulation's life.
namespace {
std::atomic<std::int64_t> g_kernel_choices[2] = {0, 0};  // simd, scalar: every automatic choice
}  // namespace

void Simulation::pair_pass(double dt) {
  if (kernel_choice_ >= 0) return kernels_[kernel_choice_](*this, dt);
  const int v = kernel_calls_ % 2;
  const auto t0 = std::chrono::steady_clock::now();
  kernels_[v](*this, dt);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int k = kernel_calls_ / 2 - 1;  // -1: the warm-up pair of passes
  if (k >= 0) kernel_s_[v][k] = sec;
  if (++kernel_calls_ < 2 * (kKernelProbes + 1)) return;
  double med[2];
  for (int w = 0; w < 2; ++w) {
    double* t = kernel_s_[w];
    std::nth_element(t, t + kKernelProbes / 2, t + kKernelProbes);
    med[w] = t[kKernelProbes / 2];
  }
  kernel_choice_ = med[1] < med[0] ? 1 : 0;
  ++g_kernel_choices[kernel_choice_];
}

PairKernelChoices pair_kernel_choices() { return {g_kernel_choices[0].load(), g_kernel_choices[1].load()}; }

std::string describe_pair_kernels(const PairKernelChoices& since) {
  const std::int64_t v = g_kernel_choices[0].load() - since.simd, c = g_kernel_choices[1].load() - since.scalar;
  if (v + c == 0) return "not timed";
  if (v == 0 || c == 0) return fmt::format("{} ({} of {} choices)", v > 0 ? "simd" : "scalar", v + c, v + c);
  return fmt::format("simd and scalar ({} / {} choices)", v, c);
}

const char* Simulation::pair_kernel() const {
  return kernel_choice_ < 0 ? "timing" : kernel_choice_ == 0 ? "simd" : "scalar";
}

void Simulation::assemble_forces() {
  const std::size_t n = size();
  const double* ax = acc_x_.data();
  const double* ay = acc_y_.data();
  const double* at = acc_t_.data();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::ptrdiff_t kk = 0; kk < static_cast<std::ptrdiff_t>(n); ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    fx[k] = ax[k] + ax[n + k];
    fy[k] = ay[k] + ay[n + k];
    if (frictional_) torque[k] = radius[k] * (at[k] + at[n + k]);
  }
}

bool Simulation::maybe_rebuild() {
  const std::size_t n = size();
  double m = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    m = std::max(m, ux[k] * ux[k] + uy[k] * uy[k]);
  }
  return rebuild_if_moved(m);
}

bool Simulation::rebuild_if_moved(double max_displacement2) {
  if (!(max_displacement2 > 0.25 * opt_.skin * opt_.skin)) return false;
  rebuild();
  return true;
}

void Simulation::rebuild() { build_pairs(nullptr); }

void Simulation::build_pairs(const std::vector<Simulation::KeyedHistory>* hist) {
  ++rebuilds_;
  const auto t0 = core::Clock::now();
  const CellSort cs = sort_into_cells();
  // The previous list stays until its histories have been carried over.
  std::vector<std::int32_t> prev_start, prev_j;
  std::vector<double> prev_hx, prev_hy;
  if (frictional_ && hist == nullptr) {
    prev_start.swap(istart_), prev_j.swap(pj_), prev_hx.swap(hx_), prev_hy.swap(hy_);
  }

  list_pairs(cs);
  set_blocks(cs);
  carry_histories(hist, cs, prev_start, prev_j, prev_hx, prev_hy);
  const std::size_t nb = block_first_.size() - 1;
  block_fn_.assign(nb, 0.0), block_ov_.assign(nb, 0.0), block_max_.assign(nb, 0.0);
  block_nc_.assign(nb, 0);
  rebuild_s_ += core::seconds_since(t0);
}

Simulation::CellSort Simulation::sort_into_cells() {
  const std::size_t n = size();
  // The displacements are folded into the wrapped positions (rounded there once per build).
  for (std::size_t k = 0; k < n; ++k) {
    x0_[k] = core::Box::wrap(x0_[k] + ux[k], box_.lx);
    y0_[k] = core::Box::wrap(y0_[k] + uy[k], box_.ly);
    ux[k] = 0.0, uy[k] = 0.0;
  }
  const double rmax = max_radius();
  const double cutoff_cell = 2.0 * rmax + opt_.skin;
  // Cell counts computed in double and bounded before any conversion to int: a NaN or huge box
  // (a blown-up run) must never give an undefined cast or a cell array that does not fit.
  // At most kMaxCellsPerParticle cells per particle (a packing has about one; a dilute start
  // at phi0 = 0.01 about 40): larger cells beyond that, so a box far larger than its particles
  // costs no memory. The bound does not bind for packings near jamming (same cells, same bits).
  CellSort cs;
  int& ncx = cs.ncx;
  int& ncy = cs.ncy;
  ncx = cell_count(box_.lx / cutoff_cell, n);
  ncy = cell_count(box_.ly / cutoff_cell, n);
  const double max_cells = std::min(kMaxCellsPerParticle * static_cast<double>(n) + 64.0, 268435456.0);  // int32 cell ids
  if (static_cast<double>(ncx) * static_cast<double>(ncy) > max_cells) {
    const double f = std::sqrt(max_cells / (static_cast<double>(ncx) * static_cast<double>(ncy)));
    ncx = std::max(3, static_cast<int>(static_cast<double>(ncx) * f));
    ncy = std::max(3, static_cast<int>(static_cast<double>(ncy) * f));
    if (static_cast<double>(ncx) * ncy > max_cells) ncx = std::max(3, static_cast<int>(max_cells / ncy));
    if (static_cast<double>(ncx) * ncy > max_cells) ncy = std::max(3, static_cast<int>(max_cells / ncx));
  }
  cs.cells = ncx >= 3 && ncy >= 3;

  // old_of[k]: the internal index particle k had before this build (for the histories).
  std::vector<std::int32_t>& old_of = cs.old_of;
  old_of.resize(n);
  for (std::size_t k = 0; k < n; ++k) old_of[k] = static_cast<std::int32_t>(k);
  std::vector<std::int32_t>& cell_start = cs.cell_start;
  std::vector<std::int32_t>& cell_of = cs.cell_of;
  cell_of.assign(n, 0);
  if (cs.cells) {
    // Counting sort of the particles by cell (row-major), stable in the current order; then
    // every per-particle array is permuted so that cells (and rows) are contiguous.
    const double wx = box_.lx / ncx, wy = box_.ly / ncy;
    const std::size_t nc = static_cast<std::size_t>(ncx) * static_cast<std::size_t>(ncy);
    cell_start.assign(nc + 1, 0);
    for (std::size_t k = 0; k < n; ++k) {
      // cell_index clamps (a NaN coordinate goes to cell 0): never an index out of bounds.
      const int cx = cell_index(x0_[k] / wx, ncx);
      const int cy = cell_index(y0_[k] / wy, ncy);
      cell_of[k] = cy * ncx + cx;
      ++cell_start[static_cast<std::size_t>(cell_of[k]) + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) cell_start[c + 1] += cell_start[c];
    std::vector<std::int32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) old_of[static_cast<std::size_t>(fill[cell_of[k]]++)] = static_cast<std::int32_t>(k);
    auto permute = [&](auto& v) {
      if (v.empty()) return;
      const auto tmp = v;
      for (std::size_t k = 0; k < n; ++k) v[k] = tmp[static_cast<std::size_t>(old_of[k])];
    };
    permute(x0_), permute(y0_), permute(vx), permute(vy), permute(fx), permute(fy);
    permute(angle), permute(omega), permute(torque);
    permute(radius), permute(inv_mass), permute(inv_inertia), permute(label), permute(cell_of);
  }

  return cs;
}

void Simulation::list_pairs(const CellSort& cs) {
  const std::size_t n = size();
  const int ncx = cs.ncx, ncy = cs.ncy;
  const std::vector<std::int32_t>& cell_start = cs.cell_start;
  const std::vector<std::int32_t>& cell_of = cs.cell_of;
  // Reserve a little more than the last list held: capacity stays close to the size.
  const std::size_t expect = pi_.size() + pi_.size() / 16 + 64;
  pi_.clear(), pj_.clear(), cx_.clear(), cy_.clear();
  pi_.reserve(expect), pj_.reserve(expect), cx_.reserve(expect), cy_.reserve(expect);
  istart_.assign(n + 1, 0);
  auto consider = [&](std::int32_t i, std::int32_t j) {
    const double rawx = x0_[j] - x0_[i], rawy = y0_[j] - y0_[i];
    // Positions are wrapped here, so the image is -1, 0 or +1 box lengths in each direction.
    const double dx = rawx - box_.lx * std::nearbyint(rawx / box_.lx);
    const double dy = rawy - box_.ly * std::nearbyint(rawy / box_.ly);
    const double cut = radius[i] + radius[j] + opt_.skin;
    if (dx * dx + dy * dy < cut * cut) {
      pi_.push_back(i), pj_.push_back(j), cx_.push_back(dx), cy_.push_back(dy);
    }
  };
  if (cs.cells) {
    // Particle i (row cy) takes the partners j of its own row with j > i and all partners of
    // the next row (cy + 1 mod ncy): each pair once (ncy >= 3 makes "next row" one-sided).
    for (std::size_t i = 0; i < n; ++i) {
      istart_[i] = static_cast<std::int32_t>(pi_.size());
      const int c = cell_of[i];
      const int cx = c % ncx, cy = c / ncx;
      for (int oy = 0; oy <= 1; ++oy) {
        const int qy = (cy + oy) % ncy;
        for (int ox = -1; ox <= 1; ++ox) {
          const int qx = (cx + ox + ncx) % ncx;
          const std::size_t q = static_cast<std::size_t>(qy * ncx + qx);
          for (std::int32_t j = cell_start[q]; j < cell_start[q + 1]; ++j)
            if (oy == 1 || j > static_cast<std::int32_t>(i)) consider(static_cast<std::int32_t>(i), j);
        }
      }
    }
  } else {
    // Box narrower than 3 cells: all pairs with the minimum image.
    for (std::size_t i = 0; i < n; ++i) {
      istart_[i] = static_cast<std::int32_t>(pi_.size());
      for (std::size_t j = i + 1; j < n; ++j) consider(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j));
    }
  }
  const std::size_t np = pi_.size();
  istart_[n] = static_cast<std::int32_t>(np);

}

void Simulation::set_blocks(const CellSort& cs) {
  const std::size_t n = size();
  const std::size_t np = pi_.size();
  const int ncx = cs.ncx, ncy = cs.ncy;
  const std::vector<std::int32_t>& cell_start = cs.cell_start;
  const std::vector<std::int32_t>& cell_of = cs.cell_of;
  // Blocks: one per cell row; the B part of row cy + 1 (mod ncy) is written by row cy's block.
  block_first_.clear(), block_next_first_.clear();
  jslot_.resize(np);
  if (cs.cells) {
    for (int cy = 0; cy <= ncy; ++cy) block_first_.push_back(cell_start[static_cast<std::size_t>(cy * ncx)]);
    for (int cy = 0; cy < ncy; ++cy) {
      const int ny = (cy + 1) % ncy;
      block_next_first_.push_back(block_first_[static_cast<std::size_t>(ny)]);
      block_next_first_.push_back(block_first_[static_cast<std::size_t>(ny) + 1]);
    }
    for (std::size_t p = 0; p < np; ++p) {
      const bool next_row = cell_of[pj_[p]] / ncx != cell_of[pi_[p]] / ncx;
      jslot_[p] = next_row ? static_cast<std::int32_t>(n) + pj_[p] : pj_[p];
    }
  } else {
    block_first_ = {0, static_cast<std::int32_t>(n)};
    block_next_first_ = {0, 0};
    std::copy(pj_.begin(), pj_.end(), jslot_.begin());
  }
  acc_x_.assign(2 * n, 0.0), acc_y_.assign(2 * n, 0.0);
  acc_t_.assign(frictional_ ? 2 * n : 0, 0.0);

}

void Simulation::carry_histories(const std::vector<KeyedHistory>* hist, const CellSort& cs,
                                 const std::vector<std::int32_t>& prev_start, const std::vector<std::int32_t>& prev_j,
                                 const std::vector<double>& prev_hx, const std::vector<double>& prev_hy) {
  const std::size_t np = pi_.size();
  const std::vector<std::int32_t>& old_of = cs.old_of;
  hx_.assign(frictional_ ? np : 0, 0.0);
  hy_.assign(frictional_ ? np : 0, 0.0);
  if (frictional_ && hist != nullptr && !hist->empty()) {
    // From a packing: histories keyed by labels, oriented as the force on the lower label.
    std::vector<KeyedHistory> h(*hist);
    std::sort(h.begin(), h.end(), [](const KeyedHistory& a, const KeyedHistory& b) { return a.key < b.key; });
    for (std::size_t p = 0; p < np; ++p) {
      const std::uint64_t key = pair_key(label[pi_[p]], label[pj_[p]]);
      auto it = std::lower_bound(h.begin(), h.end(), key,
                                 [](const KeyedHistory& e, std::uint64_t k) { return e.key < k; });
      if (it == h.end() || it->key != key) continue;
      const double sign = label[pi_[p]] < label[pj_[p]] ? 1.0 : -1.0;
      hx_[p] = sign * it->hx;
      hy_[p] = sign * it->hy;
    }
  } else if (frictional_ && hist == nullptr && !prev_start.empty()) {
    // From the previous list: the pair sat among the pairs of one of its two particles
    // (old indices), its history oriented as the force on that particle.
    for (std::size_t p = 0; p < np; ++p) {
      const std::int32_t oi = old_of[static_cast<std::size_t>(pi_[p])];
      const std::int32_t oj = old_of[static_cast<std::size_t>(pj_[p])];
      auto find = [&](std::int32_t a, std::int32_t b, double sign) {
        for (std::int32_t q = prev_start[a]; q < prev_start[a + 1]; ++q) {
          if (prev_j[q] != b) continue;
          hx_[p] = sign * prev_hx[q];
          hy_[p] = sign * prev_hy[q];
          return true;
        }
        return false;
      };
      if (!find(oi, oj, 1.0)) find(oj, oi, -1.0);
    }
  }
}

std::size_t Simulation::memory_bytes() const {
  std::size_t b = 0;
  auto add = [&b](const auto& v) { b += v.capacity() * sizeof(v[0]); };
  add(ux), add(uy), add(vx), add(vy), add(fx), add(fy), add(angle), add(omega), add(torque);
  add(radius), add(inv_mass), add(inv_inertia), add(label);
  add(pi_), add(pj_), add(jslot_), add(cx_), add(cy_), add(hx_), add(hy_);
  add(acc_x_), add(acc_y_), add(acc_t_), add(block_first_), add(block_next_first_), add(istart_);
  add(x0_), add(y0_);
  add(block_fn_), add(block_ov_), add(block_max_), add(block_nc_);
  return b;
}

void Simulation::compress_to(double phi) {
  const double s = std::sqrt(packing_fraction() / phi);
  box_.lx *= s;
  box_.ly *= s;
  for (std::size_t k = 0; k < size(); ++k) {
    x0_[k] = core::Box::wrap((x0_[k] + ux[k]) * s, box_.lx);
    y0_[k] = core::Box::wrap((y0_[k] + uy[k]) * s, box_.ly);
    ux[k] = 0.0, uy[k] = 0.0;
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
    out.x[o] = core::Box::wrap(x0_[k] + ux[k], box_.lx);
    out.y[o] = core::Box::wrap(y0_[k] + uy[k], box_.ly);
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
    const double dx = cx_[p] + (ux[j] - ux[i]), dy = cy_[p] + (uy[j] - uy[i]);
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
