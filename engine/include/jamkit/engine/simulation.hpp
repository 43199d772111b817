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
// internal order and positions are not wrapped between neighbour-list rebuilds.
#pragma once

#include <cstdint>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::engine {

struct SimulationOptions {
  double skin = 0.3;          // Verlet skin [rbar]: larger = fewer rebuilds but more pairs per step
  bool spatial_sort = true;   // reorder particles along the cell grid at each rebuild (locality)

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

  std::size_t size() const { return x.size(); }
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

  // Rebuilds the neighbour list if some particle moved more than skin/2 since the last build.
  // Returns true when it rebuilt.
  bool maybe_rebuild();
  void rebuild();
  std::int64_t rebuilds() const { return rebuilds_; }
  std::size_t n_pairs() const { return pi_.size(); }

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
  std::vector<double> x, y, vx, vy, fx, fy;
  std::vector<double> angle, omega, torque;  // empty when frictionless
  std::vector<double> radius, inv_mass, inv_inertia;
  std::vector<std::int32_t> label;  // original index of internal particle k

 private:
  template <class Law>
  friend void pair_forces(Simulation& s, const Law& law, double dt);

  // A tangential history keyed by the labels of its pair (lower << 32 | higher), oriented as
  // the force on the lower label; carried across rebuilds and reorderings.
  struct KeyedHistory {
    std::uint64_t key;
    double hx, hy;
  };
  void build_pairs_with(std::vector<KeyedHistory>& hist);
  void gather_forces();

  core::Box box_;
  core::ContactParams contact_;
  SimulationOptions opt_;
  bool frictional_ = false;
  void (*kernel_)(Simulation&, double) = nullptr;

  // Verlet list (pairs within r_i + r_j + skin at the last build), in internal indices.
  std::vector<std::int32_t> pi_, pj_;
  std::vector<double> shx_, shy_;        // periodic image shift added to x_j - x_i
  std::vector<double> hx_, hy_;          // tangential elastic force history (frictional only)
  std::vector<double> pfx_, pfy_, pft_;  // per-pair force on i and tangential force ft
  // Incidence (CSR): for particle k the entries inc_[inc_start_[k] .. inc_start_[k+1]) are
  // 2 p + side (side 0: k is the pair's i, 1: its j), summed in this fixed order.
  std::vector<std::int32_t> inc_start_, inc_;
  std::vector<double> x_ref_, y_ref_;    // positions at the last build
  std::vector<double> block_fn_, block_ov_, block_max_;
  std::vector<std::int64_t> block_nc_;
  ContactSums sums_;
  std::int64_t rebuilds_ = 0;
};

}  // namespace jamkit::engine
