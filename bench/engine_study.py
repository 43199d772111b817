"""Shared helpers of the engine studies in bench/ (tol_sweep.py, compare_relaxers.py,
friction_cost.py): scene overrides, timed `jamkit generate` runs, `jamkit analyze` per state,
markdown tables. Only the jamkit command and its documented outputs are used (docs/run-file.md,
docs/analysis-output.md), so the studies measure what a user would get.

Python: /usr/bin/python3 (Debian's numpy and h5py)."""
import json
import os
import re
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def jamkit_binary():
    """The built command: $JAMKIT or build/apps/jamkit of this checkout."""
    exe = os.environ.get("JAMKIT", os.path.join(ROOT, "build", "apps", "jamkit"))
    if not os.access(exe, os.X_OK):
        sys.exit(f"no jamkit binary at {exe}: build first (cmake -S . -B build && cmake --build build -j2) or set JAMKIT")
    return exe


def machine_line():
    """One line describing the machine and its load now (the numbers depend on both)."""
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    return f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} CPUs ({cpu}), load average {load}"


def override(scene_text, table, key, value):
    """Scene text with `[table] key = value` set: the existing line replaced, or the key added
    under its table (the table appended if missing). value is written as TOML (str quoted)."""
    lit = json.dumps(value) if isinstance(value, str) else repr(value).lower() if isinstance(value, bool) else repr(value)
    lines = scene_text.splitlines()
    current, header_at, out, done = None, None, [], False
    for line in lines:
        m = re.match(r"^\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            if current == table and not done:
                out.insert(header_at + 1, f"{key} = {lit}")
                done = True
            current = m.group(1).strip()
            if current == table:
                header_at = len(out)
        elif current == table and re.match(rf"^\s*{re.escape(key)}\s*=", line):
            line = f"{key} = {lit}"
            done = True
        out.append(line)
    if not done:
        if current == table:
            out.insert(header_at + 1, f"{key} = {lit}")
        else:
            out += ["", f"[{table}]", f"{key} = {lit}"]
    return "\n".join(out) + "\n"


def scene_with(path, overrides):
    """Text of the scene at path with overrides {(table, key): value} applied."""
    with open(path) as f:
        text = f.read()
    for (table, key), value in overrides.items():
        text = override(text, table, key, value)
    return text


_SUMMARY = re.compile(r"generate: (\d+) states .* (\d+) MD steps, ([0-9.]+) s, max residual ([0-9.eE+-]+|nan)")


def generate(scene_text, workdir, name, threads=1):
    """Runs `jamkit -q generate` on scene_text (written to workdir/name.toml) and returns
    {path, exit_code, wall_s, cpu_s, md_steps, states, max_residual}. cpu_s is the child's
    user + system time: on a shared machine the wall time includes waiting for a core."""
    scene = os.path.join(workdir, name + ".toml")
    run = os.path.join(workdir, name + ".h5")
    with open(scene, "w") as f:
        f.write(scene_text)
    if os.path.exists(run):
        os.remove(run)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([jamkit_binary(), "-q", "generate", scene, "-o", run, "--threads", str(threads)],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 3):
        sys.exit(f"jamkit generate {scene} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
    m = _SUMMARY.search(p.stdout)
    if not m:  # the summary line changed: fall back to what the run file records
        print(f"warning: no summary line from jamkit generate {scene}; steps from the run file",
              file=sys.stderr)
    return {
        "path": run,
        "exit_code": p.returncode,
        "wall_s": wall,
        "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "md_steps": int(m.group(2)) if m else _last_attr(run, "total_steps", -1),
        "states": int(m.group(1)) if m else _n_states(run),
        "max_residual": float(m.group(4)) if m else float("nan"),
        "stderr": p.stderr.strip(),
    }


def _n_states(run):
    import h5py
    with h5py.File(run) as h:
        return len(h["states"]) if "states" in h else 0


def _last_attr(run, key, default):
    """An attribute of the last stored state (total_steps counts up to that state only)."""
    import h5py
    with h5py.File(run) as h:
        ks = sorted(h["states"], key=int) if "states" in h else []
        return type(default)(h["states"][ks[-1]].attrs.get(key, default)) if ks else default


def analyze(run, workdir, hist=False):
    """`jamkit analyze RUN --all --json` (no fits): the list of state objects of
    docs/analysis-output.md. With hist, also the eta histogram of each state from a separate
    HDF5 file (the run file is not modified): state["eta_hist"] = (edges, density)."""
    base = os.path.splitext(os.path.basename(run))[0]
    js = os.path.join(workdir, base + ".analysis.json")
    cmd = [jamkit_binary(), "-q", "analyze", run, "--all", "--json", js, "--no-fits"]
    hist_path = os.path.join(workdir, base + ".hist.h5")
    if hist:
        if os.path.exists(hist_path):
            os.remove(hist_path)
        cmd += ["--hist", hist_path]
    else:
        cmd += ["--no-hist"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"jamkit analyze {run} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
    with open(js) as f:
        states = json.load(f)["states"]
    if hist:
        import h5py
        import numpy as np
        with h5py.File(hist_path) as h:
            for s in states:
                g = h[f"analysis/states/{s['state']}/hist_eta_lin"]
                s["eta_hist"] = (np.asarray(g["edges"]), np.asarray(g["density"]))
    return states


def by_grid(run, states):
    """Analysis objects keyed by the state's grid index (stored attribute; index if absent)."""
    import h5py
    out = {}
    with h5py.File(run) as h:
        for s in states:
            a = h["states"][str(s["state"])].attrs
            out[int(a["grid_index"]) if "grid_index" in a else int(s["state"])] = s
    return out


def text(v):
    """A string attribute as str: jamkit writes fixed-length strings, which h5py returns as
    bytes (docs/run-file.md); files of format 1 hold str."""
    return v.decode() if isinstance(v, bytes) else str(v)


def state_attrs(run):
    """Per stored state: steps, wall_s and max_residual as the engine recorded them."""
    import h5py
    out = []
    with h5py.File(run) as h:
        for k in sorted(h["states"], key=int):
            a = h["states"][k].attrs
            out.append({"steps": int(a["steps"]), "wall_s": float(a["wall_s"]),
                        "max_residual": float(a["max_residual"]), "termination": text(a.get("termination", b""))})
    return out


def fmt(v, spec):
    """A table cell: '—' for missing / null values."""
    if v is None or (isinstance(v, float) and v != v):
        return "—"
    return format(v, spec)


def table(header, rows, align=None):
    """A markdown table; align is a string of 'l' / 'r' per column (default: first l, rest r)."""
    align = align or "l" + "r" * (len(header) - 1)
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join("---" if a == "l" else "---:" for a in align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
