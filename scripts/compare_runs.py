#!/usr/bin/python3
"""Compare stored states of jamkit runs at matching <xi_n>: z (rattlers removed iteratively,
fewer than 2 force-bearing contacts), R_f (fraction of weak / strong contacts with eta > 0.99),
and the population moments of fn/<fn>.  usage: compare_runs.py RUN.h5 [RUN.h5 ...]"""
import sys
import h5py
import numpy as np


def state_stats(s, mu):
    i, j, fn, ft = (np.asarray(s["contacts"][k]) for k in ("i", "j", "fn", "ft"))
    keep = fn > 0
    i, j, fn, ft = i[keep], j[keep], fn[keep], ft[keep]
    n = len(s["x"])
    alive = np.ones(n, bool)
    while True:
        use = alive[i] & alive[j]
        deg = np.bincount(i[use], minlength=n) + np.bincount(j[use], minlength=n)
        drop = alive & (deg < 2)
        if not drop.any():
            break
        alive &= ~drop
    use = alive[i] & alive[j]
    z = 2 * use.sum() / max(alive.sum(), 1)
    f = fn / fn.mean()
    eta = np.abs(ft) / (mu * fn)
    weak = f <= 1
    rf_w = np.mean(eta[weak] > 0.99)
    rf_s = np.mean(eta[~weak] > 0.99)
    sd = f.std()
    g1 = np.mean((f - 1) ** 3) / sd ** 3
    g2 = np.mean((f - 1) ** 4) / sd ** 4 - 3
    return z, rf_w, rf_s, sd, g1, g2


for path in sys.argv[1:]:
    with h5py.File(path) as h:
        mu = float(h["states"]["0"].attrs.get("friction", 0.5))
        print(path)
        print(f"{'<xi_n>':>10} {'phi':>9} {'<fn>':>10} {'z':>6} {'Rf_weak':>8} {'Rf_strong':>9} {'sigma':>6} {'gamma1':>6} {'gamma2':>6} {'steps':>7}")
        for k in sorted(h["states"], key=int):
            s = h["states"][k]
            z, rw, rs, sd, g1, g2 = state_stats(s, mu)
            print(f"{s.attrs['mean_overlap']:10.3e} {s.attrs['packing_fraction']:9.6f} {s.attrs['mean_fn']:10.3e} "
                  f"{z:6.3f} {rw:8.4f} {rs:9.4f} {sd:6.3f} {g1:6.3f} {g2:6.3f} {int(s.attrs['steps']):7d}")
