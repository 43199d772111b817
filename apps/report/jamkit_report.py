#!/usr/bin/python3
"""jamkit_report.py: the paper's figures and a readable summary of an analysed run.

usage: jamkit_report.py --analysis analysis.json --hist analysis.h5 --run run.h5 -o DIR
                        [--compare other.json ...] [--labels NAME ...] [--states K ...]
                        [--state K] [--formats png,pdf] [--quiet]

Inputs follow docs/analysis-output.md (JSON state objects, histograms under
/analysis/states/<k>/ of the --hist file) and docs/run-file.md (positions and contacts of the
run). Writes into DIR:
  fig1_fn_distribution   P(f~n) (linear, log-linear, log-log) with fits; sigma, gamma1, gamma2
  fig2_fit_parameters    delta, b, w, nu of the P(f~n) fit against <xi_n>, runs overlaid
  fig3_ft_distribution   P(f~t) with fits; b_t; <|ft|> and sigma_t against <xi_n>
  fig4_mobilization      P(eta); R_f weak/strong and Delta z; eta histograms weak/strong
  fig5_correlation       eta against f~n for one state; Pearson weak/strong against <xi_n>
  fig6_force_chains      the disks and contacts of one state, line width proportional to fn
  fig7_isostaticity      degree of force indeterminacy and floppy modes against <xi_n>
  fig8_rigid_clusters    contacts of one state coloured by rigid cluster; largest cluster
                         fraction against <xi_n> (pebble game, `--clusters`)
  fig9_jamming_scaling   p and Delta z against phi - phi_J with the fits of "scaling"
  report.md              a table row per stored state, the figures, what is missing and why
  summary.csv, summary.json   the table of report.md, machine-readable
  figure_data.json       every array drawn, per figure and panel, for tests and re-plotting
Missing data (one state, no contacts, mu = 0) gives empty panels that say why, never a failure.
Exit codes: 0 done, 2 bad input (a missing or malformed file), 1 internal error.
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

try:
    import h5py
except ImportError:  # the report still draws what needs no HDF5 file
    h5py = None

XI = r"$\langle\xi_n\rangle$"
MOBILIZED_DEFAULT = 0.99


class InputProblem(Exception):
    """Bad input: a missing or malformed file (exit code 2)."""


# ---------------------------------------------------------------------------------------------
# Reading the analysis contract

def num(v):
    """A JSON value as float; None, missing, bool or non-numbers become NaN."""
    if v is None or isinstance(v, bool):
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def load_analysis(path):
    try:
        with open(path) as f:
            d = json.load(f)
    except OSError as e:
        raise InputProblem(f"{path}: cannot read: {e.strerror}")
    except json.JSONDecodeError as e:
        raise InputProblem(f"{path}:{e.lineno}: not JSON: {e.msg}")
    if isinstance(d, dict) and isinstance(d.get("states"), list):
        states = d["states"]
    elif isinstance(d, dict) and "n_contacts" in d:
        states = [d]
    else:
        raise InputProblem(f"{path}: neither a state object nor {{\"states\": [...]}} "
                           "(docs/analysis-output.md)")
    for q, s in enumerate(states):
        if not isinstance(s, dict):
            raise InputProblem(f"{path}: states[{q}] is not an object")
    return states


def run_label(path):
    stem = os.path.splitext(os.path.basename(path))[0]
    parent = os.path.basename(os.path.dirname(os.path.abspath(path)))
    return parent if stem in ("analysis", "run") and parent else stem


FIT_PARAMETERS = {"fit_fn": ("nu", "b", "w", "delta", "N"), "fit_ft": ("b", "w", "N"),
                  "fit_fn_exp": ("nu", "b", "w", "delta", "N"), "fit_fn_gauss": ("nu", "b", "w", "delta", "N")}


def fit_failed(f):
    """A fit whose numbers must not be read as a result: not converged, or a parameter ended on
    its bound (its value is the bound, its error meaningless)."""
    return isinstance(f, dict) and (f.get("converged") is False or bool(f.get("at_bound")))


def fit_of(s, key):
    """A fit that can be drawn: present, converged, off its bounds, every parameter finite."""
    f = s.get(key)
    if not isinstance(f, dict) or fit_failed(f):
        return None
    if not all(math.isfinite(num(f.get(p))) for p in FIT_PARAMETERS.get(key, ())):
        return None
    return f


def fit_fn_density(x, f):
    """docs/fits.md: P(f~n) = (1/N) f~n^nu exp(-|(f~n - b)/w|^delta)."""
    return x ** num(f["nu"]) * np.exp(-np.abs((x - num(f["b"])) / num(f["w"])) ** num(f["delta"])) / num(f["N"])


def fit_ft_density(x, f):
    """docs/fits.md: P(f~t) = (1/N) exp(-(f~t/w - b)^2)."""
    return np.exp(-(x / num(f["w"]) - num(f["b"])) ** 2) / num(f["N"])


class Histograms:
    """The histogram file of the contract: /analysis/states/<k>/<name>/{edges,...}."""

    def __init__(self, path):
        self.path = path
        self.file = None
        if path is None:
            return
        if h5py is None:
            raise InputProblem(f"{path}: h5py is not available to this python")
        try:
            self.file = h5py.File(path, "r")
        except OSError as e:
            raise InputProblem(f"{path}: cannot open as HDF5: {e}")

    def group(self, state):
        if self.file is None:
            return None
        key = "analysis/lammps" if state is None else f"analysis/states/{state}"
        return self.file.get(key)

    def hist(self, state, name):
        """dict of edges, centers, counts, density, density_error, n_samples; None if absent or empty."""
        g = self.group(state)
        if g is None or name not in g:
            return None
        h = g[name]
        out = {k: np.asarray(h[k][...], dtype=float) for k in
               ("edges", "centers", "counts", "density", "density_error") if k in h}
        if "density" not in out or "centers" not in out:
            raise InputProblem(f"{self.path}: {h.name} lacks centers or density")
        out["n_samples"] = int(h.attrs.get("n_samples", np.nansum(out.get("counts", [0]))))
        if out["n_samples"] == 0 or not np.any(np.isfinite(out["density"])):
            return None
        return out

    def scatter(self, state):
        g = self.group(state)
        if g is None or "scatter" not in g:
            return None
        s = g["scatter"]
        if "fn_normalized" not in s or "eta" not in s:
            return None
        fnn, eta = np.asarray(s["fn_normalized"][...], float), np.asarray(s["eta"][...], float)
        if len(fnn) == 0 or len(fnn) != len(eta):
            return None
        return fnn, eta


# ---------------------------------------------------------------------------------------------
# Figure bookkeeping

class Recorder:
    """Collects the arrays each panel draws (figure_data.json) and what is missing and why."""

    def __init__(self):
        self.data = {}
        self.missing = {}

    def put(self, fig, panel, name, **arrays):
        self.data.setdefault(fig, {}).setdefault(panel, {})[name] = {
            k: (np.asarray(v).tolist() if isinstance(v, (np.ndarray, list, tuple)) else v)
            for k, v in arrays.items()}

    def miss(self, fig, ax, why):
        self.missing.setdefault(fig, [])
        if why not in self.missing[fig]:
            self.missing[fig].append(why)
        if ax is not None:
            ax.text(0.5, 0.5, "not available:\n" + why, ha="center", va="center",
                    transform=ax.transAxes, fontsize=9, color="0.35", wrap=True)
            ax.set_xticks([])
            ax.set_yticks([])


def clean(o):
    """NaN and Inf become null so that figure_data.json is strict JSON."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [clean(v) for v in o]
    if isinstance(o, (np.floating, np.integer)):
        return clean(o.item())
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def xi_label(s):
    return r"$\langle\xi_n\rangle$ = " + f"{num(s.get('mean_overlap')):.2e}"


def state_colors(n):
    return [plt.cm.viridis(t) for t in (np.linspace(0.0, 0.85, n) if n > 1 else [0.3])]


def series(states, key, sub=None, err=None, failed=False):
    """(xi, value, error) over jammed states with a finite value, in order of <xi_n>. With a fit
    (sub), the states whose fit failed (fit_failed) are left out, or, with failed=True, the only
    ones given."""
    xs, ys, es, ks = [], [], [], []
    for s in states:
        xi = num(s.get("mean_overlap"))
        src = s.get(sub) if sub else s
        if not isinstance(src, dict) or (sub and fit_failed(src) != failed):
            continue
        y = num(src.get(key))
        if not (xi > 0 and math.isfinite(y)):
            continue
        e = math.nan
        if err == "errors":
            e = num((src.get("errors") or {}).get(key))
        elif err:
            e = num(src.get(err))
        xs.append(xi), ys.append(y), es.append(e), ks.append(s.get("state"))
    o = np.argsort(xs)
    return (np.array(xs)[o], np.array(ys)[o], np.array(es)[o], [ks[i] for i in o])


def log_yerr(y, e):
    """Error bars for a log axis: the lower bar stops at y/10 instead of running to -inf."""
    return np.vstack([np.minimum(e, 0.9 * y), e])


def errbar(ax, x, y, e, **kw):
    e = np.where(np.isfinite(e), e, 0.0)
    return ax.errorbar(x, y, yerr=e if np.any(e > 0) else None, capsize=2, **kw)


FAILED_LABEL = "failed or at-bound fit (hollow, not in the axis range)"


def ok_range(y, e, log=False):
    """Axis range of the values that count: y +- e with a margin (None when there are none)."""
    y, e = np.asarray(y, float), np.where(np.isfinite(e), e, 0.0)
    lo, hi = y - e, y + e
    if log:
        lo = np.where(lo > 0, lo, y)
    good = np.isfinite(lo) & np.isfinite(hi)
    if not np.any(good):
        return None
    lo, hi = float(np.min(lo[good])), float(np.max(hi[good]))
    if log:
        return lo / 1.3, hi * 1.3
    pad = 0.08 * (hi - lo) if hi > lo else max(0.05 * abs(hi), 1e-3)
    return lo - pad, hi + pad


def draw_failed(ax, x, y, ylim, color, marker):
    """Failed fits drawn hollow, clamped into the range set by the good ones (never widening it)."""
    if not len(x):
        return
    yy = np.asarray(y, float) if ylim is None else np.clip(y, ylim[0], ylim[1])
    ax.plot(x, yy, linestyle="none", marker=marker, mfc="none", mec=color, ms=6, mew=1.0, clip_on=False,
            zorder=1)


def save(fig, out, name, formats):
    fig.tight_layout()
    for ext in formats:
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=150)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Figures

def draw_distribution(rec, figname, ax_lin, ax_log, ax_loglog, states, hists, which, fitkey,
                      density_fn, symbol):
    """P(f~) for the chosen states with their fits: linear, log-linear and log-log panels."""
    colors = state_colors(len(states))
    drawn = False
    for s, c in zip(states, colors):
        k = s.get("state")
        h = hists.hist(k, f"hist_{which}_lin")
        if h is None:
            rec.miss(figname, None, f"state {k}: no hist_{which}_lin")
            continue
        drawn = True
        lab = xi_label(s)
        ok = h["density"] > 0
        ax_lin.errorbar(h["centers"], h["density"], yerr=h["density_error"], fmt="o", ms=3,
                        color=c, lw=0.8, label=lab)
        ax_log.errorbar(h["centers"][ok], h["density"][ok],
                        yerr=log_yerr(h["density"][ok], h["density_error"][ok]), fmt="o", ms=3,
                        color=c, lw=0.8, label=lab)
        rec.put(figname, "linear", f"hist_state_{k}", state=k, centers=h["centers"],
                density=h["density"], density_error=h["density_error"])
        f = fit_of(s, fitkey)
        if f is not None:
            x = np.linspace(max(h["edges"][0], 1e-3), h["edges"][-1], 400)
            y = density_fn(x, f)
            for ax in (ax_lin, ax_log):
                ax.plot(x, y, "-", color=c, lw=1.2)
            rec.put(figname, "linear", f"fit_state_{k}", state=k, x=x, y=y)
        else:
            rec.miss(figname, None, f"state {k}: no converged {fitkey}")
        hl = hists.hist(k, f"hist_{which}_log")
        if hl is not None:
            ok = hl["density"] > 0
            ax_loglog.errorbar(hl["centers"][ok], hl["density"][ok],
                               yerr=log_yerr(hl["density"][ok], hl["density_error"][ok]),
                               fmt="o", ms=3, color=c, lw=0.8, label=lab)
            rec.put(figname, "loglog", f"hist_state_{k}", state=k, centers=hl["centers"],
                    density=hl["density"], density_error=hl["density_error"])
            if f is not None:
                x = np.geomspace(hl["edges"][0], hl["edges"][-1], 300)
                ax_loglog.plot(x, density_fn(x, f), "-", color=c, lw=1.2)
                rec.put(figname, "loglog", f"fit_state_{k}", state=k, x=x, y=density_fn(x, f))
    for ax, title in ((ax_lin, "linear"), (ax_log, "log-linear"), (ax_loglog, "log-log")):
        ax.set_xlabel(rf"$\tilde f_{symbol}$")
        ax.set_ylabel(rf"$P(\tilde f_{symbol})$")
        ax.set_title(f"({'abc'[(ax_lin, ax_log, ax_loglog).index(ax)]}) {title}", fontsize=10,
                     loc="left")
    if drawn:
        ax_log.set_yscale("log")
        ax_lin.legend(fontsize=7)
        ax_lin.set_xlim(left=0)
        ax_lin.set_ylim(bottom=0)
        ax_log.set_xlim(left=0)
        if ax_loglog.lines or ax_loglog.collections:
            ax_loglog.set_xscale("log")
            ax_loglog.set_yscale("log")
        else:
            rec.miss(figname, ax_loglog, f"no hist_{which}_log")
    else:
        for ax in (ax_lin, ax_log, ax_loglog):
            rec.miss(figname, ax, f"no {which} histograms")
    return drawn


def fig1(rec, out, fmts, states, chosen, hists):
    name = "fig1_fn_distribution"
    fig, axs = plt.subplots(2, 2, figsize=(10, 8))
    any_ = draw_distribution(rec, name, axs[0, 0], axs[0, 1], axs[1, 0], chosen, hists, "fn",
                             "fit_fn", fit_fn_density, "n")
    # The exponential and Gaussian special cases for the most compressed state drawn, where the
    # tail tells them apart (paper: the free delta captures the tail better than either).
    if chosen:
        last = chosen[-1]
        k = last.get("state")
        h = hists.hist(k, "hist_fn_lin")
        for key, style, lab in (("fit_fn_exp", "--", r"$\delta = 1$"), ("fit_fn_gauss", ":", r"$\delta = 2$")):
            f = fit_of(last, key)
            if f is None or h is None:
                continue
            x = np.linspace(max(h["edges"][0], 1e-3), h["edges"][-1], 400)
            y = fit_fn_density(x, f)
            axs[0, 1].plot(x, y, style, color="0.3", lw=1.0, label=lab + f" (state {k})")
            rec.put(name, "loglinear_special", f"{key}_state_{k}", state=k, x=x, y=y)
        if "loglinear_special" in rec.data.get(name, {}):
            axs[0, 1].legend(fontsize=7, loc="lower left")
    ax = axs[1, 1]
    markers = {"fn_sigma": ("o", r"$\sigma_n$", "full"), "fn_skewness": ("^", r"$\gamma_1$", "none"),
               "fn_excess_kurtosis": ("s", r"$\gamma_2$", "none")}
    for key, (m, lab, fill) in markers.items():
        x, y, _, ks = series(states, key)
        if len(x):
            any_ = True
            ax.plot(x, y, m + "-", ms=5, label=lab, fillstyle=fill, lw=0.8)
        rec.put(name, "moments", key, xi=x, value=y, state=ks)
    if ax.lines:
        ax.set_xscale("log")
        ax.legend(fontsize=8)
        ax.axhline(0, color="0.7", lw=0.5)
    else:
        rec.miss(name, ax, "no state with defined moments of f~n")
    ax.set_xlabel(XI)
    ax.set_title("(d) moments of $\\tilde f_n$", fontsize=10, loc="left")
    save(fig, out, name, fmts)
    return any_


def fig2(rec, out, fmts, runs):
    name = "fig2_fit_parameters"
    fig, axs = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    params = [("delta", r"$\delta_n$"), ("b", r"$b_n$"), ("w", r"$w_n$"), ("nu", r"$\nu_n$")]
    markers = "osD^v<>"
    any_ = False
    any_failed = False
    for ax, (p, lab) in zip(axs.flat, params):
        good, bad = [], []
        for q, (label, states) in enumerate(runs):
            x, y, e, ks = series(states, p, sub="fit_fn", err="errors")
            xf, yf, _, kf = series(states, p, sub="fit_fn", failed=True)
            rec.put(name, p, label, xi=x, value=y, error=e, state=ks, failed_xi=xf, failed_value=yf,
                    failed_state=kf)
            if len(x):
                any_ = True
                c = errbar(ax, x, y, e, fmt=markers[q % len(markers)] + "-", ms=4, lw=0.8, label=label)
                good.append((y, e))
                color = c.lines[0].get_color()
            else:
                color = "C%d" % q
            bad.append((xf, yf, color, markers[q % len(markers)]))
        ylim = ok_range(np.concatenate([g[0] for g in good]), np.concatenate([g[1] for g in good])) if good else None
        if ylim is not None:
            ax.set_ylim(*ylim)
        for xf, yf, color, marker in bad:
            draw_failed(ax, xf, yf, ylim, color, marker)
            any_failed = any_failed or len(xf) > 0
        rec.put(name, p, "axis", ylim=list(ylim) if ylim else None)
        ax.set_ylabel(lab)
        if ax.lines or ax.containers:
            ax.set_xscale("log")
        else:
            rec.miss(name, ax, "no converged fit_fn in any state")
    for ax in axs[1]:
        ax.set_xlabel(XI)
    if any_:
        handles, labels = axs[0, 0].get_legend_handles_labels()
        if any_failed:
            handles.append(Line2D([], [], linestyle="none", marker="o", mfc="none", mec="0.3"))
            labels.append(FAILED_LABEL)
        axs[0, 0].legend(handles, labels, fontsize=8)
    fig.suptitle(r"fit $P(\tilde f_n) = N^{-1}\tilde f_n^{\nu}\,\exp(-|(\tilde f_n-b)/w|^{\delta})$",
                 fontsize=10)
    save(fig, out, name, fmts)
    return any_


def fig3(rec, out, fmts, states, chosen, hists, frictional):
    name = "fig3_ft_distribution"
    fig, axs = plt.subplots(2, 3, figsize=(14, 8))
    if not frictional:
        for ax in axs.flat:
            rec.miss(name, ax, "frictionless run (mu = 0): no tangential forces")
        save(fig, out, name, fmts)
        return False
    any_ = draw_distribution(rec, name, axs[0, 0], axs[0, 1], axs[0, 2], chosen, hists, "ft",
                             "fit_ft", fit_ft_density, "t")
    ax = axs[1, 0]
    x, y, e, ks = series(states, "b", sub="fit_ft", err="b_error")
    xf, yf, _, kf = series(states, "b", sub="fit_ft", failed=True)
    rec.put(name, "b_t", "b_t", xi=x, value=y, error=e, state=ks, failed_xi=xf, failed_value=yf, failed_state=kf)
    if len(x):
        any_ = True
        c = errbar(ax, x, y, e, fmt="o-", ms=4, lw=0.8)
        ylim = ok_range(y, e)
        ax.set_ylim(*ylim)
        draw_failed(ax, xf, yf, ylim, c.lines[0].get_color(), "o")
        rec.put(name, "b_t", "axis", ylim=list(ylim))
        if len(xf):
            ax.legend([Line2D([], [], linestyle="none", marker="o", mfc="none", mec="0.3")], [FAILED_LABEL],
                      fontsize=7)
        ax.set_xscale("log")
    else:
        rec.miss(name, ax, "no converged fit_ft")
    ax.set_xlabel(XI)
    ax.set_ylabel(r"$b_t$")
    ax.set_title("(d) shift $b_t$ of the Gaussian", fontsize=10, loc="left")
    ax = axs[1, 1]
    x, y, _, ks = series(states, "mean_ft")
    rec.put(name, "mean_ft", "mean_ft", xi=x, value=y, state=ks)
    if len(x):
        any_ = True
        ax.loglog(x, y, "o", ms=5, label=r"$\langle|f_t|\rangle$")
        # The paper's reference line: <|ft|> grows linearly with <xi_n> (through the mean point).
        c = np.exp(np.mean(np.log(y / x)))
        ax.loglog(x, c * x, "-", color="0.4", lw=1, label=r"$\propto\langle\xi_n\rangle$")
        rec.put(name, "mean_ft", "linear_reference", xi=x, value=c * x)
        ax.legend(fontsize=8)
    else:
        rec.miss(name, ax, "no state with tangential forces")
    ax.set_xlabel(XI)
    ax.set_ylabel(r"$\langle|f_t|\rangle$  [$k_n\bar r$]")
    ax.set_title("(e) mean tangential force", fontsize=10, loc="left")
    ax = axs[1, 2]
    x, y, _, ks = series(states, "ft_sigma")
    rec.put(name, "ft_sigma", "ft_sigma", xi=x, value=y, state=ks)
    if len(x):
        ax.plot(x, y, "o-", fillstyle="none", ms=5, lw=0.8)
        ax.set_xscale("log")
    else:
        rec.miss(name, ax, "no state with defined sigma of f~t")
    ax.set_xlabel(XI)
    ax.set_ylabel(r"$\sigma_t$")
    ax.set_title(r"(f) standard deviation of $\tilde f_t$", fontsize=10, loc="left")
    save(fig, out, name, fmts)
    return any_


def eta_hist_panel(rec, name, panel, ax, s, hists, hname, color, title):
    k = s.get("state")
    h = hists.hist(k, hname)
    if h is None:
        rec.miss(name, ax, f"state {k}: no {hname}")
        return False
    w = np.diff(h["edges"])
    ax.bar(h["edges"][:-1], h["density"], width=w, align="edge", color=color, alpha=0.75,
           edgecolor="k", lw=0.3)
    ax.set_yscale("log")
    ax.set_xlabel(r"$\eta = |f_t|/(\mu f_n)$")
    ax.set_ylabel(r"$P(\eta)$")
    ax.set_title(f"{title}, {xi_label(s)} ({h['n_samples']} contacts)", fontsize=9, loc="left")
    rec.put(name, panel, f"hist_state_{k}", state=k, edges=h["edges"], density=h["density"],
            density_error=h["density_error"])
    return True


def fig4(rec, out, fmts, states, chosen, single, hists, frictional):
    name = "fig4_mobilization"
    fig, axs = plt.subplots(2, 2, figsize=(10, 8))
    any_ = False
    ax = axs[0, 0]
    ax.set_title("(a) distribution of mobilization", fontsize=10, loc="left")
    if frictional:
        for s, c in zip(chosen, state_colors(len(chosen))):
            k = s.get("state")
            h = hists.hist(k, "hist_eta_lin")
            if h is None:
                rec.miss(name, None, f"state {k}: no hist_eta_lin")
                continue
            ok = h["density"] > 0
            ax.errorbar(h["centers"][ok], h["density"][ok],
                        yerr=log_yerr(h["density"][ok], h["density_error"][ok]), fmt="o-",
                        ms=3, lw=0.8, color=c, label=xi_label(s))
            rec.put(name, "P_eta", f"hist_state_{k}", state=k, centers=h["centers"],
                    density=h["density"], density_error=h["density_error"])
        if ax.lines:
            any_ = True
            ax.set_yscale("log")
            ax.legend(fontsize=7)
        else:
            rec.miss(name, ax, "no eta histograms")
        ax.set_xlabel(r"$\eta$")
        ax.set_ylabel(r"$P(\eta)$")
    else:
        rec.miss(name, ax, "frictionless run (mu = 0): no mobilization")
    ax = axs[0, 1]
    ax.set_title(r"(b) $R_f$ and $\Delta z = z - z_{iso}$", fontsize=10, loc="left")
    handles = []
    for key, m, lab in (("rf_weak", "o", r"$R_f$ weak ($\tilde f_n\leq 1$)"),
                        ("rf_strong", "s", r"$R_f$ strong ($\tilde f_n > 1$)")):
        x, y, _, ks = series(states, key)
        rec.put(name, "rf_dz", key, xi=x, value=y, state=ks)
        if len(x):
            handles += ax.plot(x, y, m + "-", ms=5, lw=0.8, label=lab)
    ax.set_xlabel(XI)
    if handles:
        ax.set_ylabel(r"$R_f$ (fraction with $\eta > $" + f"{mobilized_threshold(states):g})")
    x, y, _, ks = series(states, "delta_z")
    rec.put(name, "rf_dz", "delta_z", xi=x, value=y, state=ks)
    if len(x):
        any_ = True
        tw = ax.twinx() if handles else ax  # frictionless: Delta z alone on the main axis
        handles += tw.plot(x, y, "^--", color="tab:red", ms=5, lw=0.8, label=r"$\Delta z$")
        tw.set_ylabel(r"$\Delta z$", color="tab:red")
        ax.set_xscale("log")
        ax.legend(handles=handles, fontsize=7, loc="best")
    if not handles:
        rec.miss(name, ax, "no jammed state")
    elif not frictional:
        rec.miss(name, None, "R_f: frictionless run (mu = 0)")
    for ax, hname, color, title, panel in ((axs[1, 0], "hist_eta_weak", "tab:blue", "(c) weak", "eta_weak"),
                                           (axs[1, 1], "hist_eta_strong", "tab:orange", "(d) strong", "eta_strong")):
        if not frictional:
            rec.miss(name, ax, "frictionless run (mu = 0): no mobilization")
        elif single is None:
            rec.miss(name, ax, "no jammed state")
        else:
            any_ |= eta_hist_panel(rec, name, panel, ax, single, hists, hname, color, title)
    save(fig, out, name, fmts)
    return any_


def fig7(rec, out, fmts, states):
    name = "fig7_isostaticity"
    with_rank = [s for s in states if math.isfinite(rigidity_value(s, "indeterminacy"))]
    if not with_rank:
        rec.miss(name, None, "no rigidity in the analysis: run `jamkit analyze --all --rigidity` "
                 "or `jamkit report --rigidity`")
        return False
    fig, (ax_i, ax_f) = plt.subplots(1, 2, figsize=(11, 4.2))
    variants = [("frictional", "", "C0", "o"), ("frictionless", "frictionless_", "C3", "s")]
    for label, pre, color, marker in variants:
        xs, ind, cnt, flo, ks = [], [], [], [], []
        for s in sorted(with_rank, key=lambda s: num(s.get("mean_overlap"))):
            n = rigidity_value(s, "n_nonrattlers")
            xi = num(s.get("mean_overlap"))
            if not (n > 0 and xi > 0):
                continue
            xs.append(xi), ks.append(s.get("state"))
            ind.append(rigidity_value(s, pre + "indeterminacy") / n)
            cnt.append(rigidity_value(s, pre + "counting_estimate") / n)
            flo.append(rigidity_value(s, pre + "floppy_modes") / n)
        rec.put(name, "indeterminacy", label, xi=xs, per_disk=ind, counting_per_disk=cnt, state=ks)
        rec.put(name, "floppy_modes", label, xi=xs, per_disk=flo, state=ks)
        if xs:
            ax_i.plot(xs, ind, marker, color=color, ms=5, label=f"{label}: rank")
            ax_i.plot(xs, cnt, "-", color=color, lw=1, label=f"{label}: counting")
            ax_f.plot(xs, flo, marker + "-", color=color, ms=5, lw=0.8, label=label)
    for ax in (ax_i, ax_f):
        ax.set_xscale("log")
        ax.set_xlabel(XI)
    ax_i.axhline(0.0, color="0.6", lw=0.6)
    ax_i.set_ylabel("degree of force indeterminacy / N'")
    ax_i.legend(fontsize=8)
    ax_f.set_ylabel("floppy modes / N'")
    ax_f.legend(fontsize=8)
    fig.tight_layout()
    save(fig, out, name, fmts)
    return True


def cluster_value(s, key):
    c = s.get("clusters")
    return num(c.get(key)) if isinstance(c, dict) else math.nan


def fig8(rec, out, fmts, run, states, single, hists):
    """Rigid clusters (docs/rigidity.md): one state's contacts coloured by cluster (the largest
    red, the other clusters of 3+ particles in cycling colours, single-bond clusters grey), and
    the largest cluster's fraction of particles against <xi_n>."""
    name = "fig8_rigid_clusters"
    with_c = [s for s in states if math.isfinite(cluster_value(s, "largest_fraction"))]
    if not with_c:
        rec.miss(name, None, "no clusters in the analysis: run `jamkit analyze --all --clusters` "
                 "(with --hist for the picture) or `jamkit report --clusters`")
        return False
    fig, (ax_p, ax_f) = plt.subplots(1, 2, figsize=(12, 5.4), gridspec_kw={"width_ratios": [1.2, 1]})
    xs = [num(s.get("mean_overlap")) for s in with_c]
    o = np.argsort(xs)
    xs = [xs[q] for q in o]
    fr = [cluster_value(with_c[q], "largest_fraction") for q in o]
    ks = [with_c[q].get("state") for q in o]
    variant = with_c[0]["clusters"].get("variant", "")
    ax_f.plot(xs, fr, "o-", color="C3", ms=5, lw=0.8, label=f"largest cluster ({variant} pebble game)")
    ax_f.set_xscale("log")
    ax_f.set_ylim(-0.03, 1.03)
    ax_f.set_xlabel(XI)
    ax_f.set_ylabel("largest rigid cluster / N")
    ax_f.legend(fontsize=8)
    rec.put(name, "largest_fraction", variant, xi=xs, largest_fraction=fr, state=ks)
    k = single.get("state") if single is not None else None
    g = hists.group(k) if k is not None else None
    labels = None
    if g is not None and "clusters" in g and "contact_cluster" in g["clusters"]:
        labels = np.asarray(g["clusters"]["contact_cluster"][...], float).astype(int)
        sizes = np.asarray(g["clusters"]["cluster_size"][...], float).astype(int)
    if labels is None:
        ax_p.text(0.5, 0.5, "no per-contact cluster labels in the histogram file\n"
                  "(jamkit analyze --all --clusters --hist FILE)", ha="center", va="center",
                  transform=ax_p.transAxes, fontsize=9)
        ax_p.set_axis_off()
        rec.miss(name, None, "no per-contact cluster labels (picture)")
    else:
        st = read_run_state(run, k)
        lx, ly = st["Lx"], st["Ly"]
        ax_p.set_xlim(0, lx)
        ax_p.set_ylim(0, ly)
        ax_p.set_aspect("equal")
        largest = int(np.argmax(sizes)) if len(sizes) else -1
        palette = [plt.cm.tab10(q) for q in (0, 1, 2, 4, 5, 6, 8, 9)]
        segs, colors, seg_cluster = [], [], []
        for c in range(len(labels)):
            lab = labels[c]
            if lab < 0 or c >= len(st["i"]):
                continue
            i, j = st["i"][c], st["j"][c]
            dx, dy = st["x"][j] - st["x"][i], st["y"][j] - st["y"][i]
            dx -= lx * np.rint(dx / lx)
            dy -= ly * np.rint(dy / ly)
            col = ((0.85, 0.1, 0.1, 1.0) if lab == largest else
                   palette[lab % len(palette)] if sizes[lab] >= 3 else (0.6, 0.6, 0.6, 1.0))
            for pc in periodic_pieces((st["x"][i], st["y"][i]), (dx, dy), lx, ly):
                segs.append([(pc[0], pc[1]), (pc[2], pc[3])])
                colors.append(col)
                seg_cluster.append(int(lab))
        ax_p.add_collection(LineCollection(segs, colors=colors, linewidths=1.0))
        ax_p.set_title(f"state {k}, {xi_label(single)}: rigid clusters (largest in red, "
                       "single bonds grey)", fontsize=9)
        rec.put(name, "picture", "segments", cluster=seg_cluster, n_segments=len(segs), state=k,
                largest=largest)
    save(fig, out, name, fmts)
    return True


def fig9(rec, out, fmts, analysis_path, states):
    """p and Delta z against phi - phi_J (docs/analysis.md, "Jamming scaling")."""
    name = "fig9_jamming_scaling"
    try:
        with open(analysis_path) as f:
            sc = json.load(f).get("scaling")
    except (OSError, ValueError, AttributeError):
        sc = None
    pj = num(sc.get("phi_J")) if isinstance(sc, dict) else math.nan
    if not math.isfinite(pj):
        rec.miss(name, None, "no phi_J in the analysis (\"scaling\" of `jamkit analyze --all`; it "
                 "needs 4 or more states with p > 0 and a minimum of the fit's residual)")
        return False
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key, label, fitkey in ((axs[0], "pressure", "p", "pressure"),
                                   (axs[1], "delta_z", r"$\Delta z$", "delta_z")):
        xs, ys = [], []
        for s in states:
            phi, y = num(s.get("packing_fraction")), num(s.get(key))
            if math.isfinite(phi) and phi > pj and y > 0:
                xs.append(phi - pj), ys.append(y)
        ax.plot(xs, ys, "o", color="C0", ms=5, label="states")
        f = sc.get(fitkey) or {}
        a, e = num(f.get("prefactor")), num(f.get("exponent"))
        fx = []
        if xs and math.isfinite(a) and math.isfinite(e):
            fx = np.geomspace(min(xs), max(xs), 50)
            err = num(f.get("exponent_error"))
            ax.plot(fx, a * fx ** e, "-", color="C3", lw=1,
                    label=f"fit: exponent {e:.3f} ± {err:.3f}" if math.isfinite(err) else f"fit: exponent {e:.3f}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$\phi - \phi_J$" + f"  (φ_J = {pj:.5f})")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
        rec.put(name, key, "states", dphi=xs, value=ys, fit_x=list(fx), phi_J=pj)
    save(fig, out, name, fmts)
    return True


def mobilized_threshold(states):
    for s in states:
        t = num(s.get("mobilized_threshold"))
        if math.isfinite(t):
            return t
    return MOBILIZED_DEFAULT


def fig5(rec, out, fmts, states, single, hists, frictional):
    name = "fig5_correlation"
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    any_ = False
    ax = axs[0]
    sc = hists.scatter(single.get("state")) if (single is not None and frictional) else None
    if sc is not None:
        fnn, eta = sc
        weak = fnn <= 1
        ax.scatter(fnn[weak], eta[weak], s=4, color="tab:blue", alpha=0.5, lw=0, label="weak")
        ax.scatter(fnn[~weak], eta[~weak], s=4, color="tab:orange", alpha=0.5, lw=0, label="strong")
        ax.axvline(1.0, color="0.5", lw=0.6, ls=":")
        ax.axhline(mobilized_threshold(states), color="0.5", lw=0.6, ls="--")
        ax.set_xlim(left=0)
        ax.set_ylim(-0.02, 1.05)
        ax.legend(fontsize=8, markerscale=3)
        ax.set_title(f"(a) {xi_label(single)}, {len(fnn)} contacts", fontsize=10, loc="left")
        rec.put(name, "scatter", f"state_{single.get('state')}", state=single.get("state"),
                fn_normalized=fnn, eta=eta)
        any_ = True
    else:
        rec.miss(name, ax, "frictionless run (mu = 0): no mobilization" if not frictional
                 else "no scatter data (no jammed state)")
    ax.set_xlabel(r"$\tilde f_n$")
    ax.set_ylabel(r"$\eta$")
    ax = axs[1]
    for key, m, fill, lab in (("pearson_weak", "o", "full", "weak"), ("pearson_strong", "o", "none", "strong")):
        x, y, _, ks = series(states, key)
        rec.put(name, "pearson", key, xi=x, value=y, state=ks)
        if len(x):
            any_ = True
            ax.plot(x, y, m + "-", fillstyle=fill, ms=5, lw=0.8, label=lab)
    if ax.lines:
        ax.set_xscale("log")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.legend(fontsize=8)
    else:
        rec.miss(name, ax, "no Pearson correlations (mu = 0 or no jammed state)")
    ax.set_xlabel(XI)
    ax.set_ylabel(r"Pearson correlation of $f_n$ and $\eta$")
    ax.set_title("(b) correlation, weak and strong contacts", fontsize=10, loc="left")
    save(fig, out, name, fmts)
    return any_


def clip_segment(p0, p1, lx, ly):
    """Liang-Barsky: the part of segment p0->p1 inside [0, lx] x [0, ly], or None."""
    t0, t1 = 0.0, 1.0
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    for p, q in ((-dx, p0[0]), (dx, lx - p0[0]), (-dy, p0[1]), (dy, ly - p0[1])):
        if p == 0:
            if q < 0:
                return None
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return None
    return (p0[0] + t0 * dx, p0[1] + t0 * dy, p0[0] + t1 * dx, p0[1] + t1 * dy)


def periodic_pieces(p0, d, lx, ly):
    """The segment p0 -> p0 + d (shorter than the box) drawn in all periodic images, clipped to
    the box: the pieces tile the segment, so their lengths add up to |d|."""
    pieces = []
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            a = (p0[0] + sx * lx, p0[1] + sy * ly)
            c = clip_segment(a, (a[0] + d[0], a[1] + d[1]), lx, ly)
            if c is not None and (c[2] - c[0]) ** 2 + (c[3] - c[1]) ** 2 > 0:
                pieces.append(c)
    return pieces


def read_run_state(run, k):
    if h5py is None:
        raise InputProblem(f"{run}: h5py is not available to this python")
    try:
        f = h5py.File(run, "r")
    except OSError as e:
        raise InputProblem(f"{run}: cannot open as HDF5: {e}")
    with f:
        g = f.get(f"states/{k}")
        if g is None:
            raise InputProblem(f"{run}: no group /states/{k}")
        try:
            st = {n: np.asarray(g[n][...], float) for n in ("x", "y", "radius")}
            c = g["contacts"]
            st.update({n: np.asarray(c[n][...], float) for n in ("fn", "ft", "overlap")})
            st["i"] = np.asarray(c["i"][...], int)
            st["j"] = np.asarray(c["j"][...], int)
            st["Lx"], st["Ly"] = float(g.attrs["Lx"]), float(g.attrs["Ly"])
        except KeyError as e:
            raise InputProblem(f"{run}: /states/{k} lacks {e} (docs/run-file.md)")
        st["friction_attr"] = num(g.attrs.get("friction"))
    return st


def fig6(rec, out, fmts, run, single, states, all_states):
    name = "fig6_force_chains"
    k = single.get("state") if single is not None else (all_states[-1].get("state") if all_states else 0)
    st = read_run_state(run, k)
    lx, ly = st["Lx"], st["Ly"]
    n = len(st["x"])
    mu = num(single.get("friction")) if single is not None else math.nan
    if not math.isfinite(mu):
        mu = st["friction_attr"]
    thr = mobilized_threshold(states)
    aspect = ly / lx
    # Wider for large packings (about 1000 disks per 7.5 inches of width, up to 14 inches), so
    # that a disk stays several points wide.
    width = min(14.0, max(7.5, 7.5 * math.sqrt(n / 2000.0)))
    fig, ax = plt.subplots(figsize=(width, width * aspect + 1.2))
    ax.set_xlim(0, lx)
    ax.set_ylim(0, ly)
    ax.set_aspect("equal")
    # Line width in points: 0.1 mean disk diameters per unit f~n, so the mean force draws a line
    # a tenth of a disk wide and the strongest chains (f~n ~ 4) less than half a disk.
    fig.canvas.draw()
    bbox = ax.get_window_extent()
    pt_per_unit = bbox.width / lx * 72.0 / fig.dpi
    pos = st["fn"] > 0
    loaded = np.zeros(n, bool)
    loaded[st["i"][pos]] = True
    loaded[st["j"][pos]] = True
    circles, faces = [], []
    n_images = 0
    for q in range(n):
        r = st["radius"][q]
        for sx in (-1, 0, 1):
            for sy in (-1, 0, 1):
                cx, cy = st["x"][q] + sx * lx, st["y"][q] + sy * ly
                if -r < cx < lx + r and -r < cy < ly + r:
                    circles.append(Circle((cx, cy), r))
                    faces.append("0.88" if loaded[q] else "white")
                    n_images += 1
    ax.add_collection(PatchCollection(circles, facecolors=faces, edgecolors="0.55", linewidths=0.4))
    mean_fn = st["fn"][pos].mean() if pos.any() else math.nan
    segs, widths, colors, owner = [], [], [], []
    per_contact = {"i": [], "j": [], "fn": [], "fn_normalized": [], "width": [], "strong": [],
                   "mobilized": [], "length": [], "drawn_length": []}
    mob_pts = []
    scale = 0.1 * 2.0 * pt_per_unit  # points per unit f~n (mean diameter 2 rbar)
    for c in np.nonzero(pos)[0]:
        i, j = st["i"][c], st["j"][c]
        dx, dy = st["x"][j] - st["x"][i], st["y"][j] - st["y"][i]
        dx -= lx * np.rint(dx / lx)
        dy -= ly * np.rint(dy / ly)
        fnn = st["fn"][c] / mean_fn
        strong = fnn > 1
        mobil = bool(mu > 0 and abs(st["ft"][c]) / (mu * st["fn"][c]) > thr)
        w = scale * fnn
        pieces = periodic_pieces((st["x"][i], st["y"][i]), (dx, dy), lx, ly)
        for p in pieces:
            segs.append([(p[0], p[1]), (p[2], p[3])])
            widths.append(w)
            colors.append("tab:red" if strong else "tab:blue")
            owner.append(int(c))
        length = math.hypot(dx, dy)
        per_contact["i"].append(int(i))
        per_contact["j"].append(int(j))
        per_contact["fn"].append(float(st["fn"][c]))
        per_contact["fn_normalized"].append(float(fnn))
        per_contact["width"].append(float(w))
        per_contact["strong"].append(bool(strong))
        per_contact["mobilized"].append(mobil)
        per_contact["length"].append(length)
        per_contact["drawn_length"].append(float(sum(math.hypot(p[2] - p[0], p[3] - p[1]) for p in pieces)))
        if mobil:
            # Contact point on the line of centres, r_i - xi/2 from the centre of i.
            t = (st["radius"][i] - 0.5 * st["overlap"][c]) / length
            mob_pts.append((wrap_into(st["x"][i] + t * dx, lx), wrap_into(st["y"][i] + t * dy, ly)))
    ax.add_collection(LineCollection(segs, linewidths=widths, colors=colors, capstyle="butt"))
    if mob_pts:
        mp = np.array(mob_pts)
        ax.plot(mp[:, 0], mp[:, 1], "o", ms=max(2.0, 0.3 * 2 * pt_per_unit), mfc="none",
                mec="tab:green", mew=1.2)
    legend = [Line2D([], [], color="tab:blue", lw=2, label=r"weak ($\tilde f_n \leq 1$)"),
              Line2D([], [], color="tab:red", lw=4, label=r"strong ($\tilde f_n > 1$)")]
    if mob_pts:
        legend.append(Line2D([], [], ls="", marker="o", mfc="none", mec="tab:green", mew=1.2,
                             label=rf"fully mobilized ($\eta > {thr:g}$)"))
    ax.set_xlabel(r"$x$  [$\bar r$]")
    ax.set_ylabel(r"$y$  [$\bar r$]")
    xi = num(single.get("mean_overlap")) if single is not None else 0.0
    title = f"state {k}: {n} disks, {int(pos.sum())} force-bearing contacts"
    if pos.any():
        title += rf", $\langle\xi_n\rangle$ = {xi:.2e}; line width $\propto f_n$"
        ax.legend(handles=legend, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.09),
                  ncol=len(legend), frameon=False)
    else:
        title += " (unjammed: disks only)"
        rec.miss(name, None, f"state {k} has no force-bearing contact: disks only")
    if pos.any() and not (mu > 0):
        rec.miss(name, None, "mobilization not marked: mu = 0 or unknown")
    ax.set_title(title, fontsize=9)
    rec.put(name, "chains", "contacts", state=k, Lx=lx, Ly=ly, mu=mu, mean_fn=mean_fn,
            points_per_unit_fn_normalized=scale, n_disks=n, n_disk_images=n_images, **per_contact)
    rec.put(name, "chains", "segments", xy=[s[0] + s[1] for s in segs], contact=owner,
            width=widths)
    save(fig, out, name, fmts)
    return True


def wrap_into(v, l):
    """A coordinate wrapped into [0, l)."""
    return v - l * math.floor(v / l)


# ---------------------------------------------------------------------------------------------
# Summary

COLUMNS = [  # (key in the analysis JSON, column header of report.md, format)
    ("state", "state", "{}"), ("mean_overlap", "⟨ξn⟩", "{:.3e}"), ("packing_fraction", "φ", "{:.4f}"),
    ("n_contacts", "Nc", "{:.0f}"), ("n_rattlers", "rattlers", "{:.0f}"), ("z", "z", "{:.3f}"),
    ("z_iso", "z_iso", "{:.3f}"), ("delta_z", "Δz", "{:.3f}"), ("rf_weak", "R_f weak", "{:.4f}"),
    ("rf_strong", "R_f strong", "{:.4f}"), ("fit_fn.delta", "δn", "{:.3f}"),
    ("fit_fn.b", "bn", "{:.3f}"), ("fit_fn.w", "wn", "{:.3f}"), ("fit_fn.nu", "νn", "{:.3f}"),
    ("fit_ft.b", "bt", "{:.3f}"),
]
# How good the fits are (docs/fits.md): reduced chi^2, distance of the fitted P(f~n) from
# normalization and unit mean, and the AIC of the exponential / Gaussian special cases minus the
# free fit's (positive: the free delta is preferred).
QUALITY_COLUMNS = [
    ("state", "state", "{}"), ("fit_fn.chi2_red", "χ²_red (fn)", "{:.3g}"),
    ("fit_fn.norm_error", "norm error", "{:.2e}"), ("fit_fn.mean_error", "mean error", "{:.2e}"),
    ("fit_fn_exp.delta_aic", "ΔAIC exp", "{:.3g}"), ("fit_fn_gauss.delta_aic", "ΔAIC gauss", "{:.3g}"),
    ("fit_ft.chi2_red", "χ²_red (ft)", "{:.3g}"),
]
INTEGER_KEYS = ("state", "n_contacts", "n_rattlers", "indeterminacy", "counting", "floppy")
def rigidity_value(s, key):
    """A number of the state's "rigidity" object (jamkit analyze --rigidity), NaN without one."""
    r = s.get("rigidity")
    return num(r.get(key)) if isinstance(r, dict) else math.nan


def indeterminacy(s):
    return rigidity_value(s, "indeterminacy")


def lookup(s, key):
    if "." in key:
        a, b = key.split(".", 1)
        f = s.get(a)
        return num(f.get(b)) if isinstance(f, dict) and f.get("converged") is not False else math.nan
    v = s.get(key)
    return v if key == "state" else num(v)


def summary_rows(states):
    """The two tables of report.md (states, fit quality) as columns and one row dict per state."""
    with_ind = any(math.isfinite(indeterminacy(s)) for s in states)
    cols = COLUMNS + ([("indeterminacy", "indeterminacy (rank)", "{:.0f}"),
                       ("counting", "counting estimate", "{:.0f}"),
                       ("floppy", "floppy modes", "{:.0f}")] if with_ind else [])
    rows = []
    for s in states:
        row = {key: lookup(s, key) for key, _, _ in COLUMNS + QUALITY_COLUMNS}
        if with_ind:
            row["indeterminacy"] = indeterminacy(s)
            row["counting"] = rigidity_value(s, "counting_estimate")
            row["floppy"] = rigidity_value(s, "floppy_modes")
        rows.append(row)
    return cols, QUALITY_COLUMNS, rows


def csv_cell(key, v):
    if isinstance(v, float) and not math.isfinite(v):
        return "nan"
    if key in INTEGER_KEYS and isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def fmt_cell(v, f):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f.format(v)


FIGURES = [
    ("fig1_fn_distribution", "Normal forces: P(f̃n) with fits (linear, log-linear, log-log) for "
     "a few states; σ, γ1, γ2 of f̃n against ⟨ξn⟩ (paper Fig. 1)."),
    ("fig2_fit_parameters", "Fit parameters δ, b, w, ν of P(f̃n) against ⟨ξn⟩ with standard "
     "errors (paper Fig. 2)."),
    ("fig3_ft_distribution", "Tangential forces: P(f̃t) with fits; b_t; ⟨|ft|⟩ (line: linear "
     "growth) and σ_t against ⟨ξn⟩ (paper Fig. 3)."),
    ("fig4_mobilization", "Mobilization: P(η); R_f of weak and strong contacts and Δz against "
     "⟨ξn⟩; η histograms of weak and strong contacts of one state (paper Fig. 4)."),
    ("fig5_correlation", "η against f̃n for one state; Pearson correlation of fn and η for weak and "
     "strong contacts against ⟨ξn⟩ (paper Fig. 5)."),
    ("fig6_force_chains", "Force chains of one state: disks, contacts as lines of width ∝ fn "
     "(blue weak, red strong), fully mobilized contacts circled in green; contacts crossing the "
     "periodic boundary are drawn on both sides."),
    ("fig7_isostaticity", "Distance from isostaticity: degree of force indeterminacy (2Nc − rank "
     "of the equilibrium matrix; frictionless: Nc − rank) per non-rattler disk, against the "
     "counting estimate from z − z_iso (lines), and floppy modes per non-rattler disk, against "
     "⟨ξn⟩ (`jamkit analyze --all --rigidity` or `jamkit report --rigidity`; docs/rigidity.md)."),
    ("fig8_rigid_clusters", "Rigid clusters by the pebble game (docs/rigidity.md): the contacts of "
     "one state coloured by cluster (largest red, single bonds grey) and the largest cluster's "
     "fraction of the particles against ⟨ξn⟩ (`jamkit analyze --all --clusters` or "
     "`jamkit report --clusters`)."),
    ("fig9_jamming_scaling", "Jamming scaling: pressure and Δz against φ − φ_J with the power-law "
     "fits of `scaling` (φ_J from the pressure fit; docs/analysis.md)."),
]


def shown_path(p, out):
    """A path as the report shows it: relative to the report directory when inside it."""
    rel = os.path.relpath(os.path.abspath(p), os.path.abspath(out))
    return rel if not rel.startswith("..") else p


def write_report(out, args, states, cols, qcols, rows, rec, drawn, chosen, single, fmts, notes):
    L = [f"# jamkit report: {args.run}", ""]
    jammed = [s for s in states if num(s.get("n_contacts")) > 0]
    mu = [num(s.get("friction")) for s in states if math.isfinite(num(s.get("friction")))]
    L.append(f"{len(states)} stored states, {len(jammed)} with force-bearing contacts; "
             f"μ = {mu[0]:g}" if mu else f"{len(states)} stored states, {len(jammed)} jammed; μ unknown")
    if states:
        L[-1] += f"; N = {states[0].get('n_particles')} disks"
        rule = states[0].get("rattler_rule")
        if rule:
            L[-1] += f"; rattler rule: {rule}"
    L.append("")
    L.append(f"Analysis: `{shown_path(args.analysis, out)}`; histograms: `{shown_path(args.hist, out)}`. "
             "Units: r̄ = 1, force kn·r̄.")
    L.append("")
    if notes:
        L += ["## What is missing", ""] + [f"- {n}" for n in notes] + [""]
    L += ["## States", "", "| " + " | ".join(h for _, h, _ in cols) + " |",
          "|" + "---|" * len(cols)]
    for r in rows:
        L.append("| " + " | ".join(fmt_cell(r[key], f) for key, _, f in cols) + " |")
    L += ["", "### Fit quality", "", "χ²_red of the P(f̃n) and P(f̃t) fits; how far the fitted "
          "P(f̃n) is from normalization and from unit mean; AIC of the exponential (δ = 1) and "
          "Gaussian (δ = 2) fits minus the free fit's (positive: the free δ is better).", "",
          "| " + " | ".join(h for _, h, _ in qcols) + " |", "|" + "---|" * len(qcols)]
    for r in rows:
        L.append("| " + " | ".join(fmt_cell(r[key], f) for key, _, f in qcols) + " |")
    full = [f"[{n}]({n})" for n in ("analysis.json", "analysis.csv", "analysis.h5")
            if os.path.exists(os.path.join(out, n))]
    L += ["", "Machine-readable: [summary.csv](summary.csv), [summary.json](summary.json)"
          + (f"; the full analysis: {', '.join(full)} (docs/analysis-output.md)" if full else "")
          + "; every plotted array: [figure_data.json](figure_data.json).", ""]
    if chosen:
        L.append("Distributions drawn for states " + ", ".join(str(s.get("state")) for s in chosen)
                 + (f"; single-state panels use state {single.get('state')}." if single else "."))
        L.append("")
    L += ["## Figures", ""]
    for name, caption in FIGURES:
        L.append(f"### {name}")
        L.append("")
        if drawn.get(name):
            L.append(f"![{name}]({name}.png)")
            L.append("")
            L.append(caption + " Files: " + ", ".join(f"[{name}.{e}]({name}.{e})" for e in fmts) + ".")
        else:
            L.append("Not drawn: nothing to plot. " + caption)
        for m in rec.missing.get(name, []):
            L.append(f"- missing: {m}")
        L.append("")
    if os.path.exists(os.path.join(out, "vtk", "states.pvd")):
        L += ["## ParaView", "", "Open [vtk/states.pvd](vtk/states.pvd): per state the disks "
              "(radius, velocity, net force) and the contacts (fn, ft, η) over ⟨ξn⟩.", ""]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(L))


# ---------------------------------------------------------------------------------------------

def pick_states(jammed, requested, n_default=4):
    if requested:
        by = {s.get("state"): s for s in jammed}
        missing = [k for k in requested if k not in by]
        if missing:
            raise InputProblem(f"--states: no jammed state {missing} in the analysis")
        return [by[k] for k in requested]
    if len(jammed) <= n_default:
        return list(jammed)
    idx = np.unique(np.round(np.linspace(0, len(jammed) - 1, n_default)).astype(int))
    return [jammed[q] for q in idx]


def check_formats(text, fmts):
    """Every format one matplotlib can write, else InputProblem (exit code 2) naming it."""
    supported = plt.figure().canvas.get_supported_filetypes()
    plt.close("all")
    bad = [f for f in fmts if f.lower() not in supported]
    if bad:
        raise InputProblem(f"--formats = {text}: unknown figure format {bad[0]!r} "
                           f"(this matplotlib writes: {', '.join(sorted(supported))})")


OUTPUT_FILES = ("report.md", "summary.csv", "summary.json", "figure_data.json")


def check_outputs(out, fmts, inputs):
    """An output never replaces an input, and only regular files are replaced (docs/report.md)."""
    if os.path.lexists(out) and not os.path.isdir(out):
        raise InputProblem(f"{out}: -o: exists and is not a directory")
    if not os.path.isdir(out):
        return
    names = list(OUTPUT_FILES) + [f"{fig}.{e}" for fig, _ in FIGURES for e in fmts]
    for name in names:
        p = os.path.join(out, name)
        if not os.path.lexists(p):
            continue
        if os.path.islink(p) or not os.path.isfile(p):
            raise InputProblem(f"{p}: -o: not a regular file: only regular files are replaced")
        for q in inputs:
            if q and os.path.exists(q) and os.path.samefile(p, q):
                raise InputProblem(f"{p}: -o: is the input {q}: an output never replaces an input")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--analysis", required=True, help="analysis JSON (docs/analysis-output.md)")
    ap.add_argument("--hist", help="histogram HDF5 file (default: the run file)")
    ap.add_argument("--run", required=True, help="run file (docs/run-file.md)")
    ap.add_argument("-o", "--output", required=True, help="output directory")
    ap.add_argument("--compare", nargs="*", default=[], help="further analysis JSON files (Fig. 2)")
    ap.add_argument("--labels", nargs="*", default=[], help="labels: this run, then each --compare")
    ap.add_argument("--states", nargs="*", type=int, default=[], help="states for the distributions")
    ap.add_argument("--state", type=int, help="state for the single-state panels (default: last jammed)")
    ap.add_argument("--formats", default="png,pdf", help="comma-separated figure formats")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    args.hist = args.hist or args.run
    out = args.output
    fmts = [f.strip() for f in args.formats.split(",") if f.strip()]
    if "png" not in fmts:
        fmts.insert(0, "png")  # report.md embeds the PNGs
    check_formats(args.formats, fmts)
    check_outputs(out, fmts, [args.analysis, args.hist, args.run] + list(args.compare))
    os.makedirs(out, exist_ok=True)

    states = load_analysis(args.analysis)
    if not os.path.exists(args.run):
        raise InputProblem(f"{args.run}: no such file")
    hists = Histograms(args.hist)
    labels = list(args.labels) + [None] * (1 + len(args.compare))
    runs = [(labels[0] or run_label(args.analysis), states)]
    for q, c in enumerate(args.compare):
        runs.append((labels[q + 1] or run_label(c), load_analysis(c)))

    jammed = [s for s in states if num(s.get("n_contacts")) > 0 and num(s.get("mean_overlap")) > 0]
    jammed.sort(key=lambda s: num(s.get("mean_overlap")))
    frictional = any(num(s.get("friction")) > 0 for s in states)
    chosen = pick_states(jammed, args.states)
    single = None
    if args.state is not None:
        single = next((s for s in states if s.get("state") == args.state), None)
        if single is None:
            raise InputProblem(f"--state {args.state}: not in the analysis")
    elif jammed:
        single = jammed[-1]

    rec = Recorder()
    notes = []
    if not states:
        notes.append("the analysis holds no state")
    elif not jammed:
        notes.append("no jammed state (no state has force-bearing contacts): no force figures; "
                     "the packing picture shows the disks only")
    elif len(jammed) == 1:
        notes.append("only one jammed state: the curves against ⟨ξn⟩ have a single point")
    if states and not frictional:
        notes.append("frictionless run (μ = 0): no tangential forces, no mobilization (Fig. 3, "
                     "parts of Figs. 4 and 5)")
    drawn = {}
    if jammed:
        drawn["fig1_fn_distribution"] = fig1(rec, out, fmts, jammed, chosen, hists)
        drawn["fig2_fit_parameters"] = fig2(rec, out, fmts, runs)
        drawn["fig3_ft_distribution"] = fig3(rec, out, fmts, jammed, chosen, hists, frictional)
        drawn["fig4_mobilization"] = fig4(rec, out, fmts, jammed, chosen, single, hists, frictional)
        drawn["fig5_correlation"] = fig5(rec, out, fmts, jammed, single, hists, frictional)
    else:
        for name, _ in FIGURES[:5]:
            rec.missing.setdefault(name, []).append("no jammed state")
            drawn[name] = False
    for name, ok in list(drawn.items()):  # an all-empty figure is not kept
        if not ok:
            for e in fmts:
                p = os.path.join(out, f"{name}.{e}")
                if os.path.exists(p):
                    os.remove(p)
    drawn["fig6_force_chains"] = fig6(rec, out, fmts, args.run, single, jammed, states) if states else False
    drawn["fig7_isostaticity"] = fig7(rec, out, fmts, jammed)
    drawn["fig8_rigid_clusters"] = fig8(rec, out, fmts, args.run, jammed, single, hists)
    drawn["fig9_jamming_scaling"] = fig9(rec, out, fmts, args.analysis, jammed)

    cols, qcols, rows = summary_rows(states)
    keys = [key for key, _, _ in cols] + [key for key, _, _ in qcols if key != "state"]
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in rows:
            w.writerow([csv_cell(key, r[key]) for key in keys])
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(clean({"columns": keys, "rows": rows}), f, indent=1)
    with open(os.path.join(out, "figure_data.json"), "w") as f:
        json.dump(clean({"figures": rec.data, "missing": rec.missing, "drawn": drawn,
                         "notes": notes, "chosen_states": [s.get("state") for s in chosen],
                         "single_state": single.get("state") if single else None,
                         "runs": [r[0] for r in runs]}), f)
    write_report(out, args, states, cols, qcols, rows, rec, drawn, chosen, single, fmts, notes)
    if not args.quiet:
        n = sum(1 for v in drawn.values() if v)
        print(f"report: {n} of {len(FIGURES)} figures, {len(states)} states -> {out}/report.md")
        for m in notes:
            print(f"report: {m}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except InputProblem as e:
        print(f"jamkit_report: error: {e}", file=sys.stderr)
        sys.exit(2)
