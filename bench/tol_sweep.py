#!/usr/bin/python3
"""What accuracy costs in time (issue 3): the same scene generated at relaxation tolerances
tol = 1e-4 ... 1e-10, each run's wall / CPU time and MD steps, and how far <xi_n>, z, sigma of
f~n and R_f of each stored state move against the tightest tolerance (states matched by their
grid index: the same grid value first_mean_overlap * 10^(k / states_per_decade)).

    bench/tol_sweep.py                      # data/scenes/default.toml, N from the scene (1000)
    bench/tol_sweep.py --n 300 --tols 1e-4,1e-6,1e-8   # a quick look

Prints markdown tables (summary, then state by state) ready for docs/benchmarks.md. The runs
are single-threaded and one after the other; on a shared machine read the CPU column. The
"other seed" row (same scene, seed + 1, at the default tolerance) is the sample-to-sample
scale: a difference far below it is invisible in any statistic of one packing.

Needs a built jamkit (build/apps/jamkit or $JAMKIT); /usr/bin/python3 with h5py."""
import argparse
import re
import os
import sys

import h5py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import engine_study as es  # noqa: E402

OBS = [  # key in the analyze JSON, column title, relative?
    ("mean_overlap", "Δ⟨ξn⟩/⟨ξn⟩", True),
    ("z", "Δz", False),
    ("fn_sigma", "Δσ(f̃n)", False),
    ("rf_weak", "ΔR_f weak", False),
    ("rf_strong", "ΔR_f strong", False),
]



def deltas(a, ref):
    """Per matched grid index: the change of each observable of a against ref."""
    d = {}
    for k in sorted(set(a) & set(ref)):
        row = {}
        for key, _, rel in OBS:
            x, y = a[k].get(key), ref[k].get(key)
            row[key] = None if x is None or y is None else (x - y) / y if rel else x - y
        d[k] = row
    return d


def spread(vals):
    """'median / max' of |values| (None entries skipped)."""
    vals = sorted(abs(v) for v in vals if v is not None)
    if not vals:
        return "—"
    m = len(vals)
    med = vals[m // 2] if m % 2 else 0.5 * (vals[m // 2 - 1] + vals[m // 2])
    return f"{med:.1e} / {vals[-1]:.1e}"


def worst(d, key):
    return spread(r[key] for r in d.values())


def finish(args, base, run, state, xi, tol, name):
    """The stored state `state` of `run` relaxed further to `tol` at the same packing fraction:
    `jamkit generate` from start.from = run, start.state = state, with a one-state grid at
    first = target = 0.9 of its <xi_n>, so the protocol relaxes the start to tol, finds it
    beyond the target, takes one compression step of 1e-14 phi (its "tiny step") and stores it
    (any state within the window 10^(+-1/4) of the target is stored with states_per_decade = 1)."""
    o = dict(base)
    o[("start", "from")] = run
    o[("start", "state")] = state
    o[("protocol", "tol")] = tol
    o[("protocol", "first_mean_overlap")] = 0.9 * xi
    o[("protocol", "target_mean_overlap")] = 0.9 * xi
    o[("protocol", "states_per_decade")] = 1
    o[("protocol", "max_relax_steps")] = args.finish_max_steps
    r = es.generate(es.scene_with(args.scene, o), args.workdir, name, args.threads)
    st = es.analyze(r["path"], args.workdir)
    return r, st[0] if st else None


def finish_table(args, base, runs, tols, ref_tol):
    """Convergence error alone: each loose state against itself relaxed on to ref_tol."""
    print()
    print(f"Convergence error alone: each stored state against the same state relaxed on to tol = {ref_tol:.0e} "
          "(same packing, same path; median / largest |change| over the states, and the MD steps and CPU "
          "seconds the further relaxations took in total):")
    print()
    rows = []
    for tol in tols:
        if tol == ref_tol:
            continue
        r = runs[tol]
        changes = {key: [] for key, _, _ in OBS}
        steps, cpu, n, capped = 0, 0.0, 0, 0
        for k, s in sorted(r["grid"].items()):
            fr, fs = finish(args, base, r["path"], s["state"], s["mean_overlap"], ref_tol, f"finish-{tol:.0e}-{k}")
            if fs is None:
                continue
            n += 1
            capped += fr["exit_code"] == 3
            steps += fr["md_steps"]
            cpu += fr["cpu_s"]
            for key, _, rel in OBS:
                x, y = s.get(key), fs.get(key)
                if x is not None and y is not None:
                    changes[key].append((x - y) / y if rel else x - y)
        rows.append([f"{tol:.0e}", n, capped, steps, f"{cpu:.1f}"] + [spread(changes[key]) for key, _, _ in OBS])
        print(f"#   finished the {n} states of tol {tol:.0e}: {steps} MD steps", file=sys.stderr, flush=True)
    print(es.table(["tol", "states", f"hit max_relax_steps = {args.finish_max_steps}", "further MD steps", "CPU s"]
                   + [t for _, t, _ in OBS], rows))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=os.path.join(es.ROOT, "data", "scenes", "default.toml"))
    ap.add_argument("--tols", default="1e-4,1e-5,1e-6,1e-7,1e-8,1e-9",
                    help="comma-separated, loosest first; the last is the reference")
    ap.add_argument("--finish-max-steps", type=int, default=200000,
                    help="protocol.max_relax_steps of the re-relaxations to the tightest tol")
    ap.add_argument("--n", type=int, default=0, help="override system.n_particles (0: the scene's)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--workdir", default="/tmp/jamkit-tol-sweep")
    ap.add_argument("--no-seed-row", action="store_true", help="skip the other-seed reference run")
    ap.add_argument("--no-finish", action="store_true",
                    help="skip re-relaxing each loose state to the tightest tol (the convergence error alone)")
    args = ap.parse_args()
    tols = sorted((float(t) for t in args.tols.split(",")), reverse=True)
    os.makedirs(args.workdir, exist_ok=True)
    base = {}
    if args.n > 0:
        base[("system", "n_particles")] = args.n
    print(f"# Tolerance sweep: {os.path.relpath(args.scene, es.ROOT)}"
          + (f", n_particles = {args.n}" if args.n else "") + f", {args.threads} thread(s)")
    print(f"# machine: {es.machine_line()}")
    print(f"# command: {' '.join(sys.argv)}")

    runs = {}
    for tol in tols:
        o = dict(base)
        o[("protocol", "tol")] = tol
        r = es.generate(es.scene_with(args.scene, o), args.workdir, f"tol{tol:.0e}", args.threads)
        r["stored"] = es.state_attrs(r["path"])
        r["grid"] = es.by_grid(r["path"], es.analyze(r["path"], args.workdir))
        runs[tol] = r
        print(f"#   tol {tol:.0e}: {r['states']} states, {r['md_steps']} MD steps, {r['wall_s']:.1f} s wall, "
              f"{r['cpu_s']:.1f} s CPU, exit {r['exit_code']}", flush=True)
    ref_tol = tols[-1]
    ref = runs[ref_tol]["grid"]
    with h5py.File(runs[ref_tol]["path"]) as h:
        a = h["states"]["0"].attrs if "0" in h["states"] else None
        if a is not None:
            # The engine integrates displacements since the last neighbour-list build, so the
            # residual's floor is the rounding of the overlap xi = r_i + r_j - |d| (~eps 2 rbar
            # per contact), relative to <fn> = kn <xi_n> (linear law, kn = 1).
            floor = 2.0 ** -52 * 2.0 / float(a["mean_fn"])
            print(f"# rounding floor of the residual at the first state (eps 2 rbar / <fn>, kn = 1): {floor:.1e}")

    seed_row = None
    if not args.no_seed_row:
        with open(args.scene) as f:
            m = re.search(r"^\s*seed\s*=\s*(\d+)", f.read(), re.M)
        seed = int(m.group(1)) + 1 if m else 2
        o = dict(base)
        o[("system", "seed")] = seed
        o[("protocol", "tol")] = 1e-8
        r = es.generate(es.scene_with(args.scene, o), args.workdir, f"seed{seed}", args.threads)
        r["stored"] = es.state_attrs(r["path"])
        r["grid"] = es.by_grid(r["path"], es.analyze(r["path"], args.workdir))
        seed_row = (seed, r)
        print(f"#   seed {seed}, tol 1e-8: {r['states']} states, {r['md_steps']} MD steps, {r['wall_s']:.1f} s wall",
              flush=True)

    print()
    print(f"Whole runs: median / largest |change| over the matched states against the run at tol = {ref_tol:.0e} "
          f"({len(ref)} states; ⟨ξn⟩ relative, the others absolute):")
    print()
    header = ["tol", "states", "MD steps", "of which stored relaxations", "wall s", "CPU s", "max residual",
              "exit"] + [title for _, title, _ in OBS]
    rows = []
    for tol in tols:
        r = runs[tol]
        d = deltas(r["grid"], ref)
        rows.append([f"{tol:.0e}", r["states"], r["md_steps"], sum(s["steps"] for s in r["stored"]),
                     f"{r['wall_s']:.1f}", f"{r['cpu_s']:.1f}", es.fmt(r["max_residual"], ".2e"), r["exit_code"]]
                    + ["0" if tol == ref_tol else worst(d, key) for key, _, _ in OBS])
    if seed_row:
        seed, r = seed_row
        d = deltas(r["grid"], ref)
        rows.append([f"1e-08, seed {seed}", r["states"], r["md_steps"], sum(s["steps"] for s in r["stored"]),
                     f"{r['wall_s']:.1f}", f"{r['cpu_s']:.1f}", es.fmt(r["max_residual"], ".2e"), r["exit_code"]]
                    + [worst(d, key) for key, _, _ in OBS])
    print(es.table(header, rows))

    # State by state: the reference values, then each tolerance's change.
    ks = sorted(ref)
    print()
    print(f"Reference states (tol = {ref_tol:.0e}):")
    print()
    print(es.table(["grid k", "⟨ξn⟩", "z", "σ(f̃n)", "R_f weak", "R_f strong", "MD steps", "relax s"],
                   [[k, es.fmt(ref[k]["mean_overlap"], ".3e"), es.fmt(ref[k]["z"], ".4f"),
                     es.fmt(ref[k]["fn_sigma"], ".4f"), es.fmt(ref[k]["rf_weak"], ".4f"),
                     es.fmt(ref[k]["rf_strong"], ".4f"), runs[ref_tol]["stored"][ref[k]["state"]]["steps"],
                     f"{runs[ref_tol]['stored'][ref[k]['state']]['wall_s']:.2f}"] for k in ks]))
    others = [t for t in tols if t != ref_tol]
    for key, title, rel in OBS:
        print()
        print(f"{title} state by state against tol = {ref_tol:.0e}" + (" (relative)" if rel else "") + ":")
        print()
        cols = [f"{t:.0e}" for t in others] + ([f"seed {seed_row[0]}"] if seed_row else [])
        series = [deltas(runs[t]["grid"], ref) for t in others] + ([deltas(seed_row[1]["grid"], ref)] if seed_row else [])
        body = []
        for k in ks:
            body.append([k, es.fmt(ref[k]["mean_overlap"], ".2e")]
                        + [es.fmt(d[k][key], "+.1e") if k in d else "—" for d in series])
        print(es.table(["grid k", "⟨ξn⟩"] + cols, body))
    if not args.no_finish:
        finish_table(args, base, runs, tols, ref_tol)
    print()
    print("Steps of each stored relaxation (MD steps of the relaxation that produced the state):")
    print()
    body = []
    for k in ks:
        row = [k]
        for t in tols:
            g = runs[t]
            row.append(g["stored"][g["grid"][k]["state"]]["steps"] if k in g["grid"] else "—")
        body.append(row)
    print(es.table(["grid k"] + [f"{t:.0e}" for t in tols], body))


if __name__ == "__main__":
    main()
