"""Checks a report directory against the analysis and run it was drawn from.

usage: check_report.py REPORT_DIR FIXTURE_DIR MODE [COMPARE_JSON] [--chosen K,K,...] [--single K]

MODE is the fixture's (full, one_state, unjammed, frictionless). Every array the report says it
drew (figure_data.json) is compared with the analysis input (analysis.json, analysis.h5) or
recomputed here from the run file (force-chain picture); the fit curves are recomputed from the
fit parameters with docs/fits.md's formulas. Exits non-zero with a message on the first mismatch.
"""
import argparse
import csv
import json
import os

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("rep")
ap.add_argument("fx")
ap.add_argument("mode")
ap.add_argument("compare", nargs="?")
ap.add_argument("--chosen", help="states the report was asked to draw (--states)")
ap.add_argument("--single", type=int, help="state of the single-state panels (--state)")
args = ap.parse_args()
rep, fx, mode, compare = args.rep, args.fx, args.mode, args.compare
A = json.load(open(os.path.join(fx, "analysis.json")))["states"]
H = h5py.File(os.path.join(fx, "analysis.h5"), "r")
R = h5py.File(os.path.join(fx, "run.h5"), "r")
D = json.load(open(os.path.join(rep, "figure_data.json")))
F = D["figures"]
by_state = {s["state"]: s for s in A}
jammed = sorted([s for s in A if s["n_contacts"] > 0], key=lambda s: s["mean_overlap"])


def close(a, b, what, rtol=1e-12, atol=0.0):
    a = np.asarray([np.nan if v is None else v for v in np.ravel(a)], float)
    b = np.asarray([np.nan if v is None else v for v in np.ravel(b)], float)
    assert a.shape == b.shape, (what, a.shape, b.shape)
    assert np.allclose(a, b, rtol=rtol, atol=atol, equal_nan=True), (what, a[:5], b[:5])


def hist_equal(entry, k, name, what):
    g = H[f"analysis/states/{k}/{name}"]
    for key in ("density", "density_error"):
        close(entry[key], g[key][...], f"{what} state {k} {key}")
    if "centers" in entry:
        close(entry["centers"], g["centers"][...], f"{what} state {k} centers")
    if "edges" in entry:
        close(entry["edges"], g["edges"][...], f"{what} state {k} edges")


def usable(s, sub):
    """The fit of a state as the report may draw it: present, converged and off its bounds
    (docs/report.md: failed or at-bound fits are hollow markers, never curves or series)."""
    f = s.get(sub)
    ok = isinstance(f, dict) and f.get("converged") is not False and not f.get("at_bound")
    return f if ok else None


def series_equal(entry, key, sub=None, err=None):
    rows = [s for s in jammed if (usable(s, sub) if sub else s) is not None
            and (s[sub] if sub else s).get(key) is not None]
    close(entry["xi"], [s["mean_overlap"] for s in rows], f"{key} xi")
    close(entry["value"], [(s[sub] if sub else s)[key] for s in rows], f"{key} value")
    if err == "errors":
        close(entry["error"], [s[sub]["errors"][key] for s in rows], f"{key} error")
    elif err:
        close(entry["error"], [s[sub][err] for s in rows], f"{key} error")


def p_fn(x, f):  # docs/fits.md, written out independently of the report script
    return np.power(x, f["nu"]) * np.exp(-np.abs((x - f["b"]) / f["w"]) ** f["delta"]) / f["N"]


def p_ft(x, f):
    return np.exp(-(x / f["w"] - f["b"]) ** 2) / f["N"]


expect = {"full": {1, 2, 3, 4, 5, 6}, "one_state": {1, 2, 3, 4, 5, 6}, "unjammed": {6},
          "frictionless": {1, 2, 4, 6}}[mode]
names = {1: "fig1_fn_distribution", 2: "fig2_fit_parameters", 3: "fig3_ft_distribution",
         4: "fig4_mobilization", 5: "fig5_correlation", 6: "fig6_force_chains"}
for q, name in names.items():
    assert bool(D["drawn"].get(name)) == (q in expect), (name, D["drawn"].get(name))
    png = os.path.join(rep, name + ".png")
    if q in expect:
        with open(png, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n", png
        assert os.path.getsize(png) > 5000, png
    else:
        assert not os.path.exists(png), png

chosen = D["chosen_states"]
want = [int(v) for v in args.chosen.split(",")] if args.chosen else [s["state"] for s in jammed][:4]
assert chosen == want, (chosen, want)
single = D["single_state"]
if args.single is not None:
    assert single == args.single, single
elif jammed:
    assert single == jammed[-1]["state"]

if 1 in expect:
    f1 = F["fig1_fn_distribution"]
    for k in chosen:
        hist_equal(f1["linear"][f"hist_state_{k}"], k, "hist_fn_lin", "fig1 linear")
        hist_equal(f1["loglog"][f"hist_state_{k}"], k, "hist_fn_log", "fig1 loglog")
        for panel in ("linear", "loglog"):
            if usable(by_state[k], "fit_fn") is None:
                assert f"fit_state_{k}" not in f1[panel], "a failed fit is not drawn"
                assert f"state {k}: no converged fit_fn" in D["missing"]["fig1_fn_distribution"]
                continue
            c = f1[panel][f"fit_state_{k}"]
            close(c["y"], p_fn(np.array(c["x"]), by_state[k]["fit_fn"]), f"fig1 {panel} fit {k}", 1e-9)
    last = chosen[-1]  # the special cases are drawn for the last state drawn
    for key in ("fit_fn_exp", "fit_fn_gauss"):
        if usable(by_state[last], key) is None:  # failed or at its bound: not drawn
            assert f"{key}_state_{last}" not in f1["loglinear_special"], f"a failed {key} is not drawn"
            continue
        c = f1["loglinear_special"][f"{key}_state_{last}"]
        close(c["y"], p_fn(np.array(c["x"]), by_state[last][key]), f"fig1 {key}", 1e-9)
    for key in ("fn_sigma", "fn_skewness", "fn_excess_kurtosis"):
        series_equal(f1["moments"][key], key)

if 2 in expect:
    f2 = F["fig2_fit_parameters"]
    for p in ("delta", "b", "w", "nu"):
        series_equal(next(iter(f2[p].values())), p, "fit_fn", "errors")
        if compare:
            C = json.load(open(compare))["states"]
            other = list(f2[p].values())[1]
            rows = sorted([s for s in C if usable(s, "fit_fn")], key=lambda s: s["mean_overlap"])
            close(other["value"], [s["fit_fn"][p] for s in rows], f"compare {p}")
            assert len([k for k in f2[p] if k != "axis"]) == 2, list(f2[p])

if 3 in expect:
    f3 = F["fig3_ft_distribution"]
    for k in chosen:
        hist_equal(f3["linear"][f"hist_state_{k}"], k, "hist_ft_lin", "fig3 linear")
        c = f3["linear"][f"fit_state_{k}"]
        close(c["y"], p_ft(np.array(c["x"]), by_state[k]["fit_ft"]), f"fig3 fit {k}", 1e-9)
    series_equal(f3["b_t"]["b_t"], "b", "fit_ft", "b_error")
    series_equal(f3["mean_ft"]["mean_ft"], "mean_ft")
    series_equal(f3["ft_sigma"]["ft_sigma"], "ft_sigma")
    # The reference line is linear in <xi_n>: value / xi constant.
    ref = f3["mean_ft"]["linear_reference"]
    r = np.array(ref["value"]) / np.array(ref["xi"])
    close(r, np.full(len(r), r[0]), "fig3 linear reference", 1e-9)

if 4 in expect:
    f4 = F["fig4_mobilization"]
    series_equal(f4["rf_dz"]["delta_z"], "delta_z")
    if mode != "frictionless":
        for k in chosen:
            hist_equal(f4["P_eta"][f"hist_state_{k}"], k, "hist_eta_lin", "fig4 P(eta)")
        series_equal(f4["rf_dz"]["rf_weak"], "rf_weak")
        series_equal(f4["rf_dz"]["rf_strong"], "rf_strong")
        hist_equal(f4["eta_weak"][f"hist_state_{single}"], single, "hist_eta_weak", "fig4 weak")
        hist_equal(f4["eta_strong"][f"hist_state_{single}"], single, "hist_eta_strong", "fig4 strong")
    else:
        assert "P_eta" not in f4 and len(f4["rf_dz"]["rf_weak"]["value"]) == 0

if 5 in expect:
    f5 = F["fig5_correlation"]
    sc = f5["scatter"][f"state_{single}"]
    close(sc["fn_normalized"], H[f"analysis/states/{single}/scatter/fn_normalized"][...], "fig5 fn")
    close(sc["eta"], H[f"analysis/states/{single}/scatter/eta"][...], "fig5 eta")
    series_equal(f5["pearson"]["pearson_weak"], "pearson_weak")
    series_equal(f5["pearson"]["pearson_strong"], "pearson_strong")

# Force chains, recomputed from the run file: which contacts, widths proportional to fn, weak /
# strong split at the mean, mobilization, and periodic images that tile each contact exactly.
f6 = F["fig6_force_chains"]["chains"]
c6 = f6["contacts"]
k = c6["state"]
g = R[f"states/{k}"]
lx, ly = float(g.attrs["Lx"]), float(g.attrs["Ly"])
fn, ft = g["contacts/fn"][...], g["contacts/ft"][...]
ci, cj = g["contacts/i"][...], g["contacts/j"][...]
x, y = g["x"][...], g["y"][...]
pos = fn > 0
assert len(c6["fn"]) == int(pos.sum()), (len(c6["fn"]), pos.sum())
close(c6["i"], ci[pos], "fig6 i")
close(c6["j"], cj[pos], "fig6 j")
close(c6["fn"], fn[pos], "fig6 fn")
if pos.any():
    fnn = fn[pos] / fn[pos].mean()
    close(c6["fn_normalized"], fnn, "fig6 fn_normalized", 1e-12)
    w = np.array(c6["width"])
    close(w / fnn, np.full(len(w), w[0] / fnn[0]), "fig6 width proportional to fn", 1e-12)
    assert list(c6["strong"]) == list(fnn > 1)
    mu = by_state[k]["friction"]
    if mu > 0:
        assert list(c6["mobilized"]) == list(np.abs(ft[pos]) / (mu * fn[pos]) > 0.99)
        assert any(c6["mobilized"])
    else:
        assert not any(c6["mobilized"])
    dx = x[cj[pos]] - x[ci[pos]]
    dy = y[cj[pos]] - y[ci[pos]]
    dx -= lx * np.round(dx / lx)
    dy -= ly * np.round(dy / ly)
    length = np.hypot(dx, dy)
    seg = np.array(f6["segments"]["xy"])
    owner = np.array(f6["segments"]["contact"])
    eps = 1e-9
    assert np.all(seg[:, [0, 2]] >= -eps) and np.all(seg[:, [0, 2]] <= lx + eps), "segment outside box"
    assert np.all(seg[:, [1, 3]] >= -eps) and np.all(seg[:, [1, 3]] <= ly + eps), "segment outside box"
    drawn = np.zeros(len(fn))
    np.add.at(drawn, owner, np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]))
    close(drawn[pos], length, "fig6 pieces add up to the contact", 1e-9)
    pieces = np.bincount(owner, minlength=len(fn))[pos]
    # A contact crosses the boundary iff its minimum image differs from the raw difference.
    crossing = (np.abs(dx - (x[cj[pos]] - x[ci[pos]])) > 1e-9) | \
               (np.abs(dy - (y[cj[pos]] - y[ci[pos]])) > 1e-9)
    assert crossing.any(), "fixture should have contacts across the boundary"
    assert np.all(pieces[crossing] >= 2) and np.all(pieces[~crossing] == 1), "periodic images"

# The summary table: one row per stored state, values from the analysis.
with open(os.path.join(rep, "summary.csv")) as f:
    rows = list(csv.DictReader(f))
assert len(rows) == len(A), (len(rows), len(A))
for row, s in zip(rows, A):
    assert int(row["state"]) == s["state"]
    for key in ("mean_overlap", "packing_fraction", "z", "z_iso", "delta_z", "rf_weak"):
        v = s.get(key)
        close(float(row[key]), np.nan if v is None else v, f"summary {key}")
    for p in ("delta", "b", "w", "nu"):
        v = usable(s, "fit_fn")[p] if usable(s, "fit_fn") else np.nan
        close(float(row["fit_fn." + p]), v, f"summary fit_fn.{p}")
md = open(os.path.join(rep, "report.md")).read()
assert md.count("\n| ") == 2 * (len(A) + 1), "two tables, one row per state plus the header"
for q in expect:
    assert f"]({names[q]}.png)" in md, names[q]
phrase = {"unjammed": "no jammed state", "frictionless": "frictionless run",
          "one_state": "only one jammed state", "full": "## States"}[mode]
assert phrase in md, phrase
print(f"report {mode}: ok ({len(A)} states, figures {sorted(expect)})")

# The table of report.md: columns found by their header, values as printed from the analysis.
def table(after):
    """The rows of the first markdown table after the heading `after`."""
    rows = []
    for l in md.split(after, 1)[1].splitlines():
        if l.startswith("| "):
            rows.append([c.strip() for c in l.strip("|").split("|")])
        elif rows and not l.startswith("|-"):
            break
    return rows[0], rows[1:]


head, body = table("## States")
assert len(body) == len(A)
for cells_list, s in zip(body, A):
    cells = dict(zip(head, cells_list))
    fit = usable(s, "fit_fn") or {}
    for header, value, fmt in (("⟨ξn⟩", s["mean_overlap"], "{:.3e}"), ("z", s["z"], "{:.3f}"),
                               ("Δz", s["delta_z"], "{:.3f}"), ("δn", fit.get("delta"), "{:.3f}"),
                               ("bn", fit.get("b"), "{:.3f}"), ("wn", fit.get("w"), "{:.3f}"),
                               ("νn", fit.get("nu"), "{:.3f}")):
        want = "–" if value is None else fmt.format(value)
        assert cells[header] == want, (header, cells[header], want)
head, body = table("### Fit quality")
assert len(body) == len(A)
for cells_list, s in zip(body, A):
    cells = dict(zip(head, cells_list))
    fit = usable(s, "fit_fn") or {}
    exp = usable(s, "fit_fn_exp") or {}
    for header, value, fmt in (("norm error", fit.get("norm_error"), "{:.2e}"),
                               ("ΔAIC exp", exp.get("delta_aic"), "{:.3g}")):
        want = "–" if value is None else fmt.format(value)
        assert cells[header] == want, (header, cells[header], want)
print(f"report.md tables {mode}: ok")
