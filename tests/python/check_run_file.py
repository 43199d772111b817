"""Reads a jamkit run file with h5py using only the required names of docs/run-file.md.

usage: check_run_file.py RUN.h5 N_STATES N_PARTICLES NC_0 [NC_1 ...]
Exits non-zero with a message if anything is missing or inconsistent.
"""
import sys

import h5py
import numpy as np

path, n_states, n_particles = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
ncs = [int(v) for v in sys.argv[4:]]
with h5py.File(path, "r") as f:
    # Fixed-length strings (format_version 2, docs/run-file.md) come back as bytes.
    scene = f.attrs["scene"]
    assert isinstance(scene, bytes), type(scene)
    scene = scene.decode()
    assert "n_particles" in scene, scene
    assert int(f.attrs["format_version"]) == 2 and f.attrs["format"].decode() == "jamkit-run"
    assert f["states/0"].attrs["termination"].decode() == "converged"
    states = f["states"]
    assert len(states) == n_states, (len(states), n_states)
    for k in range(n_states):
        g = states[str(k)]
        for name in ("x", "y", "radius", "angle"):
            assert g[name].shape == (n_particles,), (k, name, g[name].shape)
            assert np.all(np.isfinite(g[name][...]))
        for name in ("i", "j", "fn", "ft", "overlap"):
            assert g["contacts"][name].shape == (ncs[k],), (k, name)
        i, j = g["contacts/i"][...], g["contacts/j"][...]
        assert np.all(i < j) and np.all(i >= 0) and np.all(j < n_particles)
        for a in ("Lx", "Ly", "mean_overlap", "packing_fraction", "max_residual", "tol"):
            assert np.isfinite(float(g.attrs[a])), (k, a)
print("ok")
