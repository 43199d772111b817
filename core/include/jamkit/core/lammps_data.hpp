// jamkit::core LAMMPS data files — reads a configuration written for atom_style sphere, so that
// jamkit and LAMMPS can run on the same packing.
//
//   core::Packing p = core::read_lammps_data("init.data");
//
// Understood: the header counts "N atoms", box bounds "xlo xhi" / "ylo yhi" (zlo zhi and tilt
// factors other than zero are rejected or ignored as noted), the "Atoms # sphere" section
// (id type diameter density x y z [ix iy iz]) and an optional "Velocities" section
// (id vx vy vz wx wy wz: omega about z is wz). Particles are ordered by atom id; positions
// are shifted so that the box is [0, Lx) x [0, Ly) and wrapped. The density column is ignored:
// jamkit's masses are m = r^2 (docs/run-file.md, Units). Bad input raises InputError (file, line).
#pragma once

#include <string>

#include "jamkit/core/packing.hpp"

namespace jamkit::core {

Packing read_lammps_data(const std::string& path);

}  // namespace jamkit::core
