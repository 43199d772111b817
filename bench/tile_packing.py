#!/usr/bin/python3
"""Tile a stored jamkit state K x K into a LAMMPS data file that `start.from` reads.

    /usr/bin/python3 bench/tile_packing.py RUN.h5 K OUT.data [--state S]

Image (a, b), a, b = 0 .. K-1, is the state shifted by (a Lx, b Ly); the box is K Lx x K Ly.
Every image has the same contacts as the original (the periodic images of a periodic packing),
so a force-balanced state stays force-balanced: a big jammed start without generating one. It is
a periodic replica, fine for timing and useless for physics (docs/scale.md, Measured here).
Atom ids: image (a, b) holds ids (b K + a) N + 1 .. (b K + a + 1) N, in the state's order.
Velocities are not written (the tiled start is at rest); tangential springs are not carried
(a LAMMPS data file has none: docs/lammps.md). Positions and diameters are printed with 17
significant digits, so they read back as the doubles computed here.
"""
import argparse
import sys

import h5py
import numpy as np


def read_state(path, state):
    with h5py.File(path, "r") as f:
        states = f["states"]
        n = len(states)
        if n == 0:
            sys.exit(f"{path}: /states: the run holds no state")
        k = n - 1 if state < 0 else state
        if not 0 <= k < n:
            sys.exit(f"{path}: --state {state}: the run holds states 0 .. {n - 1}")
        g = states[str(k)]
        return (np.asarray(g["x"], dtype=np.float64), np.asarray(g["y"], dtype=np.float64),
                np.asarray(g["radius"], dtype=np.float64), float(g.attrs["Lx"]), float(g.attrs["Ly"]), k)


def tile(x, y, r, lx, ly, k):
    """Positions, radii and box of the K x K tiling (image (a, b) at offset (a Lx, b Ly))."""
    a = np.tile(np.repeat(np.arange(k), x.size), k)    # image index along x, per atom
    b = np.repeat(np.arange(k), k * x.size)            # image index along y
    return np.tile(x, k * k) + a * lx, np.tile(y, k * k) + b * ly, np.tile(r, k * k), k * lx, k * ly


def write_data(path, x, y, r, lx, ly, comment):
    with open(path, "w") as f:
        f.write(f"LAMMPS data file written by bench/tile_packing.py: {comment}\n\n")
        f.write(f"{x.size} atoms\n1 atom types\n\n")
        f.write(f"0 {lx!r} xlo xhi\n0 {ly!r} ylo yhi\n-0.5 0.5 zlo zhi\n\n")
        # atom_style sphere: id type diameter density x y z (the density is reset by in.jamkit).
        f.write("Atoms # sphere\n\n")
        for i in range(0, x.size, 100000):
            j = min(x.size, i + 100000)
            f.write("".join(f"{q + 1} 1 {d:.17g} 0.318309886183791 {xq:.17g} {yq:.17g} 0\n"
                            for q, d, xq, yq in zip(range(i, j), 2.0 * r[i:j], x[i:j], y[i:j])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="jamkit run file (.h5)")
    ap.add_argument("k", type=int, help="images per side (K >= 1)")
    ap.add_argument("out", help="LAMMPS data file to write")
    ap.add_argument("--state", type=int, default=-1, help="state to tile (default: the last)")
    a = ap.parse_args()
    if a.k < 1:
        sys.exit(f"K = {a.k}: must be >= 1")
    x, y, r, lx, ly, s = read_state(a.run, a.state)
    tx, ty, tr, tlx, tly = tile(x, y, r, lx, ly, a.k)
    write_data(a.out, tx, ty, tr, tlx, tly, f"{a.run} state {s} tiled {a.k} x {a.k} ({x.size} -> {tx.size} disks)")
    print(f"tile_packing: {a.run} state {s}: {x.size} disks, box {lx:.6g} x {ly:.6g} -> {a.k} x {a.k} = {tx.size} disks, "
          f"box {tlx:.6g} x {tly:.6g} -> {a.out}")


if __name__ == "__main__":
    main()
