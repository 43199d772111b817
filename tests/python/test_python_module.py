"""The Python module against the command (docs/python.md): the same JSON for the same packing,
state arrays as views of the run's state, every bad array a ValueError naming it."""
import json
import math

import h5py
import numpy as np
import pytest

import jamkit
from conftest import jamkit_cli

# Timings differ between two runs of the same computation; everything else must agree.
TIMINGS = {"seconds", "rank_s", "build_s", "total_s", "analyse_s", "distance_s", "ranges_s",
           "mean_range_s", "projection_s"}
# What the run file records about a state besides the packing (absent for a numpy Packing).
RUN_RECORD = {"state_mean_overlap", "max_residual", "max_torque_residual", "tol", "termination"}


def assert_same(a, b, path="", tol=1e-12):
    """Key by key: the same keys, strings/ints/bools/nulls equal, floats to `tol` (relative and absolute)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        ka = {k for k in a if k not in TIMINGS}
        kb = {k for k in b if k not in TIMINGS}
        assert ka == kb, f"{path}: keys differ: {sorted(ka ^ kb)}"
        for k in ka:
            assert_same(a[k], b[k], f"{path}.{k}", tol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for q, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{q}]", tol)
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, (int, float)) and isinstance(b, (int, float)), f"{path}: {a!r} vs {b!r}"
        assert math.isclose(a, b, rel_tol=tol, abs_tol=tol), f"{path}: {a!r} vs {b!r}"
    else:
        assert type(a) is type(b) and a == b, f"{path}: {a!r} vs {b!r}"


def read_arrays(path, k=-1):
    with h5py.File(path) as f:
        ks = sorted(f["states"], key=int)
        s = f["states"][ks[k]]
        c = s["contacts"]
        return dict(lx=float(s.attrs["Lx"]), ly=float(s.attrs["Ly"]), x=s["x"][()], y=s["y"][()],
                    radius=s["radius"][()], angle=s["angle"][()], i=c["i"][()], j=c["j"][()],
                    fn=c["fn"][()], ft=c["ft"][()], overlap=c["overlap"][()])


def write_minimal_run(path, a):
    """The packing as a user's own h5py script writes it: the required names only."""
    with h5py.File(path, "w") as f:
        f.attrs["scene"] = "# written by test_python_module.py\n"
        g = f.create_group("states/0")
        for name in ("x", "y", "radius", "angle"):
            g[name] = a[name]
        for name in ("i", "j", "fn", "ft", "overlap"):
            g["contacts/" + name] = a[name]
        g.attrs["Lx"], g.attrs["Ly"] = a["lx"], a["ly"]
        g.attrs["mean_overlap"] = float(np.mean(a["overlap"]))
        g.attrs["packing_fraction"] = float(np.sum(np.pi * a["radius"] ** 2) / (a["lx"] * a["ly"]))
        g.attrs["max_residual"], g.attrs["tol"] = 1e-9, 1e-8


@pytest.fixture(scope="module")
def own(small_run, tmp_path_factory):
    """The last state's arrays, as numpy arrays, and the same written to a minimal run file."""
    a = read_arrays(small_run)
    path = tmp_path_factory.mktemp("own") / "own.h5"
    write_minimal_run(path, a)
    return a, path


def cli_json(tmp_path, *args):
    out = tmp_path / "out.json"
    jamkit_cli(*args, "--json", str(out))
    return json.loads(out.read_text())


def test_analyze_numpy_packing_equals_cli_json(own, tmp_path):
    a, path = own
    cli = cli_json(tmp_path, "analyze", str(path), "--mu", "0.5", "--rigidity")
    py = jamkit.analyze(jamkit.Packing(**a), mu=0.5, rigidity=True)
    # The CLI names its input and records the run's attributes; the Packing has neither.
    assert set(cli) - set(py) == RUN_RECORD
    assert py["source"] == "Packing" and py["state"] is None
    assert cli["state"] == 0
    common = {k: v for k, v in cli.items() if k not in RUN_RECORD | {"source", "state"}}
    assert_same({k: v for k, v in py.items() if k not in {"source", "state"}}, common)
    # Real content, not two empty objects: a jammed frictional state with fits.
    assert py["n_contacts"] > 200 and py["z"] > 3 and py["fit_fn"]["converged"] in (True, False)
    assert py["rigidity"]["rank"] > 0


def test_analyze_state_equals_cli_json_exactly(small_run, tmp_path):
    run = jamkit.open_run(small_run)
    cli = cli_json(tmp_path, "analyze", str(small_run), "--state", "1", "--bootstrap", "20", "--bins", "30")
    py = jamkit.analyze(run[1], bootstrap=20, bins=30)
    assert_same(py, cli)
    assert py["source"] == str(small_run) and py["state"] == 1 and py["friction_source"] == "state attribute"


def test_analyze_options_are_the_flags(small_run, tmp_path):
    run = jamkit.open_run(small_run)
    cli = cli_json(tmp_path, "analyze", str(small_run), "--no-fits", "--mu", "0", "--rattler-min-contacts", "3",
                   "--mobilized-threshold", "0.9", "--log-min", "0.001", "--eta-bins", "7")
    py = jamkit.analyze(run[-1], fits=False, mu=0.0, rattler_min_contacts=3, mobilized_threshold=0.9,
                        log_min=1e-3, eta_bins=7)
    assert_same(py, cli)
    assert "fit_fn" not in py and py["frictional"] is False


def test_rigidity_and_indeterminacy_equal_cli_json(small_run, tmp_path):
    run = jamkit.open_run(small_run)
    assert_same(jamkit.rigidity(run[-1]), cli_json(tmp_path, "rigidity", str(small_run)))
    ind = jamkit.indeterminacy(run[-1], contacts=3, threads=1)
    assert_same(ind, cli_json(tmp_path, "indeterminacy", str(small_run), "--contacts", "3", "--threads", "1"), tol=1e-9)
    assert ind["n_sampled"] == 3 and len(ind["ranges"]) == 3


def test_indeterminacy_of_listed_contacts(small_run):
    s = jamkit.open_run(small_run)[-1]
    sampled = jamkit.indeterminacy(s, contacts=3, threads=1)
    picked = [r["contact"] for r in sampled["ranges"]]
    # exactly the contacts asked for (in any order), with the ranges the sample found for them
    listed = jamkit.indeterminacy(s, contacts=list(reversed(picked)), threads=1)
    assert [r["contact"] for r in listed["ranges"]] == picked
    for a, b in zip(listed["ranges"], sampled["ranges"]):
        assert a["fn_min"] == pytest.approx(b["fn_min"], abs=1e-9)
        assert a["fn_max"] == pytest.approx(b["fn_max"], abs=1e-9)
    with pytest.raises(ValueError, match="contacts = 999999"):
        jamkit.indeterminacy(s, contacts=[999999], threads=1)
    with pytest.raises(ValueError, match="listed twice"):
        jamkit.indeterminacy(s, contacts=[picked[0], picked[0]], threads=1)
    with pytest.raises(ValueError, match="empty list"):
        jamkit.indeterminacy(s, contacts=[], threads=1)


def test_fits_equal_the_analysis_fits(small_run):
    s = jamkit.open_run(small_run)[-1]
    d = jamkit.analyze(s, bootstrap=10)
    fn = s.fn[s.fn > 0]
    ft = np.abs(s.ft[s.fn > 0])
    # The analysis's mean sums in order (docs/analysis.md); np.mean sums pairwise, whose last
    # bits differ, and the fits amplify that to ~1e-7. np.cumsum sums in order.
    mean = lambda v: np.cumsum(v)[-1] / len(v)
    f = jamkit.fit_fn(fn / mean(fn), bootstrap=10)
    t = jamkit.fit_ft(ft / mean(ft), bootstrap=10)
    assert set(f) == {"fit_weights", "fit_fn", "fit_fn_exp", "fit_fn_gauss"} and set(t) == {"fit_weights", "fit_ft"}
    for k in ("fit_fn", "fit_fn_exp", "fit_fn_gauss"):
        assert_same(f[k], d[k], k)
    assert_same(t["fit_ft"], d["fit_ft"], "fit_ft")
    assert d["fit_ft"]["b"] is not None and f["fit_weights"] == d["fit_weights"] == "mighell"
    with pytest.raises(ValueError, match="fit_weights = x"):
        jamkit.fit_fn(fn, fit_weights="x")


def test_state_arrays_are_views_of_the_state(small_run):
    run = jamkit.open_run(small_run)
    assert len(run) == 3 and run.provenance["seed"] == 3 and "n_particles = 200" in run.scene
    s = run[-1]
    a = read_arrays(small_run)
    for name in ("x", "y", "radius", "angle", "i", "j", "fn", "ft", "overlap"):
        v = getattr(s, name)
        assert np.array_equal(v, a[name]), name
        assert not v.flags.writeable, name
        assert v.base is not None, name  # a view, kept alive by the state
        # Two reads give two views of the same memory: nothing is copied.
        assert np.shares_memory(v, getattr(s, name)), name
    # Positions, radii, angles: one contiguous array each. Contacts: records (i, j, fn, ft,
    # overlap, branch vector, spring) of 56 bytes, so each field is a strided view into them.
    assert s.x.flags.c_contiguous and s.x.strides == (8,)
    assert s.fn.strides == (56,) and s.i.strides == (56,) and s.i.dtype == np.int32
    assert np.may_share_memory(s.fn, s.ft) and not np.shares_memory(s.fn, s.ft)
    # The view outlives the state object it came from.
    fn = run[-1].fn
    assert np.array_equal(fn, a["fn"])
    assert s.lx == a["lx"] and s.n_particles == 200 and s.index == 2
    with h5py.File(small_run) as f:
        g = f["states/2"]
        for name in ("mean_overlap", "packing_fraction", "max_residual", "tol"):
            assert getattr(s, name) == g.attrs[name], name
        assert s.info["termination"] == "converged"
    with pytest.raises(IndexError):
        run[3]
    assert run[-3].index == 0


def test_packing_copies_once_and_views_its_copy(own):
    a, _ = own
    p = jamkit.Packing(**a)
    assert not np.shares_memory(p.x, a["x"])  # copied into jamkit's layout once
    assert np.shares_memory(p.x, p.x) and np.array_equal(p.fn, a["fn"])
    assert np.allclose(p.branch_x, (a["x"][a["j"]] - a["x"][a["i"]] + a["lx"] / 2) % a["lx"] - a["lx"] / 2)
    q = jamkit.Packing(**{k: v for k, v in a.items() if k != "angle"})
    assert np.array_equal(q.angle, np.zeros(len(a["x"])))


def bad(a, **changes):
    b = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in a.items()}
    for k, v in changes.items():
        b[k] = v(b[k]) if callable(v) else v
    return b


def setitem(k, v):
    def f(arr):
        arr = arr.copy()
        arr[k] = v
        return arr
    return f


@pytest.mark.parametrize("changes, message", [
    (dict(y=lambda v: v[:-1]), r"^Packing: y = 199 entries: x has 200"),
    (dict(radius=lambda v: v[:-1]), r"^Packing: radius = 199 entries"),
    (dict(angle=lambda v: v[:5]), r"^Packing: angle = 5 entries"),
    (dict(fn=lambda v: v[:-1]), r"^Packing: contacts/fn = \d+ entries: expected \d+ \(as many as contacts/i\)"),
    (dict(j=lambda v: v[:-1]), r"^Packing: contacts/j = \d+ entries"),
    (dict(ft=lambda v: v[:-1]), r"^Packing: contacts/ft = "),
    (dict(overlap=lambda v: v[:-1]), r"^Packing: contacts/overlap = "),
    (dict(x=setitem(7, np.nan)), r"^Packing: x\[7\] = nan: must be finite"),
    (dict(y=setitem(3, np.inf)), r"^Packing: y\[3\] = inf: must be finite"),
    (dict(radius=setitem(4, np.nan)), r"^Packing: radius\[4\] = nan: must be finite"),
    (dict(angle=setitem(2, -np.inf)), r"^Packing: angle\[2\] = -inf: must be finite"),
    (dict(fn=setitem(5, np.nan)), r"^Packing: contacts/fn\[5\] = nan: must be finite"),
    (dict(ft=setitem(6, np.inf)), r"^Packing: contacts/ft\[6\] = inf: must be finite"),
    (dict(overlap=setitem(1, np.nan)), r"^Packing: contacts/overlap\[1\] = nan"),
    (dict(radius=setitem(9, 0.0)), r"^Packing: radius\[9\] = 0: must be > 0"),
    (dict(radius=setitem(9, -1.0)), r"^Packing: radius\[9\] = -1: must be > 0"),
    (dict(j=setitem(2, 200)), r"^Packing: contacts/j\[2\] = 200: particle index out of range \[0, 200\)"),
    (dict(i=setitem(0, -1)), r"^Packing: contacts/i\[0\] = -1: particle index out of range"),
    (dict(i=lambda v: v.astype(np.int64) + np.where(np.arange(len(v)) == 4, 2**40, 0)),
     r"^Packing: contacts/i\[4\] = 1099511627\d+: particle index out of range"),
    (dict(i=lambda v: v.astype(float)), r"^Packing: contacts/i = dtype float64: must be an integer array"),
    (dict(x=lambda v: np.stack([v, v])), r"^Packing: x = shape \(2, 200\): must be one-dimensional"),
    (dict(fn=lambda v: np.array(["a"] * len(v))), r"^Packing: contacts/fn = dtype <U1: must be a real number array"),
    (dict(lx=-1.0), r"^Packing: Lx = -1: box length must be finite and > 0"),
    (dict(ly=np.nan), r"^Packing: Ly = nan: box length must be finite and > 0"),
    (dict(x=setitem(0, 1e300)), r"^Packing: x\[0\] = 1e\+300: position outside the box \[0, "),
    (dict(overlap=setitem(0, 0.5)), r"^Packing: contacts/overlap\[0\] = 0.5: disagrees with the positions"),
])
def test_bad_arrays_raise_value_error_naming_them(own, changes, message):
    a, _ = own
    with pytest.raises(ValueError, match=message):
        jamkit.Packing(**bad(a, **changes))


def test_self_contact_and_duplicate_pair(own):
    a, _ = own
    b = bad(a, j=lambda v: np.where(np.arange(len(v)) == 3, a["i"][3], v))
    with pytest.raises(ValueError, match=r"^Packing: contacts/j\[3\] = \d+: a disk cannot touch itself"):
        jamkit.Packing(**b)
    c = {k: (np.concatenate([v, v[:1]]) if k in ("i", "j", "fn", "ft", "overlap") else v) for k, v in a.items()}
    with pytest.raises(ValueError, match=r"^Packing: contacts\[\d+\] = \(\d+, \d+\): the pair is listed twice"):
        jamkit.Packing(**c)


def test_bad_input_message_is_the_cli_message(tmp_path, own):
    a, path = own
    # A run file with no mu anywhere (no friction attribute, no scene): the same line as the
    # command's exit-2 message.
    path = tmp_path / "no_mu.h5"
    write_minimal_run(path, a)
    with h5py.File(path, "a") as f:
        del f.attrs["scene"]
    r = jamkit_cli("analyze", str(path), check=False)
    assert r.returncode == 2
    with pytest.raises(ValueError) as e:
        jamkit.analyze(jamkit.open_run(path)[0])
    assert r.stderr.strip() == "jamkit: error: " + str(e.value)
    bad_scene = tmp_path / "bad.toml"
    bad_scene.write_text("[system]\nn_particles = -4\n")
    r = jamkit_cli("generate", str(bad_scene), "-o", str(tmp_path / "x.h5"), check=False)
    assert r.returncode == 2
    with pytest.raises(ValueError) as e:
        jamkit.generate(bad_scene, tmp_path / "y.h5")
    assert r.stderr.strip() == "jamkit: error: " + str(e.value)
    with pytest.raises(ValueError, match="mu = -1: must be finite and >= 0"):
        jamkit.analyze(jamkit.open_run(path)[0], mu=-1.0)
    with pytest.raises(ValueError, match="analysis options"):
        jamkit.analyze(jamkit.open_run(path)[0], mu=0.5, bins=0)


ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
ATOMS, CONTACTS = ROOT / "data/lammps/atoms.dump", ROOT / "data/lammps/contacts.dump"


def test_lammps_snapshot_equals_cli_json(tmp_path):
    p = jamkit.read_lammps(ATOMS, CONTACTS, mu=0.5)
    assert p.n_particles == 200 and p.n_contacts == 346 and p.friction == 0.5
    cli = cli_json(tmp_path, "analyze", "--lammps-atoms", str(ATOMS), "--lammps-contacts", str(CONTACTS), "--mu", "0.5")
    assert_same(jamkit.analyze(p), cli)
    cli = cli_json(tmp_path, "rigidity", "--lammps-atoms", str(ATOMS), "--lammps-contacts", str(CONTACTS), "--mu", "0.5")
    assert_same(jamkit.rigidity(p), cli)
    # The fixture's numbers (data/lammps/README.md).
    a = jamkit.analyze(p)
    assert (a["n_rattlers"], a["n_contacts"], a["triangles"]) == (10, 346, 54)


def test_worked_example_runs_and_agrees_with_the_lammps_reader(tmp_path):
    import subprocess
    import sys
    out = tmp_path / "pfn.png"
    r = subprocess.run([sys.executable, str(ROOT / "python/examples/pfn_from_arrays.py"), str(ATOMS), str(CONTACTS),
                        str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10000
    # The packing rebuilt from numpy arrays is the one the LAMMPS reader makes.
    a = jamkit.analyze(jamkit.read_lammps(ATOMS, CONTACTS, mu=0.5))
    assert f"rattlers {a['n_rattlers']}, Nc = {a['n_contacts']}, z = {a['z']:.3f}" in r.stdout
    assert f"delta = {a['fit_fn']['delta']:.3f}" in r.stdout
