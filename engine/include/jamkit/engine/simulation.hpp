// jamkit::engine::Simulation — the DEM state of one packing and its force evaluation.
//
// Hides the neighbour machinery (cell list + Verlet list with a skin, spatial sorting, pair
// histories keyed by particle labels) and the templated force loop specialised for what the
// scene asks for (contact law x friction x damping: a frictionless scene allocates no
// tangential histories and integrates no rotations; zero damping evaluates no dashpot).
//
//   engine::Simulation sim(packing, scene.contact);
//   sim.compute_forces(dt);                 // forces, torques and contact sums
//   core::Packing out = sim.to_packing();   // original labels, canonical contacts, elastic forces
//
// Internally particles are reordered along the cell grid for locality; `label[k]` is the
// original index of internal particle k and every output is in original labels.
// Arrays are public (structure of arrays) for the integrators in relax.cpp; they are in
// internal order. Positions are split: x0 (wrapped, fixed between neighbour-list builds) plus
// the displacement (ux, uy) since the build, which the integrators advance. The displacement is
// a small number, so a step of 1e-12 is resolved to ~1e-17 instead of to the ulp of the box
// coordinate (~3e-14 at L ~ 230): without the split the relative residual of a packing at
// <xi_n> ~ 1e-6 cannot get below ~5e-8 (rounding floor), with it the floor is ~1e-11.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::engine {

// How the force loop evaluates its pairs (docs/engine.md, "The force loop"): packed (SIMD
// lanes, gathers of the particle data) or one pair at a time. Both give the same bits;
// which is faster depends on the machine (gathers are slow on some), so by default the
// simulation times both on its first steps and keeps the faster.
enum class PairKernel { automatic, simd, scalar };

// The automatic choices made so far in this process ({simd, scalar}, docs/engine.md, "The
// force loop"), and a line for a run's log: "scalar (12 of 12 choices)", "simd and scalar
// (3 / 9 choices)", or "not timed".
struct PairKernelChoices {
  std::int64_t simd = 0, scalar = 0;
};
PairKernelChoices pair_kernel_choices();
std::string describe_pair_kernels(const PairKernelChoices& since = {});

struct SimulationOptions {
  double skin = 0.3;          // Verlet skin [rbar]: larger = fewer rebuilds but more pairs per step
  PairKernel kernel = PairKernel::automatic;

  void validate() const;
};

// Sums over the pairs in contact (xi > 0), from the last force evaluation, reduced in a fixed
// block order (independent of the thread count).
struct ContactSums {
  std::int64_t n_contacts = 0;
  double sum_fn = 0.0;       // total normal force (elastic + damping, clamped >= 0)
  double sum_overlap = 0.0;
  double max_overlap = 0.0;
  double mean_fn() const { return n_contacts > 0 ? sum_fn / static_cast<double>(n_contacts) : 0.0; }
  double mean_overlap() const {
    return n_contacts > 0 ? sum_overlap / static_cast<double>(n_contacts) : 0.0;
  }
};

class Simulation {
 public:
  // Builds the state from a packing (positions, radii, angles, velocities if present) and the
  // contact parameters. Tangential histories are taken from the packing's contacts (their
  // elastic ft along the current t), so a stored state continues exactly as it was.
  Simulation(const core::Packing& p, const core::ContactParams& contact, SimulationOptions o = {});

  std::size_t size() const { return ux.size(); }
  bool frictional() const { return frictional_; }
  const core::Box& box() const { return box_; }
  const core::ContactParams& contact() const { return contact_; }
  double packing_fraction() const;
  double min_mass() const;
  double max_radius() const;

  // Forces, torques and the contact sums at the current positions and velocities. dt is the
  // step over which the tangential springs advance (0: springs only projected).
  void compute_forces(double dt);
  const ContactSums& sums() const { return sums_; }

  // The two halves of compute_forces, for integrators that fuse the force assembly with their
  // own pass over the particles (relax.cpp): pair_pass evaluates every pair (springs, contact
  // sums) and accumulates the forces in two parts per particle; the force on k is
  // (ax[k] + ax[n + k], ay[k] + ay[n + k]) and its torque r_k (at[k] + at[n + k]), n = size().
  void pair_pass(double dt);
  // The force loop in use: "simd" or "scalar", or "timing" while the automatic choice is
  // still timing both (its first 2 + 2 kKernelProbes pair passes).
  const char* pair_kernel() const;
  static constexpr int kKernelProbes = 12;
  struct ForceParts {
    const double* ax;
    const double* ay;
    const double* at;  // sums of the pairs' ft (empty when frictionless)
  };
  ForceParts force_parts() const { return {acc_x_.data(), acc_y_.data(), acc_t_.data()}; }

  // Rebuilds the neighbour list if some particle moved more than skin/2 since the last build.
  // Returns true when it rebuilt.
  bool maybe_rebuild();
  // The same test when the caller already has max_k |u_k|^2 (from its drift pass).
  bool rebuild_if_moved(double max_displacement2);
  void rebuild();
  std::int64_t rebuilds() const { return rebuilds_; }
  double rebuild_seconds() const { return rebuild_s_; }  // wall seconds spent in neighbour-list builds
  std::size_t n_pairs() const { return pi_.size(); }
  // Bytes held by the simulation's arrays (capacities, not sizes), for the memory benchmark.
  std::size_t memory_bytes() const;

  // Affine isotropic compression to packing fraction phi: positions and box scaled by
  // sqrt(phi_old / phi), radii fixed, velocities zeroed, histories kept.
  void compress_to(double phi);
  void zero_velocities();

  // The state in original labels: positions wrapped, contacts (xi > 0) in canonical order
  // with the elastic parts of fn and ft, the overlap, branch vector and spring s_t
  // (linear: -ft/kt; Hertz: -ft/(kt sqrt(xi R_eff))), with |ft| <= mu fn applied to the
  // elastic parts. Does not change the simulation.
  core::Packing to_packing() const;

  // State, internal order (structure of arrays).
  std::vector<double> ux, uy;  // displacement since the last build (position = x0 + u)
  std::vector<double> vx, vy, fx, fy;
  std::vector<double> angle, omega, torque;  // empty when frictionless
  std::vector<double> radius, inv_mass, inv_inertia;
  std::vector<std::int32_t> label;  // original index of internal particle k

 private:
  template <bool Simd, class Law>
  friend void pair_forces(Simulation& s, const Law& law, double dt);

  // A tangential history keyed by the labels of its pair (lower << 32 | higher), oriented as
  // the force on the lower label: how a packing's stored springs enter the constructor.
  struct KeyedHistory {
    std::uint64_t key;
    double hx, hy;
  };
  // Sorts particles along the cell grid (when enabled) and rebuilds the pair list; the
  // histories come from `hist` (constructor) or from the previous pair list (rebuild).
  void build_pairs(const std::vector<KeyedHistory>* hist);
  // The stages of build_pairs: the cell grid and the particles sorted along it (old_of[k]: the
  // index particle k had before), the pair list, the blocks of the force loop, the histories.
  struct CellSort {
    int ncx = 0, ncy = 0;
    bool cells = false;  // at least 3 x 3 cells; otherwise all pairs
    std::vector<std::int32_t> old_of, cell_start, cell_of;
  };
  CellSort sort_into_cells();
  void list_pairs(const CellSort& cs);
  void set_blocks(const CellSort& cs);
  void carry_histories(const std::vector<KeyedHistory>* hist, const CellSort& cs,
                       const std::vector<std::int32_t>& prev_start, const std::vector<std::int32_t>& prev_j,
                       const std::vector<double>& prev_hx, const std::vector<double>& prev_hy);
  void assemble_forces();

  core::Box box_;
  core::ContactParams contact_;
  SimulationOptions opt_;
  bool frictional_ = false;
  void (*kernels_[2])(Simulation&, double) = {nullptr, nullptr};  // simd, scalar
  // The automatic choice: pair passes timed so far (alternating simd, scalar; the first of
  // each is a warm-up), their seconds, and the choice (-1 while timing, 0 simd, 1 scalar).
  int kernel_calls_ = 0;
  int kernel_choice_ = -1;
  double kernel_s_[2][kKernelProbes] = {};

  // Verlet list (pairs within r_i + r_j + skin at the last build), in internal indices,
  // ordered by i: the pairs of particle i are istart_[i] .. istart_[i+1]). Particles are
  // sorted along the cell grid at every build; with cells, j is in i's cell row (j > i) or in
  // the next row (mod rows, so j < i across the periodic boundary).
  std::vector<std::int32_t> pi_, pj_;
  std::vector<std::int32_t> jslot_;      // where j's share goes: pj (own block) or n + pj (next row)
  std::vector<double> cx_, cy_;          // x0_j - x0_i + periodic image, fixed per build:
                                         // the pair's d = c + u_j - u_i
  std::vector<double> hx_, hy_;          // tangential elastic force history (frictional only)
  std::vector<double> acc_x_, acc_y_, acc_t_;  // force parts A (0..n) and B (n..2n), see pair_pass
  // Blocks (one per cell row, or one in all without cells): particles first_[b] .. first_[b+1]);
  // next_first_[2b], [2b+1]: the particles whose B part block b writes.
  std::vector<std::int32_t> block_first_, block_next_first_;
  std::vector<std::int32_t> istart_;
  std::vector<double> x0_, y0_;          // positions at the last build, wrapped    // positions at the last build
  std::vector<double> block_fn_, block_ov_, block_max_;
  std::vector<std::int64_t> block_nc_;
  ContactSums sums_;
  std::int64_t rebuilds_ = 0;
  double rebuild_s_ = 0.0;
};

}  // namespace jamkit::engine
