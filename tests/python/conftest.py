"""Fixtures of the Python module's tests (tests/python/test_python_*.py), run by CTest with
/usr/bin/python3 -m pytest; PYTHONPATH holds build/python, JAMKIT_BINARY the jamkit command."""
import os
import subprocess

import pytest

JAMKIT = os.environ.get("JAMKIT_BINARY", "jamkit")

# N = 200, three states from <xi_n> = 1e-5 to 1e-4: a few seconds.
SMALL_SCENE = {
    "system": {"n_particles": 200, "seed": 3},
    "protocol": {"first_mean_overlap": 1e-5, "target_mean_overlap": 1e-4, "states_per_decade": 2},
}
# The same scene as a TOML file, written by hand (not by jamkit.scene_toml).
SMALL_TOML = """[system]
n_particles = 200
seed = 3
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-4
states_per_decade = 2
"""


def jamkit_cli(*args, check=True):
    r = subprocess.run([JAMKIT, "-q", *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"jamkit {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """A run of SMALL_TOML written by the command."""
    d = tmp_path_factory.mktemp("run")
    (d / "small.toml").write_text(SMALL_TOML)
    jamkit_cli("generate", str(d / "small.toml"), "-o", str(d / "run.h5"))
    return d / "run.h5"
