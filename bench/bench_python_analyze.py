"""The analysis of an N = 14,200 packing from numpy (jamkit.Packing + jamkit.analyze) against the
command's in-process analysis of the same packing (`seconds.total` of `jamkit analyze --json`,
what network::analyze costs inside the command), docs/benchmarks.md "Python module".

usage: PYTHONPATH=build/python /usr/bin/python3 bench/bench_python_analyze.py build/apps/jamkit [REPEATS]

The packing is synthetic, as bench/bench_analyze.cpp's: a jittered, slightly polydisperse
triangular lattice of 142 x 100 disks (42,600 contacts) with seeded random forces (exponential
fn, |ft| <= mu fn). It is written to a run file with h5py for the command.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

import jamkit

jamkit_bin = sys.argv[1]
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 7
rng = np.random.default_rng(1)
cols, rows, a = 142, 100, 1.99
n = cols * rows
lx, ly = cols * a, rows * a * np.sqrt(3) / 2
q = np.arange(n)
cx, cy = q % cols, q // cols
x = ((cx + 0.5 * (cy % 2)) * a + rng.uniform(-1e-3, 1e-3, n)) % lx
y = (cy * a * np.sqrt(3) / 2 + rng.uniform(-1e-3, 1e-3, n)) % ly
radius = rng.uniform(0.999, 1.001, n)
# Three neighbours per disk: east, and the two above (offset rows shift by half a spacing).
east = cy * cols + (cx + 1) % cols
up = ((cy + 1) % rows) * cols
shift = cy % 2
ne = up + (cx + shift) % cols
nw = up + (cx + shift - 1) % cols
i = np.concatenate([q, q, q])
j = np.concatenate([east, ne, nw])
i, j = np.minimum(i, j), np.maximum(i, j)
dx = x[j] - x[i]; dx -= lx * np.round(dx / lx)
dy = y[j] - y[i]; dy -= ly * np.round(dy / ly)
overlap = radius[i] + radius[j] - np.hypot(dx, dy)
nc = len(i)
fn = rng.exponential(1e-3, nc)
fn[rng.random(nc) < 0.02] = 0.0
ft = 0.5 * fn * rng.uniform(-1, 1, nc)
limit = rng.random(nc) < 0.03
ft[limit] = 0.5 * fn[limit] * np.sign(rng.uniform(-1, 1, limit.sum()))
arrays = dict(lx=lx, ly=ly, x=x, y=y, radius=radius, angle=np.zeros(n), i=i.astype(np.int32),
              j=j.astype(np.int32), fn=fn, ft=ft, overlap=overlap)

d = tempfile.mkdtemp()
run = os.path.join(d, "big.h5")
with h5py.File(run, "w") as f:
    f.attrs["scene"] = "# bench_python_analyze.py\n"
    g = f.create_group("states/0")
    for k in ("x", "y", "radius", "angle"):
        g[k] = arrays[k]
    for k in ("i", "j", "fn", "ft", "overlap"):
        g["contacts/" + k] = arrays[k]
    g.attrs.update(Lx=lx, Ly=ly, mean_overlap=overlap.mean(), packing_fraction=0.9, max_residual=1e-9, tol=1e-8)

print(f"N = {n}, contacts {nc}, {repeats} repeats each, load average {os.getloadavg()[0]:.1f}; medians (min-max):")
for label, flags, kw in (("with the fits (the default)", [], {}), ("--no-fits / fits=False", ["--no-fits"], {"fits": False})):
    cli_total, cli_wall, py_pack, py_analyze, py_total_inside = [], [], [], [], []
    for r in range(repeats):
        out = os.path.join(d, "cli.json")
        t0 = time.perf_counter()
        subprocess.run([jamkit_bin, "-q", "analyze", run, "--mu", "0.5", "--json", out, *flags], check=True)
        cli_wall.append(time.perf_counter() - t0)
        cli = json.load(open(out))
        cli_total.append(cli["seconds"]["total"])
        t0 = time.perf_counter()
        p = jamkit.Packing(**arrays)
        t1 = time.perf_counter()
        res = jamkit.analyze(p, mu=0.5, **kw)
        t2 = time.perf_counter()
        py_pack.append(t1 - t0)
        py_analyze.append(t2 - t1)
        py_total_inside.append(res["seconds"]["total"])
        assert res["n_contacts"] == cli["n_contacts"] and res.get("fit_fn") == res.get("fit_fn")

    med = lambda v: float(np.median(v))
    print(f"{label}: Nc (force-bearing, non-rattler) {res['n_contacts']}")
    for name, v in (("command: whole process (read HDF5, analyse, write JSON)", cli_wall),
                    ("command: in-process analysis (seconds.total)", cli_total),
                    ("python: jamkit.Packing(**arrays) (copy + validate)", py_pack),
                    ("python: jamkit.analyze(p) wall (network, analysis, dict)", py_analyze),
                    ("python: its seconds.total", py_total_inside)):
        print(f"  {name:58s} {med(v) * 1e3:8.1f} ms  ({min(v) * 1e3:.1f}-{max(v) * 1e3:.1f})")
    ratio = med(py_analyze) / med(cli_total)
    ratio_all = med(np.array(py_analyze) + np.array(py_pack)) / med(cli_total)
    print(f"  analyze wall / command in-process: {ratio:.3f}; with the Packing construction: {ratio_all:.3f}")
