"""Writes a small fake-but-consistent run plus its analysis, for the report tests.

usage: make_report_fixture.py OUTDIR [full|one_state|unjammed|frictionless] [--seed S]

Writes OUTDIR/run.h5 (only the required names of docs/run-file.md), OUTDIR/analysis.json (the `--all` form of
docs/analysis-output.md) and OUTDIR/analysis.h5 (histograms under /analysis/states/<k>/).

The packing is a triangular lattice of unit disks in a periodic box, shifted so that disks and
contacts cross both boundaries; every nearest-neighbour pair is a contact (z = 6, 2N triangles).
Forces are random, drawn so that the fits are known in advance:
  * fn is sampled from P(f) ~ f^nu exp(-|(f - b)/w|^delta) (rejection sampling). For the
    normalized force f~ = fn/<fn> the same law holds with b/m, w/m (m the mean of the law), so
    the "fit" written to the JSON is the generating law itself, normalized numerically.
  * |ft| is sampled from the truncated Gaussian P(f~t) ~ exp(-(f~t/w_t - b_t)^2) with w_t set by
    unit mean, then capped at mu fn (capped contacts are the fully mobilized ones, eta = 1);
    the sign is random.
  * the overlap is the lattice's, 2 - |d_ij| (a reader checks it against the positions); the
    spacing 2 - <xi_n> makes <xi_n> = <fn> (kn = 1), the forces are not those of the overlaps.
The analysis quantities (moments, R_f, Pearson, z, histograms) are computed here with numpy
from exactly the arrays written to run.h5, so the report can be checked against them; they
agree with `jamkit analyze` on these runs (null/0 conventions included).

Modes: full (4 jammed states), one_state, unjammed (two states without contacts),
frictionless (mu = 0: ft = 0, no f~t fit, no eta; the f~n fit of state 1 did not converge).
"""
import json
import math
import os
import sys

import h5py
import numpy as np

MOBILIZED = 0.99


def lattice(nx, ny, a, rng):
    """Triangular lattice nx x ny (ny even) with spacing a in a periodic box, randomly shifted."""
    lx, ly = nx * a, ny * a * math.sqrt(3) / 2
    shift = rng.uniform(0, 1, 2) * [lx, ly]
    x, y = [], []
    for r in range(ny):
        for c in range(nx):
            x.append((c + 0.5 * (r % 2)) * a)
            y.append(r * a * math.sqrt(3) / 2)
    x = (np.array(x) + shift[0]) % lx
    y = (np.array(y) + shift[1]) % ly
    pairs = set()
    n = nx * ny
    for p in range(n):
        for q in range(p + 1, n):
            dx = x[q] - x[p]
            dy = y[q] - y[p]
            dx -= lx * round(dx / lx)
            dy -= ly * round(dy / ly)
            if dx * dx + dy * dy < (1.1 * a) ** 2:
                pairs.add((p, q))
    pairs = sorted(pairs)
    return x, y, lx, ly, np.array([p for p, _ in pairs]), np.array([q for _, q in pairs])


def law_fn(f, nu, b, w, delta):
    return f**nu * np.exp(-np.abs((f - b) / w) ** delta)


def sample_fn(rng, n, nu, b, w, delta):
    grid = np.linspace(0, 8, 4001)
    pmax = law_fn(grid, nu, b, w, delta).max()
    out = []
    while len(out) < n:
        f = rng.uniform(0, 8, 4 * n)
        u = rng.uniform(0, pmax, 4 * n)
        out.extend(f[u < law_fn(f, nu, b, w, delta)])
    return np.array(out[:n])


def normalized_fit(nu, b, w, delta):
    """The law of f/m (m = mean of the law): same nu, delta; b/m, w/m; N normalizes."""
    grid = np.linspace(0, 12, 120001)
    p = law_fn(grid, nu, b, w, delta)
    m = np.trapz(grid * p, grid) / np.trapz(p, grid)
    bn, wn = b / m, w / m
    N = np.trapz(law_fn(grid, nu, bn, wn, delta), grid)
    return dict(nu=nu, b=bn, w=wn, delta=delta, N=N)


def ft_width(bt):
    """w_t from unit mean of P(f~t) = exp(-(f~t/w - b)^2)/N on f~t >= 0 (derived in the test)."""
    e = math.erf(bt)
    return (1 + e) / (bt * (1 + e) + math.exp(-bt * bt) / math.sqrt(math.pi))


def hist(values, edges):
    counts, _ = np.histogram(values, edges)
    width = np.diff(edges)
    n = len(values)
    den = counts / (n * width) if n else np.full(len(counts), np.nan)
    err = np.sqrt(counts) / (n * width) if n else np.full(len(counts), np.nan)
    return dict(edges=edges, centers=0.5 * (edges[1:] + edges[:-1]), counts=counts.astype(float),
                density=den, density_error=err, n_samples=n)


def moments(v):
    if len(v) < 2 or np.std(v) == 0:
        return None, None, None
    m, s = v.mean(), v.std()
    return float(s), float(np.mean((v - m) ** 3) / s**3), float(np.mean((v - m) ** 4) / s**4 - 3)


def pearson(a, b):
    if len(a) < 2 or np.std(a) == 0 or np.std(b) == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def main():
    out = sys.argv[1]
    mode = sys.argv[2] if len(sys.argv) > 2 and not sys.argv[2].startswith("--") else "full"
    seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 7
    rng = np.random.default_rng(seed)
    os.makedirs(out, exist_ok=True)
    mu = 0.0 if mode == "frictionless" else 0.5
    n_states = {"full": 4, "one_state": 1, "unjammed": 2, "frictionless": 3}[mode]
    overlaps = np.logspace(-4, -2, n_states) if n_states > 1 else np.array([1e-3])
    nx, ny = 12, 12
    # Generating laws per state: the tail bends and the peak moves with compression (paper Fig. 2).
    laws = [dict(nu=0.9 - 0.3 * t, b=0.2 + 0.5 * t, w=0.9 - 0.3 * t, delta=1.7)
            for t in np.linspace(0, 1, n_states)]
    bts = np.linspace(-0.6, -0.2, n_states)
    scene = (f"# report-test fixture ({mode})\n[system]\nn_particles = {nx * ny}\n"
             f"[contact]\nfriction = {mu}\n")
    states = []
    with h5py.File(os.path.join(out, "run.h5"), "w") as f, \
            h5py.File(os.path.join(out, "analysis.h5"), "w") as h:
        f.attrs["scene"] = scene
        for k in range(n_states):
            a = 2.0 - overlaps[k]
            x, y, lx, ly, ci, cj = lattice(nx, ny, a, rng)
            n = len(x)
            jammed = mode != "unjammed"
            if not jammed:
                ci, cj = ci[:0], cj[:0]
            nc = len(ci)
            fn = sample_fn(rng, nc, **laws[k]) if nc else np.zeros(0)
            fn *= overlaps[k] / fn.mean() if nc else 1.0  # kn = 1: <fn> = <xi_n>
            if mu > 0 and nc:
                bt = bts[k]
                wt = ft_width(bt)
                g = rng.standard_normal(8 * nc)
                g = g[g > -bt][:nc]
                aft = wt * (g + bt) * overlaps[k] * 0.12
                aft = np.minimum(aft, mu * fn)
                ft = aft * rng.choice([-1.0, 1.0], nc)
            else:
                ft = np.zeros(nc)
            dx, dy = x[cj] - x[ci], y[cj] - y[ci]
            dx -= lx * np.round(dx / lx)
            dy -= ly * np.round(dy / ly)
            overlap = 2.0 - np.hypot(dx, dy)
            g = f.create_group(f"states/{k}")
            g["x"], g["y"] = x, y
            g["radius"] = np.full(n, 1.0 if jammed else 0.8)  # unjammed: gaps between disks
            g["angle"] = np.zeros(n)
            c = g.create_group("contacts")
            c["i"], c["j"] = ci.astype(np.int32), cj.astype(np.int32)
            c["fn"], c["ft"], c["overlap"] = fn, ft, overlap
            g.attrs["Lx"], g.attrs["Ly"] = lx, ly
            g.attrs["mean_overlap"] = float(overlap.mean()) if nc else 0.0
            phi = float(np.sum(math.pi * np.asarray(g["radius"]) ** 2) / (lx * ly))
            g.attrs["packing_fraction"] = phi
            g.attrs["max_residual"] = 1e-9
            g.attrs["tol"] = 1e-8

            st = dict(source="run.h5", state=k, n_particles=n, n_rattlers=0 if jammed else n,
                      n_contacts=nc, mean_overlap=float(overlap.mean()) if nc else None,
                      packing_fraction=phi, friction=mu, rattler_rule="fewer than 2 contacts",
                      mobilized_threshold=MOBILIZED, triangles=2 * n if jammed else 0)
            hg = h.create_group(f"analysis/states/{k}")
            if nc == 0:
                st.update(z=None, n_mobilized=0, z_iso=None, delta_z=None, mean_fn=None,
                          mean_ft=None, fn_sigma=None, fn_skewness=None, fn_excess_kurtosis=None,
                          ft_sigma=None, ft_skewness=None, ft_excess_kurtosis=None, rf_weak=None,
                          rf_strong=None, pearson_weak=None, pearson_strong=None, n_weak=0,
                          n_strong=0, z_weak=None, z_strong=None, fit_fn=None, fit_fn_exp=None,
                          fit_fn_gauss=None, fit_ft=None)
                states.append(st)
                continue
            fnn = fn / fn.mean()
            weak = fnn <= 1
            eta = np.abs(ft) / (mu * fn) if mu > 0 else None
            mob = eta > MOBILIZED if mu > 0 else np.zeros(nc, bool)
            n_m = int(mob.sum())
            z = 2 * nc / n
            z_iso = 3 + n_m / n if mu > 0 else 4.0
            s, g1, g2 = moments(fnn)
            st.update(z=z, n_mobilized=n_m, z_iso=z_iso, delta_z=z - z_iso,
                      mean_fn=float(fn.mean()), fn_sigma=s, fn_skewness=g1, fn_excess_kurtosis=g2,
                      n_weak=int(weak.sum()), n_strong=int((~weak).sum()),
                      z_weak=2 * weak.sum() / n, z_strong=2 * (~weak).sum() / n)
            fit = normalized_fit(**laws[k])
            st["fit_fn"] = dict(fit, errors={kk: 0.02 * abs(v) for kk, v in fit.items()},
                                chi2_red=1.1, norm_error=0.001, mean_error=0.002, converged=True,
                                termination="converged")
            if mode == "frictionless" and k == 1:
                # A fit that failed: undefined parameters, not converged (the report skips it).
                st["fit_fn"].update(nu=None, converged=False, termination="max_iterations")
            for name, dl in (("fit_fn_exp", 1.0), ("fit_fn_gauss", 2.0)):
                fe = normalized_fit(laws[k]["nu"], laws[k]["b"], laws[k]["w"], dl)
                st[name] = dict(fe, errors={kk: 0.03 * abs(v) for kk, v in fe.items()},
                                chi2_red=2.5, norm_error=0.004, mean_error=0.01, converged=True,
                                termination="converged", delta_chi2=40.0, delta_aic=38.0)
            if mu > 0:
                aft = np.abs(ft)
                ftn = aft / aft.mean()
                s, g1, g2 = moments(ftn)
                st.update(mean_ft=float(aft.mean()), ft_sigma=s, ft_skewness=g1,
                          ft_excess_kurtosis=g2,
                          rf_weak=float(mob[weak].mean()) if weak.any() else None,
                          rf_strong=float(mob[~weak].mean()) if (~weak).any() else None,
                          pearson_weak=pearson(fn[weak], eta[weak]),
                          pearson_strong=pearson(fn[~weak], eta[~weak]))
                bt = float(bts[k])
                wt = ft_width(bt)
                st["fit_ft"] = dict(b=bt, w=wt, N=0.5 * wt * math.sqrt(math.pi) * (1 + math.erf(bt)),
                                    b_error=0.01, chi2_red=1.3, converged=True,
                                    termination="converged")
            else:
                st.update(n_mobilized=None, mean_ft=0.0, ft_sigma=None, ft_skewness=None,
                      ft_excess_kurtosis=None,
                          rf_weak=None, rf_strong=None, pearson_weak=None, pearson_strong=None,
                          fit_ft=None)
            hs = {"hist_fn_lin": hist(fnn, np.linspace(0, fnn.max() * 1.0001, 21)),
                  "hist_fn_log": hist(fnn, np.geomspace(fnn.min() * 0.999, fnn.max() * 1.001, 16))}
            if mu > 0:
                eta_edges = np.linspace(0, 1.0 + 1e-9, 21)
                hs["hist_ft_lin"] = hist(ftn, np.linspace(0, ftn.max() * 1.0001, 21))
                pos = ftn[ftn > 0]
                hs["hist_ft_log"] = hist(pos, np.geomspace(pos.min() * 0.999, pos.max() * 1.001, 16))
                hs["hist_eta_lin"] = hist(eta, eta_edges)
                hs["hist_eta_weak"] = hist(eta[weak], eta_edges)
                hs["hist_eta_strong"] = hist(eta[~weak], eta_edges)
            for name, d in hs.items():
                sg = hg.create_group(name)
                for key in ("edges", "centers", "counts", "density", "density_error"):
                    sg[key] = np.asarray(d[key], dtype=float)
                sg.attrs["n_samples"] = d["n_samples"]
            sc = hg.create_group("scatter")
            sc["fn_normalized"] = fnn
            if mu > 0:
                sc["eta"] = eta
            states.append(st)
    with open(os.path.join(out, "analysis.json"), "w") as fo:
        json.dump({"source": "run.h5", "states": states}, fo, indent=1)
    print(f"fixture {mode}: {n_states} states, {nx * ny} disks in {out}")


if __name__ == "__main__":
    main()
