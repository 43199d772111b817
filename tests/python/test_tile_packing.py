"""bench/tile_packing.py (docs/scale.md, Measured here): the K x K tiling of a stored state, as a
LAMMPS data file that start.from reads; known answers on a hand-made state, the contacts of a
jamkit state repeated in every image, and jamkit reading the file as a start."""
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

from conftest import jamkit_cli

TILE = Path(__file__).resolve().parents[2] / "bench" / "tile_packing.py"


def tile(run, k, out, *extra):
    return subprocess.run([sys.executable, str(TILE), str(run), str(k), str(out), *extra],
                          capture_output=True, text=True)


def read_data(path):
    """(ids, diameters, x, y, (lx, ly)) of a data file written by tile_packing.py."""
    lines = Path(path).read_text().splitlines()
    n = int(lines[2].split()[0])
    xlo, xhi = map(float, lines[5].split()[:2])
    ylo, yhi = map(float, lines[6].split()[:2])
    start = lines.index("Atoms # sphere") + 2
    rows = [line.split() for line in lines[start:start + n]]
    assert len(rows) == n and all(len(r) == 7 for r in rows)
    return (np.array([int(r[0]) for r in rows]), np.array([float(r[2]) for r in rows]),
            np.array([float(r[4]) for r in rows]), np.array([float(r[5]) for r in rows]), (xhi - xlo, yhi - ylo))


def test_known_answer_three_disks(tmp_path):
    run = tmp_path / "three.h5"
    x, y, r = np.array([0.5, 3.25, 9.75]), np.array([1.0, 7.5, 2.125]), np.array([1.0, 0.8, 1.2])
    with h5py.File(run, "w") as f:
        for s, shift in (("0", 0.0), ("1", 0.5)):  # two states: the last is tiled unless --state
            g = f.create_group(f"states/{s}")
            g["x"], g["y"], g["radius"] = x + shift, y, r
            g.attrs["Lx"], g.attrs["Ly"] = 10.0, 8.0
    out = tmp_path / "t.data"
    p = tile(run, 3, out, "--state", "0")
    assert p.returncode == 0, p.stderr
    ids, d, tx, ty, (lx, ly) = read_data(out)
    assert (lx, ly) == (30.0, 24.0)
    assert list(ids) == list(range(1, 28))
    # Atom (b K + a) N + q + 1 is disk q shifted by (a Lx, b Ly).
    for b in range(3):
        for a in range(3):
            sl = slice((b * 3 + a) * 3, (b * 3 + a + 1) * 3)
            assert list(tx[sl]) == list(x + a * 10.0)
            assert list(ty[sl]) == list(y + b * 8.0)
            assert list(d[sl] / 2) == list(r)
    # The default is the last state.
    assert tile(run, 1, tmp_path / "last.data").returncode == 0
    assert list(read_data(tmp_path / "last.data")[2]) == list(x + 0.5)
    # Bad K or state: a message, no traceback.
    bad = tile(run, 0, tmp_path / "bad.data")
    assert bad.returncode != 0 and "K = 0" in bad.stderr
    bad = tile(run, 2, tmp_path / "bad.data", "--state", "5")
    assert bad.returncode != 0 and "--state 5" in bad.stderr


def overlapping_pairs(x, y, r, lx, ly):
    """Overlaps of every touching pair, minimum image, brute force."""
    dx = x[None, :] - x[:, None]
    dy = y[None, :] - y[:, None]
    dx -= lx * np.round(dx / lx)
    dy -= ly * np.round(dy / ly)
    ov = r[None, :] + r[:, None] - np.hypot(dx, dy)
    i, j = np.nonzero(np.triu(ov > 0, 1))
    return np.sort(ov[i, j])


def test_every_image_has_the_state_contacts_and_jamkit_reads_it(small_run, tmp_path):
    with h5py.File(small_run) as f:
        g = f["states"][str(len(f["states"]) - 1)]
        overlaps = np.asarray(g["contacts/overlap"])
        n = g["x"].size
    out = tmp_path / "t.data"
    p = tile(small_run, 2, out)
    assert p.returncode == 0, p.stderr
    _, d, x, y, (lx, ly) = read_data(out)
    assert x.size == 4 * n
    got = overlapping_pairs(x, y, d / 2, lx, ly)
    assert got.size == 4 * overlaps.size
    assert np.allclose(got, np.sort(np.tile(overlaps, 4)), rtol=0, atol=1e-12)
    # jamkit takes it as start.from (read, checked, written back by the export).
    scene = tmp_path / "s.toml"
    scene.write_text(f'[protocol]\nrelaxer = "damped"\ntol = 1e-4\n[start]\nfrom = "{out}"\n')
    jamkit_cli("export", "lammps", str(scene), "-o", str(tmp_path / "lmp"))
    text = (tmp_path / "lmp" / "init.data").read_text()
    assert f"{4 * n} atoms" in text
