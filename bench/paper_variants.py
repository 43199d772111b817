#!/usr/bin/python3
"""The two findings of the paper jamkit does not reproduce as stated -- Pearson(fn, eta) of weak
contacts "scattered around zero" and sigma of f~t "falling by about 25%" -- computed again from
the run files with h5py and numpy alone (independent of jamkit's analysis code), under the
definitions a reader of the paper could have meant (docs/paper-reproduction.md, Differences).

    bench/paper_variants.py results/paper/linear/seed-*.h5 [--json OUT.json]

Per state and run file, with the force sample = contacts with fn > 0 and f~n = fn/<fn>:
  pearson_weak          Pearson(fn, eta) over weak contacts (f~n <= 1): jamkit's definition
                        (docs/analysis.md), recomputed here as a check
  pearson_weak_nonmob   the same without the fully mobilized contacts (eta > 0.99)
  spearman_weak         rank correlation of the same sample
  pearson_weak_null     Pearson(fn, |ft_perm|/(mu fn)) with |ft| shuffled among the weak
                        contacts (seeded): the correlation that eta = |ft|/(mu fn) carries by
                        its 1/fn alone, with ft independent of fn
  pearson_weak_ft       Pearson(fn, |ft|) over weak contacts
  pearson_strong        Pearson(fn, eta) over strong contacts (f~n > 1)
  pearson_strong_null   the shuffled null of the strong contacts
  ft_sigma              sigma of f~t = |ft|/<|ft|> (jamkit's definition)
  ft_sigma_signed       sigma of ft/<|ft|> with the sign of ft (a signed, symmetric sample)
  ft_sigma_nonmob       sigma of f~t without the fully mobilized contacts
  ft_sigma_by_fn        sigma of |ft| / <fn>: the tangential spread in units of the mean
                        normal force (not the paper's normalisation; shows what falls by 25%)
  fn_sigma              sigma of f~n (for the ratio sigma_t/sigma_n)
Prints one table per run and, per run, the relative change first -> last state of every sigma.
"""
import argparse
import json
import sys

import h5py
import numpy as np

MOBILIZED = 0.99
NULL_DRAWS = 20  # shuffles averaged per state for the nulls


def pearson(a, b):
    if len(a) < 2 or np.std(a) == 0 or np.std(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def ranks(a):
    # average ranks of ties, as scipy.stats.rankdata(method="average")
    order = np.argsort(a, kind="mergesort")
    r = np.empty(len(a))
    r[order] = np.arange(1, len(a) + 1)
    vals, inv, counts = np.unique(a, return_inverse=True, return_counts=True)
    sums = np.bincount(inv, weights=r)
    return (sums / counts)[inv]


def state_row(g, mu, rng):
    fn = np.asarray(g["contacts/fn"], dtype=float)
    ft = np.asarray(g["contacts/ft"], dtype=float)
    keep = fn > 0
    fn, ft = fn[keep], ft[keep]
    aft = np.abs(ft)
    f = fn / fn.mean()
    eta = aft / (mu * fn)
    weak, strong = f <= 1, f > 1
    nonmob = eta <= MOBILIZED
    t = aft / aft.mean()
    row = {
        "mean_overlap": float(g.attrs["mean_overlap"]),
        "n_weak": int(weak.sum()),
        "pearson_weak": pearson(fn[weak], eta[weak]),
        "pearson_weak_nonmob": pearson(fn[weak & nonmob], eta[weak & nonmob]),
        "spearman_weak": pearson(ranks(fn[weak]), ranks(eta[weak])),
        "pearson_weak_ft": pearson(fn[weak], aft[weak]),
        "pearson_strong": pearson(fn[strong], eta[strong]),
        "ft_sigma": float(np.std(t)),
        "ft_sigma_signed": float(np.std(ft / aft.mean())),
        "ft_sigma_nonmob": float(np.std(aft[nonmob] / aft[nonmob].mean())),
        "fn_sigma": float(np.std(f)),
    }
    row["ft_sigma_by_fn"] = float(np.std(aft) / fn.mean())
    for name, sel in (("weak", weak), ("strong", strong)):
        row[f"pearson_{name}_null"] = float(np.mean(
            [pearson(fn[sel], np.minimum(1.0, rng.permutation(aft[sel]) / (mu * fn[sel])))
             for _ in range(NULL_DRAWS)]))
    return row


def scene_mu(f):
    text = f.attrs["scene"]
    if isinstance(text, bytes):
        text = text.decode()
    for line in text.splitlines():
        s = line.split("#")[0].strip().replace(" ", "")
        if s.startswith("friction="):
            return float(s.split("=")[1])
    raise SystemExit(f"{f.filename}: no contact.friction in the scene text")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--json", help="write every row here")
    ap.add_argument("--seed", type=int, default=12345, help="seed of the shuffled nulls")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    out = {}
    cols = ["mean_overlap", "pearson_weak", "pearson_weak_nonmob", "spearman_weak",
            "pearson_weak_null", "pearson_weak_ft", "pearson_strong", "pearson_strong_null",
            "ft_sigma", "ft_sigma_signed", "ft_sigma_nonmob", "ft_sigma_by_fn", "fn_sigma"]
    for path in a.runs:
        with h5py.File(path, "r") as f:
            mu = float(f["states/0"].attrs.get("friction", scene_mu(f)))
            keys = sorted(f["states"].keys(), key=int)
            rows = [state_row(f["states"][k], mu, rng) for k in keys]
        out[path] = rows
        print(f"# {path} (mu = {mu})")
        print("| " + " | ".join(cols) + " |")
        print("|" + "---:|" * len(cols))
        for r in rows:
            print("| " + " | ".join(f"{r[c]:.3e}" if c == "mean_overlap" else f"{r[c]:+.3f}"
                                    if c.startswith(("pearson", "spearman")) else f"{r[c]:.4f}"
                                    for c in cols) + " |")
        for c in ("ft_sigma", "ft_sigma_signed", "ft_sigma_nonmob", "ft_sigma_by_fn", "fn_sigma"):
            first, last = rows[0][c], rows[-1][c]
            print(f"#   {c}: {first:.4f} -> {last:.4f} ({100 * (last - first) / first:+.1f}%)")
        for c in ("pearson_weak", "pearson_weak_nonmob", "spearman_weak", "pearson_weak_null",
                  "pearson_strong", "pearson_strong_null"):
            v = np.array([r[c] for r in rows])
            print(f"#   {c}: {np.nanmin(v):+.3f} .. {np.nanmax(v):+.3f}, mean {np.nanmean(v):+.3f}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
