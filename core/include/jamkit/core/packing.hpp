// jamkit::core::Packing — the value that crosses module boundaries.
//
// The engine produces Packings, the network module consumes them, the run store reads and
// writes them. It is a plain value (no behaviour beyond geometry helpers), in the units of
// docs/run-file.md (Units): mean radius 1, force kn*rbar, mass m_i = r_i^2 (areal density 1/pi).
//
//   core::Packing p;  p.box = {10.0, 10.0};
//   p.x = {...}; p.y = {...}; p.radius = {...}; p.angle.assign(p.x.size(), 0.0);
//   p.contacts.push_back({.i = 0, .j = 1, .fn = 1e-3, .ft = 0.0, .overlap = 1e-3});
//
// Sign conventions (docs/run-file.md): for a contact (i, j) with i < j, n is the unit vector from
// i to j (minimum image), t = z x n. fn > 0 is repulsive. The force on i is -fn n + ft t, the
// force on j its opposite; the torque of the contact on each disk is r * ft (lever arm = its
// own radius), i.e. tau_i = r_i ft and tau_j = r_j ft with the same sign.
// Forces stored for a static packing are the elastic parts (damping vanishes at rest).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "jamkit/core/constants.hpp"  // kNaN

namespace jamkit::core {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

// Periodic rectangular box [0, lx) x [0, ly).
struct Box {
  double lx = 0.0;
  double ly = 0.0;

  double area() const { return lx * ly; }
  // Minimum-image displacement for a raw difference (dx, dy).
  Vec2 minimum_image(double dx, double dy) const {
    dx -= lx * std::nearbyint(dx / lx);
    dy -= ly * std::nearbyint(dy / ly);
    return {dx, dy};
  }
  // Wraps a coordinate into [0, l).
  static double wrap(double v, double l) {
    double w = v - l * std::floor(v / l);
    return w >= l ? 0.0 : w;  // guards the rounding case v = -tiny
  }
};

struct Contact {
  std::int32_t i = -1;     // lower particle index
  std::int32_t j = -1;     // higher particle index, i < j
  double fn = 0.0;         // normal force (elastic part), > 0 repulsive            [kn rbar]
  double ft = 0.0;         // tangential force along t = z x n (elastic part), signed [kn rbar]
  double overlap = 0.0;    // xi = r_i + r_j - |d_ij|                              [rbar]
  double branch_x = 0.0;   // d_ij = x_j - x_i, minimum image                       [rbar]
  double branch_y = 0.0;
  double spring = 0.0;     // tangential spring s_t along t (0 when frictionless)   [rbar]
};

struct Packing {
  Box box;
  std::vector<double> x, y;      // positions, wrapped into the box                  [rbar]
  std::vector<double> radius;    //                                                  [rbar]
  std::vector<double> angle;     // rotation angle about z (0 when not integrated)   [rad]
  std::vector<double> vx, vy;    // optional: translational velocities (empty if not stored)
  std::vector<double> omega;     // optional: angular velocities (empty if not stored)
  std::vector<Contact> contacts; // canonical order: sorted by (i, j)
  double friction = kNaN;        // mu, when known (from the scene or a flag); NaN if unknown

  std::size_t size() const { return x.size(); }
  double mass(std::size_t k) const { return radius[k] * radius[k]; }  // areal density 1/pi
  double packing_fraction() const;
  double mean_overlap() const;  // over contacts; 0 when there are none
  double mean_normal_force() const;

  // Recomputes branch vectors and overlaps of the contacts from positions and radii.
  void update_contact_geometry();
  // Sorts contacts by (i, j) and swaps any i > j. ft and spring are invariant under the swap
  // (n and t both flip); the branch vector flips.
  void canonicalize_contacts();
};

// The semantic check every reader runs (run files, LAMMPS dumps, LAMMPS data files; rules in
// docs/run-file.md, "What a reader accepts"): a positive finite box; x, y, radius (and the
// optional arrays) of one length, finite; radii > 0; positions in [0, L) up to
// kPositionSlack * max(Lx, Ly); friction NaN (unknown) or finite >= 0; contact indices in range,
// i != j, each pair listed once; every contact a touching pair of the positions: r_i + r_j below
// half the box (the minimum image is unique), r_i + r_j - |d_ij| >= -tol, and (check_overlap)
// the stored overlap >= -tol and within tol of r_i + r_j - |d_ij|, (check_branch) the stored
// branch vector within tol of the minimum image x_j - x_i; tol = contact_length_tolerance().
// Throws InputError naming `source` (a file name) and the offending field, index and value.
inline constexpr double kPositionSlack = 1e-9;        // of max(Lx, Ly)
inline constexpr double kContactRelTolerance = 1e-9;  // of r_i + r_j

struct ValidateOptions {
  bool check_overlap = true;       // the stored overlap against the positions
  bool check_branch = true;        // the stored branch vector against the positions
  double length_tolerance = -1.0;  // < 0: contact_length_tolerance(box, r_i + r_j)
};

double position_slack(const Box& box);  // kPositionSlack * max(Lx, Ly)
// kContactRelTolerance * (r_i + r_j) + 1e-12 * max(Lx, Ly): far above the rounding of a
// float64 writer (|x| * 1e-16), far below a physical overlap (>= 1e-7 of r_i + r_j in practice).
double contact_length_tolerance(const Box& box, double radius_sum);

void validate_packing(const Packing& p, const std::string& source, const ValidateOptions& opt = {});

}  // namespace jamkit::core
