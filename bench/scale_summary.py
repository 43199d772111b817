#!/usr/bin/python3
"""The tables of docs/scale.md ("Measured here") from the files bench/scale_run.sh wrote.

    /usr/bin/python3 bench/scale_summary.py jamkit OUT_PREFIX N
    /usr/bin/python3 bench/scale_summary.py lammps OUT_PREFIX N EXPORT_DIR

Per stored state: MD steps and the wall time of its relaxations (jamkit: the state's wall_s in
OUT.h5; LAMMPS: the sum of its "Loop time" lines in log.lammps), CPU s = the CPU ticks of the
engine's processes (all threads and ranks, OUT.samples, interpolated) over the last that-many
seconds before the state was stored (jamkit: from the state's total_wall_s and the run's end;
LAMMPS: the modification time of state-k.atoms, written right after the relaxation), ns per
particle-step from that CPU time. Runs shorter than a few samples (N = 1e4): the whole
process's CPU share instead. Per run: CPU and wall of the whole process (OUT.time), peak resident memory (the largest
sampled sum over the ranks for LAMMPS, /usr/bin/time's maximum for jamkit), the load average.
A run stopped at its budget: the relaxation it was in, from LAMMPS's thermo lines.
"""
import re
import sys
from pathlib import Path

import h5py


def time_v(path):
    t = Path(path).read_text()
    g = lambda k: re.search(k + r": (\S+)", t).group(1)
    el = g(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\)").split(":")
    wall = sum(float(x) * 60 ** i for i, x in enumerate(reversed(el)))
    return {"cpu": float(g("User time \\(seconds\\)")) + float(g("System time \\(seconds\\)")), "wall": wall,
            "maxrss_kb": int(g("Maximum resident set size \\(kbytes\\)")), "pct": g("Percent of CPU this job got")}


def samples(path):
    rows = [tuple(map(float, l.split())) for l in Path(path).read_text().splitlines() if l and l[0] != "#"]
    return rows  # (unix time, load1, rss kB summed, cpu ticks summed)


def share(rows, stepping_wall):
    """CPU cores used over the last stepping_wall seconds of the run (ticks are 1/100 s)."""
    if len(rows) < 2:
        return None
    end = rows[-1]
    t0 = end[0] - stepping_wall
    first = min(rows, key=lambda r: abs(r[0] - t0))
    if end[0] - first[0] < 4.0:
        return None
    return (end[3] - first[3]) / 100.0 / (end[0] - first[0])


def ticks_at(rows, t):
    """CPU seconds of the engine's processes at unix time t (linear between samples)."""
    for a, b in zip(rows, rows[1:]):
        if a[0] <= t <= b[0]:
            return (a[3] + (b[3] - a[3]) * (t - a[0]) / (b[0] - a[0])) / 100.0
    return (rows[0][3] if t < rows[0][0] else rows[-1][3]) / 100.0


def end_time(path):
    """Unix time of the run's end (the '# end' line of OUT.samples)."""
    import datetime
    for l in Path(path).read_text().splitlines():
        if l.startswith("# end "):
            iso = l.split()[2]
            return datetime.datetime.strptime(iso, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=datetime.timezone.utc).timestamp()
    return None


def main():
    kind, prefix, n = sys.argv[1], sys.argv[2], int(float(sys.argv[3]))
    tv, rows = time_v(prefix + ".time"), samples(prefix + ".samples")
    states = []  # (steps, wall)
    ends = []    # unix time at which each state's relaxation ended
    extra = ""
    if kind == "jamkit":
        with h5py.File(prefix + ".h5") as f:
            for k in sorted(f["states"], key=int):
                a = f["states"][k].attrs
                states.append((int(a["steps"]), float(a["wall_s"])))
                ends.append(float(a["total_wall_s"]))
        log = Path(prefix + ".log").read_text()
        m = re.search(r"seconds: ([\d.]+) wall = relaxation ([\d.]+)", log)
        stepping = float(m.group(2)) if m else None
        t_end = end_time(prefix + ".samples")
        ends = [t_end - (float(m.group(1)) - e) for e in ends] if m and t_end else []
        steps_all = re.search(r"MD steps (\d+)", log)
        total_steps = int(steps_all.group(1)) if steps_all else sum(s for s, _ in states)
        peak = tv["maxrss_kb"]
    else:
        d = Path(sys.argv[4])
        log = (d / "log.lammps").read_text().splitlines()
        loops = [(float(m.group(1)), int(m.group(2))) for l in log
                 if (m := re.match(r"Loop time of (\S+) on \d+ procs for (\d+) steps", l))]
        acc_w = acc_s = 0.0
        for l in log:
            if (m := re.match(r"Loop time of (\S+) on \d+ procs for (\d+) steps", l)):
                acc_w += float(m.group(1)); acc_s += int(m.group(2))
            elif l.startswith("jamkit-state "):
                k = int(l.split()[1])
                states.append((int(acc_s), acc_w)); acc_w = acc_s = 0.0
                ends.append((d / f"state-{k}.atoms").stat().st_mtime)
        stepping = sum(w for w, _ in loops)
        total_steps = sum(s for _, s in loops)
        # A run stopped in a relaxation: its last thermo row (step res tres xi z).
        thermo = [l.split() for l in log if re.match(r"^\s+\d+\s+\S+\s+\S+\s+\S+\s+\S+\s*$", l)]
        if not any(l.startswith("jamkit-end") for l in log) and thermo:
            last = thermo[-1]
            extra = (f"stopped in a relaxation: LAMMPS step {last[0]}, res {float(last[1]):.3g}, "
                     f"tres {float(last[2]):.3g}, <xi_n> {float(last[3]):.5g}, z {last[4]}; "
                     f"{acc_s:.0f} steps in completed runs since the last state")
        peak = max([r[2] for r in rows] + [tv["maxrss_kb"]])
    cores = share(rows, stepping) if stepping else None
    if cores is None:
        cores = tv["cpu"] / tv["wall"]
    load = [r[1] for r in rows] or [float("nan")]
    print(f"{kind} {prefix} N={n}: load average {min(load):.2f}-{max(load):.2f} (mean {sum(load) / len(load):.2f}); "
          f"process: {tv['cpu']:.1f} s CPU in {tv['wall']:.1f} s wall ({tv['pct']}); stepping phase "
          f"{stepping if stepping is not None else float('nan'):.1f} s wall at {cores:.2f} cores; "
          f"peak RSS {peak * 1024 / 1e6:.1f} MB = {peak * 1024 / n:.0f} B/particle; MD steps {total_steps}; "
          f"whole process {tv['cpu'] * 1e9 / (n * max(total_steps, 1)):.0f} ns CPU per particle-step")
    print("| state | MD steps | wall s | CPU s | ns/particle-step (wall) | ns/particle-step (CPU) |")
    long_run = len(rows) > 1 and rows[-1][0] - rows[0][0] > 60.0 and len(ends) == len(states)
    for k, (s, w) in enumerate(states):
        c = ticks_at(rows, ends[k]) - ticks_at(rows, ends[k] - w) if long_run else w * cores
        print(f"| {k} | {s:,} | {w:.2f} | {c:.2f} | {w * 1e9 / (n * s):.0f} | {c * 1e9 / (n * s):.0f} |")
    if extra:
        print(extra)


if __name__ == "__main__":
    main()
