#!/usr/bin/python3
"""Every finding of the paper, measured on a `jamkit study` directory: one block per finding,
one line per scene with the value of seed 1 and the ensemble (mean ± s.e. over seeds at matched
<xi_n>), the numbers docs/paper-reproduction.md quotes.

    bench/paper_findings.py results/paper [--seed 1] [--json OUT.json]

Reads DIR/ensemble.json, each run's DIR/<scene>/seed-<k>.analysis.json (written by the study)
and, for the two findings the analysis JSON does not hold (the peak of P(eta) at full
mobilization, the tail of P(f~n) against the delta = 1 and delta = 2 forms), the run files
themselves with h5py. A fit counts only when it converged and no parameter sits at a bound.
Trends are Spearman rank correlations with log <xi_n> over the ensemble means (rho = -1: falls
monotonically) and least-squares slopes per decade with their standard errors.
"""
import argparse
import glob
import json
import math
import os
import sys

import h5py
import numpy as np

MOBILIZED = 0.99
TAIL = 2.0  # f~n above this is "the tail" for the likelihood comparison


def num(v):
    return float("nan") if v is None else float(v)


def fit_ok(fit):
    if not isinstance(fit, dict) or not fit.get("converged", False):
        return False
    ab = fit.get("at_bound")
    return not (ab if not isinstance(ab, (list, dict)) else len(ab) > 0)


def value(st, key):
    """An observable of one analysed state: 'fit_fn.delta' reads st['fit_fn']['delta'] when
    the fit is valid."""
    if "." in key:
        fit, par = key.split(".", 1)
        f = st.get(fit)
        return num(f.get(par)) if fit_ok(f) else float("nan")
    return num(st.get(key))


def ranks(a):
    r = np.empty(len(a))
    r[np.argsort(a, kind="mergesort")] = np.arange(len(a))
    return r


def spearman(x, y):
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return float("nan")
    return float(np.corrcoef(ranks(x[ok]), ranks(y[ok]))[0, 1])


def slope(x, y):
    """Least-squares slope of y against log10 x, with its standard error."""
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0)
    if ok.sum() < 3:
        return float("nan"), float("nan")
    lx, yy = np.log10(x[ok]), y[ok]
    A = np.vstack([lx, np.ones_like(lx)]).T
    coef, res, *_ = np.linalg.lstsq(A, yy, rcond=None)
    dof = len(lx) - 2
    s2 = float(np.sum((yy - A @ coef) ** 2)) / dof if dof > 0 else float("nan")
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(math.sqrt(cov[0, 0]))


class Scene:
    def __init__(self, d, sc, seed):
        self.name, self.label = sc["name"], sc["label"]
        self.ens = sc["states"]
        self.runs = sc["runs"]
        self.seed = seed
        path = os.path.join(d, sc["name"], f"seed-{seed}.analysis.json")
        self.seed_states = json.load(open(path))["states"] if os.path.exists(path) else []
        self.h5 = os.path.join(d, sc["name"], f"seed-{seed}.h5")
        self.all_h5 = sorted(glob.glob(os.path.join(d, sc["name"], "seed-*.h5")))

    def seed_series(self, key):
        x = np.array([num(s["mean_overlap"]) for s in self.seed_states])
        return x, np.array([value(s, key) for s in self.seed_states])

    def ens_series(self, key):
        xs, ys, es = [], [], []
        for st in self.ens:
            o = st["observables"].get(key)
            xo = st["observables"].get("state_mean_overlap")
            if not o or o["n"] == 0 or not xo:
                continue
            xs.append(num(xo["mean"])), ys.append(num(o["mean"])), es.append(num(o["sem"]))
        return np.array(xs), np.array(ys), np.array(es)


def first_last(x, y):
    ok = np.isfinite(y)
    if ok.sum() < 2:
        return float("nan"), float("nan"), float("nan")
    a, b = y[ok][0], y[ok][-1]
    return a, b, 100.0 * (b - a) / abs(a)


def fmt_pm(m, e, f="{:.3g}"):
    if not math.isfinite(m):
        return "—"
    return f.format(m) + (f" ± {f.format(e)}" if math.isfinite(e) else "")


def trend_line(sc, key, f="{:.3g}"):
    x1, y1 = sc.seed_series(key)
    a1, b1, p1 = first_last(x1, y1)
    xe, ye, ee = sc.ens_series(key)
    okx = np.isfinite(ye)
    ae = ye[okx][0] if okx.any() else float("nan")
    be = ye[okx][-1] if okx.any() else float("nan")
    sa = ee[okx][0] if okx.any() else float("nan")
    sb = ee[okx][-1] if okx.any() else float("nan")
    rho = spearman(np.log10(xe), ye) if len(xe) else float("nan")
    return (f"seed {sc.seed}: {f.format(a1)} → {f.format(b1)} ({p1:+.0f}%), "
            f"range {f.format(np.nanmin(y1))}–{f.format(np.nanmax(y1))}; "
            f"ensemble: {fmt_pm(ae, sa, f)} → {fmt_pm(be, sb, f)} "
            f"(⟨ξn⟩ {xe[okx][0]:.2e} → {xe[okx][-1]:.2e}), Spearman ρ = {rho:+.2f}"
            if okx.any() else f"seed {sc.seed}: {f.format(a1)} → {f.format(b1)}; ensemble: —")


def eta_peak(path, mu_default=0.5):
    """Per state: density of eta in (0.99, 1] per unit eta over the mean density in [0.9, 0.99]:
    above 1 means P(eta) rises at full mobilization."""
    out = []
    with h5py.File(path, "r") as f:
        for k in sorted(f["states"].keys(), key=int):
            g = f["states"][k]
            mu = float(g.attrs.get("friction", mu_default))
            fn = np.asarray(g["contacts/fn"], float)
            ft = np.asarray(g["contacts/ft"], float)
            keep = fn > 0
            eta = np.abs(ft[keep]) / (mu * fn[keep])
            top = np.count_nonzero(eta > MOBILIZED) / 0.01
            mid = np.count_nonzero((eta >= 0.9) & (eta <= MOBILIZED)) / 0.09
            out.append(top / mid if mid > 0 else float("nan"))
    return np.array(out)


def form(f, p):
    """The paper's Eq. (1) without its normalisation."""
    with np.errstate(all="ignore"):
        return f ** p["nu"] * np.exp(-np.abs((f - p["b"]) / p["w"]) ** p["delta"])


def tail_loglik(path, states):
    """Per state: mean log-likelihood per tail sample (f~n > TAIL) of the free-delta fit minus
    that of the delta = 1 and the delta = 2 fits, each form normalised on [TAIL, inf)."""
    grid = np.linspace(TAIL, 12.0, 4001)
    res = []
    with h5py.File(path, "r") as f:
        for k, st in zip(sorted(f["states"].keys(), key=int), states):
            fn = np.asarray(f["states"][k]["contacts/fn"], float)
            fn = fn[fn > 0]
            t = fn / fn.mean()
            t = t[t > TAIL]
            fits = [st.get("fit_fn"), st.get("fit_fn_exp"), st.get("fit_fn_gauss")]
            if len(t) < 10 or not all(fit_ok(x) for x in fits):
                res.append((float("nan"), float("nan")))
                continue
            ll = []
            for p in fits:
                z = np.trapz(form(grid, p), grid)
                ll.append(float(np.mean(np.log(form(t, p) / z))))
            res.append((ll[0] - ll[1], ll[0] - ll[2]))
    return np.array(res)


def single_seed_state(st):
    """One analysed state as an ensemble state of one seed (sem NaN), for a study still running."""
    obs = {}
    for k, v in st.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            obs[k] = {"mean": v, "sem": None, "n": 1}
        elif isinstance(v, dict) and k.startswith("fit_") and fit_ok(v):
            for kk, vv in v.items():
                if isinstance(vv, (int, float)) and not isinstance(vv, bool):
                    obs[f"{k}.{kk}"] = {"mean": vv, "sem": None, "n": 1}
    return {"observables": obs}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    a = ap.parse_args()
    path = os.path.join(a.dir, "ensemble.json")
    if os.path.exists(path):
        ens = json.load(open(path))
    else:  # a study still running: the finished runs of --seed, no ensemble columns
        ens = {"fit_weights": "(no ensemble.json yet)", "scenes": []}
        for d in sorted(glob.glob(os.path.join(a.dir, "*", f"seed-{a.seed}.done.json"))):
            name = os.path.basename(os.path.dirname(d))
            an = json.load(open(d.replace(".done.json", ".analysis.json")))["states"]
            ens["scenes"].append({"name": name, "label": name, "runs": [json.load(open(d))],
                                  "states": [single_seed_state(st) for st in an]})
    scenes = [Scene(a.dir, sc, a.seed) for sc in ens["scenes"]]
    out = {}

    def block(title, fn):
        print(f"\n## {title}")
        for sc in scenes:
            line = fn(sc)
            out.setdefault(title, {})[sc.name] = line
            print(f"- {sc.name}: {line}")

    print(f"# Findings measured on {a.dir} (fit weights: {ens.get('fit_weights')})")
    print("\n## Runs")
    for sc in scenes:
        for r in sc.runs:
            print(f"- {sc.name} seed {r['seed']}: {r['states']} states, {r.get('md_steps')} MD steps, "
                  f"run {num(r.get('run_wall_s')):.0f} s, study {num(r.get('generate_s')):.0f} s generate + "
                  f"{num(r.get('analyze_s')):.0f} s analyze, exit {r.get('generate_exit')}")

    def delta_line(sc):
        x1, y1 = sc.seed_series("fit_fn.delta")
        xe, ye, ee = sc.ens_series("fit_fn.delta")
        s, se = slope(xe, ye)
        ok = np.isfinite(ye)
        return (f"seed {sc.seed}: {np.nanmin(y1):.2f}–{np.nanmax(y1):.2f} (median {np.nanmedian(y1):.2f}, "
                f"{np.isfinite(y1).sum()}/{len(y1)} valid fits); ensemble means {np.nanmin(ye):.2f}–"
                f"{np.nanmax(ye):.2f}, mean over states {np.nanmean(ye[ok]):.3f}; slope {s:+.3f} ± {se:.3f} per decade")
    block("delta_n in 1.65-1.8, independent of compression", delta_line)
    for key, title in (("fit_fn.w", "w_n falls"), ("fit_fn.nu", "nu_n falls"), ("fit_fn.b", "b_n rises"),
                       ("fn_sigma", "sigma_n falls"), ("fn_skewness", "gamma_1 falls"),
                       ("fn_excess_kurtosis", "gamma_2 falls"), ("ft_sigma", "sigma_t falls by about 25%"),
                       ("delta_z", "Delta z rises"), ("z", "z rises")):
        block(title, lambda sc, key=key: trend_line(sc, key))

    def tail_line(sc):
        if not sc.seed_states or not os.path.exists(sc.h5):
            return "—"
        d = tail_loglik(sc.h5, sc.seed_states)
        ok = np.isfinite(d[:, 0])
        if not ok.any():
            return "no state with three valid fits"
        return (f"seed {sc.seed}, {ok.sum()} states: log-likelihood per tail sample (f~n > {TAIL}) of free delta "
                f"minus delta = 1: {np.mean(d[ok, 0]):+.3f} (better in {np.sum(d[ok, 0] > 0)}/{ok.sum()}), "
                f"minus delta = 2: {np.mean(d[ok, 1]):+.3f} (better in {np.sum(d[ok, 1] > 0)}/{ok.sum()})")
    block("the fitted form captures the tail better than delta = 1 and delta = 2", tail_line)

    def aic_line(sc):
        de = np.array([value(s, "fit_fn_exp.delta_aic") for s in sc.seed_states])
        dg = np.array([value(s, "fit_fn_gauss.delta_aic") for s in sc.seed_states])
        return (f"seed {sc.seed}: ΔAIC (fixed − free) δ=1 median {np.nanmedian(de):+.1f} (free better in "
                f"{np.sum(de > 0)}/{np.isfinite(de).sum()}), δ=2 median {np.nanmedian(dg):+.1f} "
                f"(free better in {np.sum(dg > 0)}/{np.isfinite(dg).sum()})")
    block("whole-distribution AIC against delta = 1 and delta = 2", aic_line)

    def bt_line(sc):
        xe, ye, ee = sc.ens_series("fit_ft.b")
        lo, hi = xe < 1e-3, xe >= 1e-3
        s_lo, e_lo = slope(xe[lo], ye[lo])
        s_hi, e_hi = slope(xe[hi], ye[hi])
        x1, y1 = sc.seed_series("fit_ft.b")
        return (f"ensemble slope per decade below 1e-3: {s_lo:+.3f} ± {e_lo:.3f}, above: {s_hi:+.3f} ± {e_hi:.3f}; "
                f"mean above 1e-3 {np.nanmean(ye[hi]):.3f}; seed {sc.seed} first {y1[np.isfinite(y1)][0]:.2f} "
                f"at {x1[np.isfinite(y1)][0]:.2e}, mean above 1e-3 {np.nanmean(y1[x1 >= 1e-3]):.3f}")
    block("b_t falls, then flat above <xi_n> ~ 1e-3", bt_line)

    def ft_line(sc):
        out = []
        for lab, (x, y) in (("seed %d" % sc.seed, sc.seed_series("mean_ft")),
                            ("ensemble", sc.ens_series("mean_ft")[:2])):
            ok = np.isfinite(y) & (y > 0)
            p = np.polyfit(np.log10(x[ok]), np.log10(y[ok]), 1)
            ratio = y[ok] / x[ok]
            out.append(f"{lab}: log-log slope {p[0]:.3f}, <|ft|>/<xi_n> {ratio.min():.3f}–{ratio.max():.3f}")
        return "; ".join(out)
    block("<f_t> linear in <xi_n>", ft_line)

    def eta_line(sc):
        if not os.path.exists(sc.h5):
            return "—"
        r = eta_peak(sc.h5)
        return (f"seed {sc.seed}: density at eta > 0.99 over density in [0.9, 0.99]: {np.nanmin(r):.1f}–"
                f"{np.nanmax(r):.1f} (above 1 in {np.sum(r > 1)}/{len(r)} states)")
    block("P(eta) peaked at full mobilization", eta_line)

    def rf_line(sc):
        parts = []
        for key in ("rf_weak", "rf_strong"):
            x1, y1 = sc.seed_series(key)
            xe, ye, ee = sc.ens_series(key)
            s, se = slope(xe, ye)
            parts.append(f"{key}: seed {sc.seed} {100 * np.nanmin(y1):.2f}–{100 * np.nanmax(y1):.2f}% (mean "
                         f"{100 * np.nanmean(y1):.2f}%), ensemble mean over states {100 * np.nanmean(ye):.2f}%, "
                         f"slope {100 * s:+.2f} ± {100 * se:.2f} points per decade")
        return "; ".join(parts)
    block("R_f about 3% (weak) and 0.1% (strong), constant", rf_line)

    def pearson_line(sc):
        parts = []
        for key in ("pearson_weak", "pearson_strong"):
            x1, y1 = sc.seed_series(key)
            xe, ye, ee = sc.ens_series(key)
            parts.append(f"{key}: seed {sc.seed} {np.nanmin(y1):+.2f} .. {np.nanmax(y1):+.2f} (mean "
                         f"{np.nanmean(y1):+.3f}), ensemble mean over states {np.nanmean(ye):+.3f} "
                         f"(typical s.e. {np.nanmedian(ee):.3f})")
        return "; ".join(parts)
    block("Pearson(fn, eta) ~ 0 for weak, robustly negative for strong", pearson_line)

    def pooled_line(sc):
        """Per matched state with >= 2 seeds: the median relative difference of pooled and
        averaged P(f~n) over the bins where the averaged density is above 5% of its peak, and
        the seeds' relative spread of <fn> (std / mean), which is what pooling mixes."""
        scd = next(s for s in ens["scenes"] if s["name"] == sc.name)
        by_k = {st.get("grid_index"): st for st in scd.get("states", [])}
        meds, spreads, xis = [], [], []
        for d in scd.get("fn_distributions", []):
            if d["n_seeds"] < 2 or d["grid_index"] not in by_k:
                continue
            lin = d["lin"]
            avg = np.array([num(v) for v in lin["averaged"]])
            pooled = np.array([num(v) for v in lin["pooled"]])
            ok = avg > 0.05 * np.nanmax(avg)
            meds.append(float(np.nanmedian(np.abs(pooled[ok] - avg[ok]) / avg[ok])))
            mf = by_k[d["grid_index"]]["observables"]["mean_fn"]
            spreads.append(num(mf["sem"]) * math.sqrt(mf["n"]) / num(mf["mean"]))
            xis.append(num(by_k[d["grid_index"]]["observables"]["state_mean_overlap"]["mean"]))
        if not meds:
            return "—"
        meds, spreads = np.array(meds), np.array(spreads)
        r = float(np.corrcoef(spreads, meds)[0, 1]) if len(meds) > 2 else float("nan")
        return (f"{len(meds)} matched states (⟨ξn⟩ {min(xis):.2e}–{max(xis):.2e}): median per-bin |pooled − averaged| / "
                f"averaged {100 * meds.min():.1f}–{100 * meds.max():.1f}% (first {100 * meds[0]:.1f}%, last {100 * meds[-1]:.1f}%); "
                f"seeds' relative spread of <fn> {100 * spreads.min():.1f}–{100 * spreads.max():.1f}%; "
                f"Pearson(spread, difference) = {r:+.2f}")
    block("P(f~n): pooled against averaged over seeds", pooled_line)

    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
