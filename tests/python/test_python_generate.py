"""jamkit.generate against `jamkit generate`: the same states from a dict as from the TOML,
each stored state given to the callback, Ctrl-C leaving a readable run (docs/python.md)."""
import os
import signal
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

import jamkit
from conftest import SMALL_SCENE, jamkit_cli

FIELDS = ("x", "y", "radius", "angle", "contacts/i", "contacts/j", "contacts/fn", "contacts/ft",
          "contacts/overlap", "contacts/spring")


def states(path):
    with h5py.File(path) as f:
        return [{name: f["states"][k][name][()] for name in FIELDS} | dict(f["states"][k].attrs)
                for k in sorted(f["states"], key=int)]


def test_generate_from_dict_writes_the_cli_states(small_run, tmp_path):
    seen = []
    report = jamkit.generate(SMALL_SCENE, tmp_path / "py.h5", threads=1,
                             on_state=lambda s: seen.append((s.index, s.mean_overlap, s.fn.copy())))
    cli, py = states(small_run), states(tmp_path / "py.h5")
    assert len(py) == len(cli) == 3
    assert report["termination"] == "target_reached" and report["states_total"] == 3
    for a, b in zip(cli, py):
        for name in FIELDS:
            assert np.array_equal(a[name], b[name]), name
        for attr in ("Lx", "Ly", "mean_overlap", "packing_fraction", "max_residual", "tol", "steps", "grid_index"):
            assert a[attr] == b[attr], attr
    # The callback saw every stored state, as stored.
    assert [k for k, _, _ in seen] == [0, 1, 2]
    for (k, xi, fn), b in zip(seen, py):
        assert xi == b["mean_overlap"] and np.array_equal(fn, b["contacts/fn"])
    # The run is a normal run file: the command continues it (nothing left to do).
    assert jamkit_cli("generate", "--resume", str(tmp_path / "py.h5")).returncode == 0
    # An existing output needs force=True, as -o needs --force.
    with pytest.raises(ValueError, match="--force"):
        jamkit.generate(SMALL_SCENE, tmp_path / "py.h5")


def test_scene_dict_bad_value_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match=r"system.n_particles = -5"):
        jamkit.generate({"system": {"n_particles": -5}}, tmp_path / "x.h5")
    with pytest.raises(ValueError, match=r"not a TOML value"):
        jamkit.generate({"system": {"n_particles": object()}}, tmp_path / "x.h5")
    assert not (tmp_path / "x.h5").exists()


def test_callback_error_stops_the_run_and_propagates(tmp_path):
    def fail(s):
        raise RuntimeError(f"stop at {s.index}")
    with pytest.raises(RuntimeError, match="stop at 0"):
        jamkit.generate(SMALL_SCENE, tmp_path / "cb.h5", on_state=fail)
    run = jamkit.open_run(tmp_path / "cb.h5")
    assert len(run) == 1 and run[0].n_contacts > 0


CHILD = textwrap.dedent("""
    import sys, jamkit
    scene = {"system": {"n_particles": 200, "seed": 5},
             "protocol": {"first_mean_overlap": 1e-5, "target_mean_overlap": 1e-1, "states_per_decade": 8}}
    try:
        jamkit.generate(scene, sys.argv[1], threads=1, on_state=lambda s: print("state", s.index, flush=True))
    except jamkit.Interrupted as e:
        print("interrupted:", e, e.report["states_total"], flush=True)
        sys.exit(130)
    print("finished", flush=True)
""")


def test_sigint_stops_generate_leaving_a_readable_run(tmp_path):
    out = tmp_path / "int.h5"
    env = dict(os.environ)
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env)
    first = p.stdout.readline()
    assert first.startswith("state 0"), first + p.stderr.read()
    p.send_signal(signal.SIGINT)
    rest, err = p.communicate(timeout=300)
    assert p.returncode == 130, rest + err
    assert "interrupted: interrupted after" in rest and "jamkit generate --resume" in rest
    n = int(rest.strip().split()[-1])
    run = jamkit.open_run(out)
    assert len(run) == n >= 1 and n < 33  # stopped before the target (33 states)
    for s in run.states:  # every stored state readable, checksums included
        assert s.n_contacts > 0 and s.info["termination"] == "converged"
    # No writer left behind: the lock file is gone and the command resumes the run.
    assert not os.path.exists(str(out) + ".lock")
    info = jamkit_cli("info", str(out))
    assert info.returncode == 0


def test_not_converged_is_an_exception_with_the_cli_line(tmp_path):
    scene = {"system": dict(SMALL_SCENE["system"]), "protocol": dict(SMALL_SCENE["protocol"], max_states=1)}
    with pytest.raises(jamkit.NotConverged) as e:
        jamkit.generate(scene, tmp_path / "py.h5", threads=1)
    assert str(e.value) == "stopped at protocol.max_states = 1 before the target <xi_n>"
    assert e.value.report["termination"] == "max_states" and e.value.report["states_total"] == 1
    assert len(jamkit.open_run(tmp_path / "py.h5")) == 1  # the stored state is kept
    (tmp_path / "s.toml").write_text(jamkit.scene_toml(scene))
    r = jamkit_cli("generate", str(tmp_path / "s.toml"), "-o", str(tmp_path / "cli.h5"), check=False)
    assert r.returncode == 3 and r.stderr.strip().endswith("jamkit generate: " + str(e.value))


def test_the_gil_is_released_while_the_engine_runs(tmp_path):
    import threading
    import time
    ticks, done = [], threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    try:
        jamkit.generate(SMALL_SCENE, tmp_path / "gil.h5", threads=1)
    finally:
        done.set()
        t.join()
    wall = time.perf_counter() - t0
    # A thread blocked on the GIL would not tick at all during the run; the largest gap
    # between ticks stays far below the run's wall time.
    gaps = np.diff(ticks)
    assert wall > 0.5 and len(ticks) > 20 and gaps.max() < 0.5 * wall
