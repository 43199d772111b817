// jamkit::core LAMMPS dump import — a packing made by LAMMPS, for analysis (docs/lammps.md).
//
// Two files of one snapshot: an atom dump (`dump custom ... id x y radius ...`, with the box)
// and a local dump of the contacts (`dump local ...` of `compute property/local patom1 patom2`
// and `compute pair/local ... cutoff radius`). LAMMPS 29Sep2021 cannot name local columns, so
// their meaning is given as a list of roles (LammpsContactColumns); the default is the layout
// of bench/lammps/in.compress:
//   c_pp[1] c_pp[2] c_pd[1] c_pd[2] c_pd[3] c_pd[4] c_pd[5] c_pd[6] c_pd[7]
//   id1     id2     dist    fn      fnx     fny     ftx     fty     ftmag
// Vector forces act on atom id1 (pair/local's fx = (x1 - x2) fpair; the gran styles' p1, p2 are
// the tangential force on id1). Converted to jamkit's convention (packing.hpp): i < j by
// particle index, n from i to j (minimum image), t = z x n, ft = F_t(on id1) . t(id1 -> id2),
// which is unchanged when the pair is swapped. Particle k is the k-th atom in increasing id.
//
//   core::LammpsImport m = core::read_lammps_dumps("atoms.dump", "contacts.dump", {});
//   m.packing.friction = 0.5;   // LAMMPS dumps do not record mu
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::core {

// Roles of the local dump's columns, in order. Known roles:
//   id1, id2      atom ids of the pair (required)
//   dist          |x1 - x2| (optional: checked against the positions, min. image)
//   fn            normal force magnitude, > 0 repulsive (this or fnx+fny required)
//   fnx, fny      normal force on id1 (optional; fn = -(F . n) if `fn` is absent)
//   ftx, fty      tangential force on id1 (optional; without them ft = 0)
//   ftmag         |F_t| (optional: checked against ftx, fty)
//   skip          any other column, ignored
struct LammpsContactColumns {
  std::vector<std::string> roles = {"id1", "id2", "dist", "fn", "fnx", "fny", "ftx", "fty", "ftmag"};
  // Parses "id1,id2,dist,fn,..." (comma or space separated); throws InputError naming `flag`.
  static LammpsContactColumns parse(const std::string& text, const std::string& flag);
  std::string to_string() const;  // comma separated
};

struct LammpsImport {
  Packing packing;                 // friction NaN: LAMMPS dumps do not record mu
  std::int64_t timestep = -1;      // of the atom dump
  std::vector<std::int64_t> ids;   // LAMMPS id of each particle (increasing)
  std::int64_t n_contact_rows = -1;  // entries of the local dump
  double max_dist_mismatch = kNaN;   // max |dist - |d_ij||, when `dist` is given
  double max_ftmag_mismatch = kNaN;  // max ||F_t| - ftmag| relative to <fn>, when both given
  bool tangential = false;           // the layout has ftx, fty
};

// Reads the first snapshot of each file. Throws InputError (file, line, field, value) for
// missing ITEM sections, missing columns, unknown or duplicate atom ids, NaN/Inf values,
// mismatched timesteps or boxes, duplicate pairs, or a triclinic box.
LammpsImport read_lammps_dumps(const std::string& atoms_path, const std::string& contacts_path,
                               const LammpsContactColumns& columns);

}  // namespace jamkit::core
