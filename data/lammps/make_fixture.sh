#!/bin/bash
# Regenerates the LAMMPS fixture in this folder (atoms.dump, contacts.dump): N = 200 disks,
# RSA at phi = 0.45 (seed 7), compressed to phi = 0.82 and relaxed with LAMMPS (in.fixture).
# Only run this on purpose: tests compare jamkit against an independent computation on these
# exact files. Needs `lmp` (Debian's lammps package) and python3.
set -e
cd "$(dirname "$0")"
python3 gen_init.py 200 0.45 7 init200.data
mpirun --allow-run-as-root -np 1 lmp -in in.fixture -log log.fixture -screen none
grep FINAL log.fixture
rm -f init200.data
