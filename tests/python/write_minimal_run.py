"""Writes a run file the way a user's own h5py script might: only the required names of docs/run-file.md,
float32 forces, no branch vectors, no provenance. An optional flaw makes it malformed.

usage: write_minimal_run.py [--format2] OUT.h5 [FLAW]
  --format2: the layout jamkit writes (docs/run-file.md, Checksums): the HDF5 1.10 format,
             fixed-length strings (numpy.bytes_), format_version = 2 (the fuzz seeds of
             tests/fuzz/corpus/run_file/); without it the file is as h5py writes by default
             (the earliest format, variable-length strings)
  shape flaws:   no_radius short_fn bad_index bad_name nan_x no_lx short_x float_index
  meaning flaws: dup_contact far_contact negative_overlap bad_overlap x_outside tiny_lx
                 neg_friction bad_branch
"""
import sys

import h5py
import numpy as np

args = sys.argv[1:]
format2 = "--format2" in args
args = [a for a in args if a != "--format2"]
out = args[0]
flaw = args[1] if len(args) > 1 else ""
with h5py.File(out, "w", libver=("v110", "latest") if format2 else "earliest") as f:
    if format2:
        f.attrs["scene"] = np.bytes_(b"# made by hand\n")
        f.attrs["format"] = np.bytes_(b"jamkit-run")
        f.attrs["format_version"] = np.int64(2)
    else:
        f.attrs["scene"] = "# made by hand\n"
    g = f.create_group("states/zero" if flaw == "bad_name" else "states/0")
    # Disks 0 (x = 8, r = 1) and 1 (x = 9.5, r = 0.52) overlap by 0.02; disks 1 and 2 (x = 0.5)
    # touch across the boundary, overlap 0.04.
    x = [np.nan if flaw == "nan_x" else 2.0 if flaw == "far_contact" else 8.0, 9.5,
         10.5 if flaw == "x_outside" else 0.5]
    g["x"] = np.array(x[:2] if flaw == "short_x" else x)
    g["y"] = np.array([5.0, 5.0, 5.0])
    if flaw != "no_radius":
        g["radius"] = np.array([1.0, 0.52, 0.52])
    g["angle"] = np.zeros(3)
    c = g.create_group("contacts")
    dup = flaw == "dup_contact"
    c["i"] = np.array([0.0, 1.0] if flaw == "float_index" else [0, 1, 0] if dup else [0, 1],
                      dtype=np.float64 if flaw == "float_index" else np.int32)
    c["j"] = np.array([1, 5 if flaw == "bad_index" else 2] + ([1] if dup else []), dtype=np.int64)
    c["fn"] = np.array([0.5] if flaw == "short_fn" else [0.5, 0.04] + ([0.5] if dup else []),
                       dtype=np.float32)
    c["ft"] = np.array([0.0, 0.01] + ([0.0] if dup else []))
    ov0 = -0.02 if flaw == "negative_overlap" else 0.05 if flaw == "bad_overlap" else 0.02
    c["overlap"] = np.array([ov0, 0.04] + ([0.02] if dup else []))
    if flaw == "bad_branch":
        c["branch_x"] = np.array([1.5, -9.0])
        c["branch_y"] = np.array([0.0, 0.0])
    if flaw == "neg_friction":
        g.attrs["friction"] = -0.5
    if flaw != "no_lx":
        g.attrs["Lx"] = 1e-3 if flaw == "tiny_lx" else 10.0
    g.attrs["Ly"] = 10.0
    g.attrs["mean_overlap"] = 0.27
    g.attrs["packing_fraction"] = 0.05
    g.attrs["max_residual"] = 1e-9
    g.attrs["tol"] = 1e-8
