#!/usr/bin/python3
"""jamkit_study_report.py: the paper's comparison figures from a study's ensemble.

usage: jamkit_study_report.py --ensemble DIR/ensemble.json -o OUT [--formats png,pdf] [--quiet]

Reads the ensemble written by `jamkit study` (docs/study.md): per scene the states matched on the
<xi_n> grid over seeds, each observable as {mean, sem, n}, and P(f~n) averaged over realisations
against pooled. Writes into OUT:
  study_fig2_fit_parameters   delta_n, b_n, w_n, nu_n against <xi_n>, the systems on shared axes
  study_fig1b_moments         sigma, gamma1, gamma2 of f~n
  study_fig3_tangential       b_t, <|ft|>, sigma of f~t
  study_fig4_mobilization     R_f of weak and strong contacts, Delta z = z - z_iso
  study_fig5_correlation      Pearson(fn, eta) of weak and strong contacts
  study_pooled_vs_averaged    P(f~n) of the first scene: averaged over seeds against pooled
  study_scaling               p and Delta z against <xi_n> (mean over seeds, the ensemble's power
                              laws) and phi_J of every seed with its scene's mean
  study.md                    the runs (wall time, MD steps) and a table per scene
  study_figure_data.json      every array drawn
Error bars are standard errors over seeds. A fit that failed or ended on a bound in a seed is not
in the ensemble mean (jamkit study leaves it out); a point whose every seed failed is absent and
the table counts the fits left out. Exit codes: 0 done, 2 bad input, 1 internal error.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import jamkit_report as jr  # noqa: E402

XI = jr.XI
MARKERS = "osD^v<>"


class InputProblem(Exception):
    pass


def num(v):
    return jr.num(v)


def xi_of(st):
    obs = st["observables"]
    for key in ("state_mean_overlap", "mean_overlap"):
        if key in obs and obs[key]["n"] > 0:
            return num(obs[key]["mean"])
    return num(st.get("grid_mean_overlap"))


def series(scene, key):
    """(xi, mean, sem, n) over the scene's matched states where the observable has a value."""
    xs, ys, es, ns = [], [], [], []
    for st in scene["states"]:
        o = st["observables"].get(key)
        if not o or o["n"] == 0:
            continue
        y = num(o["mean"])
        x = xi_of(st)
        if not (math.isfinite(y) and x > 0):
            continue
        xs.append(x), ys.append(y), es.append(num(o["sem"])), ns.append(o["n"])
    return np.array(xs), np.array(ys), np.array(es), ns


def panels(rec, out, fmts, scenes, name, keys, title, shape, logy=()):
    fig, axs = plt.subplots(*shape, figsize=(5 * shape[1], 3.6 * shape[0]), squeeze=False)
    drawn = False
    for ax, (key, label) in zip(axs.flat, keys):
        good = []
        for q, sc in enumerate(scenes):
            x, y, e, n = series(sc, key)
            rec.put(name, key, sc["name"], xi=x, mean=y, sem=e, n=n)
            if len(x):
                drawn = True
                jr.errbar(ax, x, y, e, fmt=MARKERS[q % len(MARKERS)] + "-", ms=4, lw=0.8, label=sc["label"])
                good.append((y, e))
        if good:
            ylim = jr.ok_range(np.concatenate([g[0] for g in good]), np.concatenate([g[1] for g in good]),
                               log=key in logy)
            if ylim is not None:
                ax.set_ylim(*ylim)
            rec.put(name, key, "axis", ylim=list(ylim) if ylim else None)
            ax.set_xscale("log")
            if key in logy:
                ax.set_yscale("log")
        else:
            rec.miss(name, ax, f"no {key} in any scene")
        ax.set_xlabel(XI)
        ax.set_ylabel(label)
    for ax in list(axs.flat)[len(keys):]:
        ax.axis("off")
    if drawn:
        list(axs.flat)[0].legend(fontsize=7)
    fig.suptitle(title + " (mean ± s.e. over seeds)", fontsize=10)
    jr.save(fig, out, name, fmts)
    return drawn


def pooled_vs_averaged(rec, out, fmts, scene):
    name = "study_pooled_vs_averaged"
    dists = [d for d in scene.get("fn_distributions", []) if "lin" in d]
    if not dists:
        return False
    # pooled and averaged are the same thing for one seed: show states of several where there are
    several = [d for d in dists if d.get("n_seeds", 0) >= 2]
    dists = several or dists
    picks = sorted({0, len(dists) // 2, len(dists) - 1})
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    colors = jr.state_colors(len(picks))
    by_k = {st["grid_index"]: st for st in scene["states"]}
    for c, i in zip(colors, picks):
        d = dists[i]
        lin = d["lin"]
        x = np.array(lin["centers"], float)
        avg = np.array([num(v) for v in lin["averaged"]])
        sem = np.array([num(v) for v in lin["averaged_sem"]])
        pooled = np.array([num(v) for v in lin["pooled"]])
        xi = xi_of(by_k[d["grid_index"]]) if d["grid_index"] in by_k else math.nan
        lab = rf"$\langle\xi_n\rangle$ = {xi:.2e} ({d['n_seeds']} seeds)"
        ok = avg > 0
        jr.errbar(axs[0], x[ok], avg[ok], sem[ok], fmt="o", ms=3, color=c, label="averaged, " + lab)
        axs[0].plot(x[pooled > 0], pooled[pooled > 0], "-", color=c, lw=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            # the ratio only where the averaged density is well sampled (a few counts per bin)
            ratio = np.where(avg > 0.05 * np.nanmax(avg), pooled / avg, np.nan)
        axs[1].plot(x, ratio, "o-", ms=3, color=c, label=lab)
        rec.put(name, "density", str(d["grid_index"]), centers=x, averaged=avg, averaged_sem=sem, pooled=pooled,
                n_seeds=d["n_seeds"])
    axs[0].set_yscale("log")
    # an error bar reaching zero must not stretch the log axis over decades of nothing
    lows = [v for d in (rec.data.get(name, {}).get("density", {}) or {}).values()
            for v in np.asarray(d.get("averaged", []), float) if v > 0]
    if lows:
        axs[0].set_ylim(bottom=0.3 * min(lows))
    axs[0].set_xlabel(r"$\tilde f_n$")
    axs[0].set_ylabel(r"$P(\tilde f_n)$")
    axs[0].legend(fontsize=6)
    axs[0].set_title(f"(a) {scene['label']}: averaged (points), pooled (lines)", fontsize=9, loc="left")
    axs[1].axhline(1.0, color="0.5", lw=0.8)
    axs[1].set_xlabel(r"$\tilde f_n$")
    axs[1].set_ylabel("pooled / averaged")
    axs[1].set_title("(b) pooled / averaged, where P > 5% of its peak", fontsize=9, loc="left")
    jr.save(fig, out, name, fmts)
    return True


def fit_label(f):
    e, err = num(f.get("exponent")), num(f.get("exponent_error"))
    return f"exponent {e:.3f} ± {err:.3f}" if math.isfinite(err) else f"exponent {e:.3f}"


def scaling_figure(rec, out, fmts, scenes):
    """p and Delta z against <xi_n> per scene (the ensemble fit's points with their standard errors
    over seeds, hollow: matched states some seed lacks, not fitted; lines: the fitted power laws),
    and phi_J of every seed (its fit error) with the mean +- s.e. over seeds (docs/study.md)."""
    name = "study_scaling"
    with_scaling = [sc for sc in scenes if isinstance(sc.get("scaling"), dict)]
    if not with_scaling:
        rec.miss(name, None, "no scaling in the ensemble (written by jamkit study)")
        return False
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.3))
    for ax, key, label in ((axs[0], "pressure", "p"), (axs[1], "delta_z", r"$\Delta z = z - z_{iso}$")):
        drawn = False
        for q, sc in enumerate(with_scaling):
            ens = sc["scaling"]["ensemble_fit"]
            color, marker = f"C{q % 10}", MARKERS[q % len(MARKERS)]
            used = {p["grid_index"] for p in ens["points"]}
            x, y, e = [], [], []
            for p in ens["points"]:
                xv, yv = num(p["mean_overlap"]["mean"]), num(p[key]["mean"])
                if xv > 0 and yv > 0:
                    x.append(xv), y.append(yv), e.append(num(p[key]["sem"]))
            x, y, e = np.array(x), np.array(y), np.array(e)
            # the other matched states: fewer seeds, not in the fit
            ox, oy = [], []
            for st in sc["states"]:
                o = st["observables"].get(key)
                if st["grid_index"] in used or not o or o["n"] == 0:
                    continue
                xv, yv = xi_of(st), num(o["mean"])
                if xv > 0 and yv > 0:
                    ox.append(xv), oy.append(yv)
            f = ens.get(key + "_vs_overlap") or {}
            a, ex = num(f.get("prefactor")), num(f.get("exponent"))
            fx = np.geomspace(x.min(), x.max(), 50) if len(x) else np.array([])
            if len(x):
                drawn = True
                ee = np.where(np.isfinite(e), e, 0.0)
                ax.errorbar(x, y, yerr=jr.log_yerr(y, ee) if np.any(ee > 0) else None, fmt=marker, ms=4,
                            capsize=2, color=color, label=f"{sc['label']} ({ens['n_seeds']} seeds)")
            if ox:
                ax.plot(ox, oy, marker, ms=4, mfc="none", color=color)
            if len(fx) and math.isfinite(a) and math.isfinite(ex):
                ax.plot(fx, a * fx ** ex, "-", lw=1, color=color, label="fit: " + fit_label(f))
            rec.put(name, key, sc["name"], xi=x, mean=y, sem=e, other_xi=ox, other_mean=oy, fit_x=fx,
                    fit=(a * fx ** ex).tolist() if len(fx) and math.isfinite(a) and math.isfinite(ex) else [],
                    exponent=ex, exponent_error=num(f.get("exponent_error")))
        if drawn:
            ax.plot([], [], "o", mfc="none", color="0.4", label="hollow: states some seed lacks (not fitted)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.legend(fontsize=7)
        else:
            rec.miss(name, ax, f"no {key} at a state every seed reached")
        ax.set_xlabel(XI)
        ax.set_ylabel(label)
    ax = axs[2]
    labels = []
    shown = []  # phi_J values and means +- s.e.: the axis range (a seed's undetermined fit error is clipped)
    clipped = []
    for q, sc in enumerate(with_scaling):
        s = sc["scaling"]
        color, marker = f"C{q % 10}", MARKERS[q % len(MARKERS)]
        seeds = [r for r in s["seeds"] if r["pressure"]["fitted"] and math.isfinite(num(r.get("phi_J")))]
        n = len(seeds)
        offsets = np.linspace(-0.15, 0.15, n) if n > 1 else np.zeros(n)
        pj = np.array([num(r["phi_J"]) for r in seeds])
        pe = np.array([num(r.get("phi_J_error")) for r in seeds])
        shown += list(pj)
        if n:
            ax.errorbar(q + offsets, pj, yerr=np.where(np.isfinite(pe), pe, 0.0), fmt=marker, ms=4, capsize=2,
                        color=color, label=sc["label"])
            for xo, yv, r in zip(q + offsets, pj, seeds):
                ax.annotate(str(r["seed"]), (xo, yv), textcoords="offset points", xytext=(4, 2), fontsize=6)
        m = s["over_seeds"]["phi_J"]
        mean, sem = num(m["mean"]), num(m["sem"])
        if math.isfinite(mean):
            shown += [mean - sem, mean + sem] if math.isfinite(sem) else [mean]
            ax.errorbar([q + 0.3], [mean], yerr=[sem] if math.isfinite(sem) else None, fmt="_", ms=14, capsize=4,
                        color="k")
        excl = m.get("excluded_seeds", [])
        labels.append(sc["name"] + (f"\n(seeds {', '.join(map(str, excl))}: no fit)" if excl else ""))
        rec.put(name, "phi_J", sc["name"], seeds=[r["seed"] for r in seeds], phi_J=pj, phi_J_error=pe, mean=mean,
                sem=sem, n=m["n"], excluded_seeds=excl)
    if shown:
        lo, hi = min(shown), max(shown)
        pad = 0.15 * (hi - lo) if hi > lo else 1e-3
        ax.set_ylim(lo - pad, hi + pad)
        for q, sc in enumerate(with_scaling):
            for r in sc["scaling"]["seeds"]:
                pj, pe = num(r.get("phi_J")), num(r.get("phi_J_error"))
                if math.isfinite(pj) and math.isfinite(pe) and (pj - pe < lo - pad or pj + pe > hi + pad):
                    clipped.append(f"{sc['name']} seed {r['seed']} (± {pe:.1e})")
        if clipped:
            ax.text(0.02, 0.02, "error bar beyond the axis: " + ", ".join(clipped), transform=ax.transAxes,
                    fontsize=6, color="0.35")
    rec.put(name, "phi_J", "axis", clipped=clipped)
    ax.set_xticks(range(len(with_scaling)))
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_xlim(-0.5, len(with_scaling) - 0.5)
    ax.set_ylabel(r"$\phi_J$ per seed (black: mean ± s.e.)")
    ax.ticklabel_format(axis="y", useOffset=False)
    fig.suptitle("jamming scaling over the ensemble (mean ± s.e. over seeds)", fontsize=10)
    jr.save(fig, out, name, fmts)
    return True


def scaling_md(sc):
    """The scene's scaling as markdown lines: per seed, over seeds, the ensemble fit."""
    s = sc.get("scaling")
    if not isinstance(s, dict):
        return []
    keys = [("pressure", "p vs φ − φ_J"), ("delta_z", "Δz vs φ − φ_J"), ("pressure_vs_overlap", "p vs ⟨ξn⟩"),
            ("delta_z_vs_overlap", "Δz vs ⟨ξn⟩")]

    def exp(f):
        if not f.get("fitted"):
            return "no fit"
        e, err = num(f.get("exponent")), num(f.get("exponent_error"))
        return f"{e:.3f}" + (f" ± {err:.3f}" if math.isfinite(err) else "")

    lines = ["Jamming scaling (exponents; docs/study.md):", "",
             "| | φ_J | " + " | ".join(t for _, t in keys) + " |", "|" + "---|" * (len(keys) + 2)]
    for r in s["seeds"]:
        pj, pe = num(r.get("phi_J")), num(r.get("phi_J_error"))
        pjs = "no fit" if not math.isfinite(pj) else f"{pj:.6f}" + (f" ± {pe:.1e}" if math.isfinite(pe) else "")
        lines.append(f"| seed {r['seed']} | {pjs} | " + " | ".join(exp(r[k]) for k, _ in keys) + " |")
    o = s["over_seeds"]
    cells = [fmt(o["phi_J"], "{:.6f}")] + [fmt(o[k + ".exponent"], "{:.3f}") for k, _ in keys]
    ns = [str(o["phi_J"]["n"])] + [str(o[k + ".exponent"]["n"]) for k, _ in keys]
    lines.append("| mean ± s.e. over seeds | " + " | ".join(cells) + " |")
    lines.append("| seeds counted | " + " | ".join(ns) + " |")
    e = s["ensemble_fit"]
    lines.append(f"| ensemble mean ({len(e['points'])} states of all {e['n_seeds']} seeds) | — | — | — | "
                 + exp(e["pressure_vs_overlap"]) + " | " + exp(e["delta_z_vs_overlap"]) + " |")
    return lines + [""]


def fmt(o, f="{:.3g}"):
    if not o or o["n"] == 0 or not math.isfinite(num(o["mean"])):
        return "—"
    m, e = num(o["mean"]), num(o["sem"])
    return f.format(m) + (" ± " + f.format(e) if math.isfinite(e) else "")


TABLE = [("z", "z"), ("delta_z", "Δz"), ("fn_sigma", "σn"), ("fit_fn.delta", "δn"), ("fit_fn.w", "wn"),
         ("fit_fn.b", "bn"), ("fit_fn.nu", "νn"), ("ft_sigma", "σt"), ("fit_ft.b", "bt"),
         ("rf_weak", "R_f weak"), ("rf_strong", "R_f strong"), ("pearson_weak", "Pearson weak"),
         ("pearson_strong", "Pearson strong"), ("clusters.largest_fraction", "largest rigid cluster / N")]


def write_md(out, ens, drawn):
    lines = [f"# Study `{ens.get('study')}`", "",
             f"From `{ens.get('source')}`; fit weights: {ens.get('fit_weights')}. Values are means ± standard "
             "errors over seeds at matched ⟨ξn⟩ (" + ens.get("matching", "") + ").", ""]
    lines += ["## Runs", "", "| scene | seed | states | MD steps | run wall s | final ⟨ξn⟩ | exit |", "|---|---|---|---|---|---|---|"]
    for sc in ens["scenes"]:
        for r in sc["runs"]:
            lines.append(f"| {sc['name']} | {r.get('seed')} | {r.get('states')} | {r.get('md_steps', '—')} | "
                         f"{num(r.get('run_wall_s')):.1f} | {num(r.get('final_mean_overlap')):.3e} | {r.get('generate_exit')} |")
    lines.append("")
    for fig, ok in drawn.items():
        if ok:
            lines += [f"![{fig}]({fig}.png)", ""]
    for sc in ens["scenes"]:
        lines += [f"## {sc['label']} (`{sc['name']}`, N = {sc.get('n_particles')})", "",
                  "| ⟨ξn⟩ | seeds | " + " | ".join(t for _, t in TABLE) + " | fits left out |",
                  "|" + "---|" * (len(TABLE) + 3)]
        for st in sc["states"]:
            ex = ", ".join(f"{k}: {v}" for k, v in st.get("excluded_fits", {}).items()) or "—"
            row = [f"{xi_of(st):.3e}", str(st["n_seeds"])] + [fmt(st["observables"].get(k)) for k, _ in TABLE]
            lines.append("| " + " | ".join(row) + f" | {ex} |")
        lines.append("")
        lines += scaling_md(sc)
    with open(os.path.join(out, "study.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ensemble", required=True)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--formats", default="png,pdf")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    fmts = ["png"] + [f for f in a.formats.split(",") if f and f != "png"]
    for f in fmts:
        if f not in ("png", "pdf", "svg"):
            raise InputProblem(f"--formats: unknown format {f!r} (png, pdf, svg)")
    try:
        with open(a.ensemble) as f:
            ens = json.load(f)
        scenes = ens["scenes"]
    except (OSError, ValueError, KeyError) as e:
        raise InputProblem(f"{a.ensemble}: not a study ensemble ({e})")
    os.makedirs(a.output, exist_ok=True)
    rec = jr.Recorder()
    drawn = {}
    drawn["study_fig2_fit_parameters"] = panels(
        rec, a.output, fmts, scenes, "study_fig2_fit_parameters",
        [("fit_fn.delta", r"$\delta_n$"), ("fit_fn.b", r"$b_n$"), ("fit_fn.w", r"$w_n$"), ("fit_fn.nu", r"$\nu_n$")],
        r"fit of $P(\tilde f_n)$", (2, 2))
    drawn["study_fig1b_moments"] = panels(
        rec, a.output, fmts, scenes, "study_fig1b_moments",
        [("fn_sigma", r"$\sigma_n$"), ("fn_skewness", r"$\gamma_1$"), ("fn_excess_kurtosis", r"$\gamma_2$")],
        r"moments of $\tilde f_n$", (1, 3))
    drawn["study_fig3_tangential"] = panels(
        rec, a.output, fmts, scenes, "study_fig3_tangential",
        [("fit_ft.b", r"$b_t$"), ("mean_ft", r"$\langle|f_t|\rangle$"), ("ft_sigma", r"$\sigma_t$")],
        "tangential forces", (1, 3))
    drawn["study_fig4_mobilization"] = panels(
        rec, a.output, fmts, scenes, "study_fig4_mobilization",
        [("rf_weak", r"$R_f$ weak"), ("rf_strong", r"$R_f$ strong"), ("delta_z", r"$z - z_{iso}$")],
        "mobilization and isostaticity", (1, 3))
    drawn["study_fig5_correlation"] = panels(
        rec, a.output, fmts, scenes, "study_fig5_correlation",
        [("pearson_weak", r"Pearson($f_n$, $\eta$) weak"), ("pearson_strong", r"Pearson($f_n$, $\eta$) strong")],
        "correlation of normal force and mobilization", (1, 2))
    drawn["study_scaling"] = scaling_figure(rec, a.output, fmts, scenes)
    drawn["study_pooled_vs_averaged"] = pooled_vs_averaged(rec, a.output, fmts, scenes[0]) if scenes else False
    with open(os.path.join(a.output, "study_figure_data.json"), "w") as f:
        json.dump(jr.clean({"figures": rec.data, "missing": rec.missing}), f)
    write_md(a.output, ens, drawn)
    if not a.quiet:
        print(f"study report: {sum(drawn.values())} figures -> {os.path.join(a.output, 'study.md')}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except InputProblem as e:
        print(f"jamkit_study_report.py: error: {e}", file=sys.stderr)
        sys.exit(2)
