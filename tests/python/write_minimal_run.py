"""Writes a run file the way a user's own h5py script might: only the required names of docs/run-file.md,
float32 forces, no branch vectors, no provenance. An optional flaw makes it malformed.

usage: write_minimal_run.py OUT.h5 [no_radius|short_fn|bad_index|bad_name|nan_x|no_lx]
"""
import sys

import h5py
import numpy as np

out = sys.argv[1]
flaw = sys.argv[2] if len(sys.argv) > 2 else ""
with h5py.File(out, "w") as f:
    f.attrs["scene"] = "# made by hand\n"
    g = f.create_group("states/zero" if flaw == "bad_name" else "states/0")
    x = np.array([np.nan if flaw == "nan_x" else 2.0, 9.5, 0.5])
    g["x"] = x
    g["y"] = np.array([5.0, 5.0, 5.0])
    if flaw != "no_radius":
        g["radius"] = np.array([1.0, 0.52, 0.52])
    g["angle"] = np.zeros(3)
    c = g.create_group("contacts")
    c["i"] = np.array([0, 1], dtype=np.int32)
    c["j"] = np.array([1, 5 if flaw == "bad_index" else 2], dtype=np.int64)
    c["fn"] = np.array([0.5] if flaw == "short_fn" else [0.5, 0.04], dtype=np.float32)
    c["ft"] = np.array([0.0, 0.01])
    c["overlap"] = np.array([0.5, 0.04])
    if flaw != "no_lx":
        g.attrs["Lx"] = 10.0
    g.attrs["Ly"] = 10.0
    g.attrs["mean_overlap"] = 0.27
    g.attrs["packing_fraction"] = 0.05
    g.attrs["max_residual"] = 1e-9
    g.attrs["tol"] = 1e-8
