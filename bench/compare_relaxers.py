#!/usr/bin/python3
"""FIRE against damped dynamics on the same compression (issue 3): with friction the relaxed
state depends on the path, so the relaxer is part of the physics. Runs one scene (same seed,
same placement) with protocol.relaxer = "fire" and = "damped", analyses every stored state with
`jamkit analyze`, and prints state by state (matched by grid index) phi, z, R_f, the moments of
f~n and P(eta), plus wall time and MD steps of each run.

    bench/compare_relaxers.py                         # default scene at N = 500, seeds 1 and 2
    bench/compare_relaxers.py --figure docs/figures/relaxers.png

Both relaxers run for --seeds seeds (default 2): the seed-to-seed differences are the
sample-to-sample scale, and a FIRE-damped difference counts as the relaxer's only when it has
the same sign for every seed and exceeds that scale.

Needs a built jamkit (build/apps/jamkit or $JAMKIT); /usr/bin/python3 with numpy, h5py
(matplotlib for --figure)."""
import argparse
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import engine_study as es  # noqa: E402

MOBILIZED = 0.99  # eta above this is fully mobilized (jamkit analyze's default)



def eta_summary(s):
    """From the eta histogram (density on [0, 1]): mean eta and the mass per quarter."""
    edges, dens = s["eta_hist"]
    w = np.diff(edges)
    c = 0.5 * (edges[1:] + edges[:-1])
    mass = dens * w
    quarters = [float(mass[(c >= a) & (c < a + 0.25)].sum()) for a in (0.0, 0.25, 0.5, 0.75)]
    return float((c * mass).sum()), quarters


def tv_distance(a, b):
    """Total-variation distance 1/2 sum |p_a - p_b| of two eta histograms on the same bins."""
    (ea, da), (eb, db) = a["eta_hist"], b["eta_hist"]
    assert np.array_equal(ea, eb)
    return 0.5 * float(np.abs((da - db) * np.diff(ea)).sum())


def run_one(scene, overrides, workdir, name, threads):
    r = es.generate(es.scene_with(scene, overrides), workdir, name, threads)
    r["stored"] = es.state_attrs(r["path"])
    r["grid"] = es.by_grid(r["path"], es.analyze(r["path"], workdir, hist=True))
    print(f"#   {name}: {r['states']} states, {r['md_steps']} MD steps, {r['wall_s']:.1f} s wall, "
          f"{r['cpu_s']:.1f} s CPU, exit {r['exit_code']}", flush=True)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=os.path.join(es.ROOT, "data", "scenes", "default.toml"))
    ap.add_argument("--n", type=int, default=500, help="system.n_particles (0: the scene's)")
    ap.add_argument("--target", type=float, default=0.0, help="protocol.target_mean_overlap (0: the scene's)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--workdir", default="/tmp/jamkit-relaxers")
    ap.add_argument("--seeds", type=int, default=2,
                    help="run both relaxers for this many seeds (seed, seed + 1, ...): the seed-to-seed scale")
    ap.add_argument("--figure", default="", help="write a PNG (z, R_f, sigma against <xi_n>; P(eta))")
    args = ap.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    base = {}
    if args.n > 0:
        base[("system", "n_particles")] = args.n
    if args.target > 0:
        base[("protocol", "target_mean_overlap")] = args.target
    with open(args.scene) as f:
        m = re.search(r"^\s*seed\s*=\s*(\d+)", f.read(), re.M)
    seed = int(m.group(1)) if m else 1
    print(f"# FIRE vs damped: {os.path.relpath(args.scene, es.ROOT)}"
          + "".join(f", {k} = {v}" for (_, k), v in base.items()) + f", seed {seed}, {args.threads} thread(s)")
    print(f"# machine: {es.machine_line()}")
    print(f"# command: {' '.join(sys.argv)}")

    seeds = [seed + i for i in range(max(1, args.seeds))]
    runs = {}  # (relaxer, seed) -> run
    for sd in seeds:
        for relaxer in ("fire", "damped"):
            o = {**base, ("protocol", "relaxer"): relaxer, ("system", "seed"): sd}
            runs[(relaxer, sd)] = run_one(args.scene, o, args.workdir, f"{relaxer}-seed{sd}", args.threads)
    F, D = runs[("fire", seed)]["grid"], runs[("damped", seed)]["grid"]
    S = runs[("fire", seeds[1])]["grid"] if len(seeds) > 1 else {}
    ks = sorted(set(F) & set(D))

    print()
    print("Cost of each run (same scene, same placement):")
    print()
    rows = []
    for (relaxer, sd), r in runs.items():
        st = r["stored"]
        rows.append([relaxer, sd, r["states"], r["md_steps"], sum(s["steps"] for s in st),
                     f"{np.median([s['steps'] for s in st]):.0f}", f"{r['wall_s']:.1f}", f"{r['cpu_s']:.1f}",
                     es.fmt(r["max_residual"], ".2e"), r["exit_code"]])
    print(es.table(["relaxer", "seed", "states", "MD steps", "of which stored relaxations", "median steps per state",
                    "wall s", "CPU s", "max residual", "exit"], rows))

    def col(g, k, key, spec):
        return es.fmt(g[k].get(key), spec) if k in g else "—"

    print()
    print(f"State by state, seed {seed} (F = FIRE, D = damped; same grid value of ⟨ξn⟩):")
    print()
    body = []
    for k in ks:
        body.append([k, col(F, k, "mean_overlap", ".3e"), col(D, k, "mean_overlap", ".3e"),
                     col(F, k, "packing_fraction", ".5f"), col(D, k, "packing_fraction", ".5f"),
                     col(F, k, "z", ".3f"), col(D, k, "z", ".3f"),
                     col(F, k, "delta_z", "+.3f"), col(D, k, "delta_z", "+.3f"),
                     col(F, k, "rf_weak", ".4f"), col(D, k, "rf_weak", ".4f"),
                     col(F, k, "rf_strong", ".4f"), col(D, k, "rf_strong", ".4f"),
                     runs[("fire", seed)]["stored"][F[k]["state"]]["steps"],
                     runs[("damped", seed)]["stored"][D[k]["state"]]["steps"]])
    print(es.table(["k", "⟨ξn⟩ F", "⟨ξn⟩ D", "φ F", "φ D", "z F", "z D", "Δz F", "Δz D", "R_f weak F",
                    "R_f weak D", "R_f strong F", "R_f strong D", "steps F", "steps D"], body))

    print()
    print("Moments of f̃n and the mobilization distribution P(η) (η = |ft|/(μ fn); "
          "TV = total-variation distance ½Σ|P_F − P_D|Δη of the η histograms):")
    print()
    body = []
    for k in ks:
        mf, qf = eta_summary(F[k])
        md, qd = eta_summary(D[k])
        row = [k, col(F, k, "mean_overlap", ".2e"),
               col(F, k, "fn_sigma", ".3f"), col(D, k, "fn_sigma", ".3f"),
               col(F, k, "fn_skewness", ".3f"), col(D, k, "fn_skewness", ".3f"),
               col(F, k, "fn_excess_kurtosis", ".2f"), col(D, k, "fn_excess_kurtosis", ".2f"),
               f"{mf:.3f}", f"{md:.3f}", f"{qf[3]:.3f}", f"{qd[3]:.3f}", f"{tv_distance(F[k], D[k]):.3f}"]
        row.append(f"{tv_distance(F[k], S[k]):.3f}" if k in S else "—")
        body.append(row)
    print(es.table(["k", "⟨ξn⟩", "σ F", "σ D", "γ1 F", "γ1 D", "γ2 F", "γ2 D", "⟨η⟩ F", "⟨η⟩ D",
                    "P(η>0.75) F", "P(η>0.75) D", "TV(F, D)", f"TV(F, F seed {seed + 1})"], body))

    # Over the matched states: mean signed damped - FIRE per seed, against the seed-to-seed
    # scale mean |FIRE(seed) - FIRE(seed + 1)| and the same for damped. The states of one run lie
    # on one compression path, so they are not independent samples: a difference counts as the
    # relaxer's only when it has the same sign for every seed and exceeds the seed-to-seed scale.
    print()
    print("Over the matched states: mean of (damped − FIRE) for each seed, against the seed-to-seed scale "
          "(mean |seed − next seed| for each relaxer):")
    print()

    def grid(relaxer, sd):
        return runs[(relaxer, sd)]["grid"]

    def mean_diff(a, b, key, absolute):
        vals = []
        for k in sorted(set(a) & set(b)):
            if key == "eta_tv":
                vals.append(tv_distance(a[k], b[k]))
                continue
            x, y = a[k].get(key), b[k].get(key)
            if x is not None and y is not None:
                vals.append(abs(x - y) if absolute else x - y)
        return float(np.mean(vals)) if vals else None

    header = ["observable"] + [f"D − F, seed {sd}" for sd in seeds]
    pairs = list(zip(seeds, seeds[1:]))
    header += [f"\\|F{a} − F{b}\\|" for a, b in pairs] + [f"\\|D{a} − D{b}\\|" for a, b in pairs]
    body = []
    for key, title in (("packing_fraction", "φ"), ("z", "z"), ("delta_z", "Δz"), ("rf_weak", "R_f weak"),
                       ("rf_strong", "R_f strong"), ("fn_sigma", "σ(f̃n)"), ("fn_skewness", "γ1(f̃n)"),
                       ("fn_excess_kurtosis", "γ2(f̃n)"), ("eta_tv", "P(η): TV distance")):
        absolute = key == "eta_tv"
        spec = ".3f" if absolute else "+.4f"
        row = [title] + [es.fmt(mean_diff(grid("damped", sd), grid("fire", sd), key, absolute), spec) for sd in seeds]
        row += [es.fmt(mean_diff(grid("fire", a), grid("fire", b), key, True), ".4f") for a, b in pairs]
        row += [es.fmt(mean_diff(grid("damped", a), grid("damped", b), key, True), ".4f") for a, b in pairs]
        body.append(row)
    print(es.table(header, body))

    if args.figure:
        draw(args.figure, runs, seeds)
        print(f"\nfigure: {args.figure}")


def draw(path, runs, seeds):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    colors = {"fire": "C0", "damped": "C3"}
    for (relaxer, sd), r in runs.items():
        g = r["grid"]
        kk = sorted(g)
        xi = [g[k]["mean_overlap"] for k in kk]
        first = sd == seeds[0]
        style = dict(color=colors[relaxer], marker="o" if relaxer == "fire" else "s", lw=1,
                     ls="-" if first else "--", mfc=colors[relaxer] if first else "none")
        label = f"{'FIRE' if relaxer == 'fire' else 'damped'}, seed {sd}"
        for a, key, title in ((ax[0, 0], "z", "z (rattlers removed)"), (ax[0, 1], "rf_weak", "R_f of weak contacts"),
                              (ax[1, 0], "fn_sigma", "σ of f̃n")):
            a.semilogx(xi, [g[k][key] for k in kk], label=label, **style)
            a.set_xlabel("⟨ξn⟩")
            a.set_title(title)
        # P(eta) pooled over the stored states (each weighted by its contacts): one state holds
        # too few contacts at this N for a smooth histogram.
        edges = g[kk[0]]["eta_hist"][0]
        pooled = sum(g[k]["eta_hist"][1] * g[k]["n_contacts"] for k in kk) / sum(g[k]["n_contacts"] for k in kk)
        ax[1, 1].stairs(pooled, edges, color=colors[relaxer], ls=style["ls"], label=label, lw=1.2)
    ax[1, 1].set_xlabel("η = |ft| / (μ fn)")
    ax[1, 1].set_title("P(η), all stored states pooled")
    ax[1, 1].legend(fontsize=8)
    ax[0, 0].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
