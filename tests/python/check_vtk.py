"""Checks the VTK series written by `jamkit report --vtk` against the run file.

usage: check_vtk.py VTK_DIR RUN.h5 MU

Parses every file with xml.etree (well-formed XML), checks the piece counts against the run
(disks, contacts), that every DataArray holds count x components values, that the values are
the run's (radius, fn, ft, overlap, i, j), recomputes the net force and torque of every disk
and eta = |ft|/(mu fn) here with numpy (docs/run-file.md sign convention), and that states.pvd lists
both files of every state with increasing timesteps. MU = 0 means no eta array is expected.
"""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

vtk_dir, run, mu = sys.argv[1], sys.argv[2], float(sys.argv[3])


def arrays(node):
    out = {}
    for a in node.findall("DataArray"):
        assert a.get("format") == "ascii", a.attrib
        comp = int(a.get("NumberOfComponents", "1"))
        vals = np.array([float(v) for v in (a.text or "").split()])
        out[a.get("Name")] = (vals, comp)
    return out


def load(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "PolyData", path
    piece = root.find("PolyData/Piece")
    counts = {k: int(piece.get(k)) for k in ("NumberOfPoints", "NumberOfVerts", "NumberOfLines")}
    data = {}
    for section, n_key in (("PointData", "NumberOfPoints"), ("CellData", None)):
        node = piece.find(section)
        if node is None:
            continue
        n = counts[n_key] if n_key else counts["NumberOfVerts"] + counts["NumberOfLines"]
        for name, (vals, comp) in arrays(node).items():
            assert len(vals) == n * comp, (path, name, len(vals), n, comp)
            data[name] = vals.reshape(n, comp) if comp > 1 else vals
    pts, comp = arrays(piece.find("Points"))["Points"]
    assert comp == 3 and len(pts) == 3 * counts["NumberOfPoints"], path
    data["Points"] = pts.reshape(-1, 3)
    cells = piece.find("Verts") if counts["NumberOfVerts"] else piece.find("Lines")
    if cells is not None:
        c = arrays(cells)
        data["connectivity"], data["offsets"] = c["connectivity"][0], c["offsets"][0]
    return counts, data


with h5py.File(run, "r") as f:
    n_states = len(f["states"])
    pvd = ET.parse(os.path.join(vtk_dir, "states.pvd")).getroot()
    assert pvd.get("type") == "Collection"
    sets = pvd.findall("Collection/DataSet")
    assert len(sets) == 2 * n_states, (len(sets), n_states)
    times = [float(s.get("timestep")) for s in sets[::2]]
    assert all(b > a for a, b in zip(times, times[1:])), times
    for k in range(n_states):
        g = f[f"states/{k}"]
        assert sets[2 * k].get("file") == f"state_{k}_disks.vtp"
        assert sets[2 * k + 1].get("file") == f"state_{k}_contacts.vtp"
        lx, ly = float(g.attrs["Lx"]), float(g.attrs["Ly"])
        x, y, r = g["x"][...], g["y"][...], g["radius"][...]
        ci, cj = g["contacts/i"][...], g["contacts/j"][...]
        fn, ft, ov = g["contacts/fn"][...], g["contacts/ft"][...], g["contacts/overlap"][...]
        n, nc = len(x), len(fn)
        counts, d = load(os.path.join(vtk_dir, f"state_{k}_disks.vtp"))
        assert counts["NumberOfPoints"] == n and counts["NumberOfVerts"] == n, counts
        assert np.array_equal(d["Points"][:, 0], x) and np.array_equal(d["Points"][:, 1], y)
        assert np.array_equal(d["radius"], r)
        assert np.array_equal(d["offsets"], np.arange(1, n + 1))
        # Net contact force: on i -fn n + ft t, on j the opposite; torque r ft on both.
        dx, dy = x[cj] - x[ci], y[cj] - y[ci]
        dx -= lx * np.round(dx / lx)
        dy -= ly * np.round(dy / ly)
        L = np.hypot(dx, dy)
        nx, ny = dx / L, dy / L
        fx, fy = -fn * nx - ft * ny, -fn * ny + ft * nx
        F = np.zeros((n, 2))
        T = np.zeros(n)
        np.add.at(F[:, 0], ci, fx), np.add.at(F[:, 1], ci, fy)
        np.add.at(F[:, 0], cj, -fx), np.add.at(F[:, 1], cj, -fy)
        np.add.at(T, ci, r[ci] * ft), np.add.at(T, cj, r[cj] * ft)
        scale = max(fn.max() if nc else 1.0, 1e-300)
        assert np.allclose(d["net_force"][:, :2], F, rtol=0, atol=1e-12 * scale), "net force"
        assert np.allclose(d["torque"], T, rtol=0, atol=1e-12 * scale), "torque"
        z = np.bincount(np.concatenate([ci[fn > 0], cj[fn > 0]]), minlength=n)
        assert np.array_equal(d["coordination"], z)

        counts, c = load(os.path.join(vtk_dir, f"state_{k}_contacts.vtp"))
        assert counts["NumberOfLines"] == nc and counts["NumberOfPoints"] == 2 * nc, counts
        for name, want in (("i", ci), ("j", cj), ("fn", fn), ("ft", ft), ("overlap", ov)):
            assert np.array_equal(c[name], want), name
        if nc:
            p = c["Points"]
            assert np.allclose(p[0::2, 0], x[ci]) and np.allclose(p[1::2, 0], x[ci] + dx)
            assert np.allclose(p[1::2, 1], y[ci] + dy)
            assert np.array_equal(c["offsets"], 2 * np.arange(1, nc + 1))
        if mu > 0:
            assert np.allclose(c["eta"], np.abs(ft) / (mu * fn), rtol=1e-12), "eta"
        else:
            assert "eta" not in c
print(f"vtk: ok ({n_states} states)")
