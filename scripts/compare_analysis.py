#!/usr/bin/python3
"""Bit-for-bit comparison of two jamkit output trees (analysis JSON/CSV, histogram and run HDF5
files, report analysis files), ignoring wall-clock fields: JSON keys named `seconds`, `*_s`,
`wall_seconds`, ..., CSV columns containing them, HDF5 attributes and datasets so named, and the
run-file format's own attributes (format_version, git_hash, jamkit_version; strings compared as text,
variable- or fixed-length).

  usage: compare_analysis.py DIR_A DIR_B        (every file present in DIR_A, by relative path)
  `source` (the input path) is ignored; keys present only in DIR_B are new keys, not differences.
  exit 0 when every number is identical, 1 otherwise (differences are listed)."""
import csv
import json
import math
import os
import sys

import h5py
import numpy as np


def timing(key):
    k = str(key).split(".")[-1]
    return k in ("seconds", "total", "graph", "stats", "histograms", "fits") and "seconds" in str(key) \
        or k.endswith("_s") or "seconds" in k or k in ("wall_time", "created", "provenance", "hostname")


# Keys that name the input file (two trees analyse two copies of one run file).
IGNORE = {"source"}
# The run-file format itself (1: variable-length strings, 2: fixed-length; docs/run-file.md)
# and the build that wrote a file.
FORMAT_KEYS = {"format_version", "git_hash", "jamkit_version"}


def text(v):
    return v.decode() if isinstance(v, (bytes, np.bytes_)) else v


def same(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def cmp_json(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            if timing(k) or k == "seconds" or k in IGNORE:
                continue
            if k not in b:
                out.append(f"{path}.{k}: missing in B")
            else:
                cmp_json(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} vs {len(b)}")
        for q, (x, y) in enumerate(zip(a, b)):
            cmp_json(x, y, f"{path}[{q}]", out)
    elif not same(a, b):
        out.append(f"{path}: {a!r} vs {b!r}")


def cmp_csv(fa, fb, out):
    ra = list(csv.reader(open(fa, newline="")))
    rb = list(csv.reader(open(fb, newline="")))
    ha, hb = ra[0], rb[0]
    for c, name in enumerate(ha):
        if "seconds" in name or name.endswith("_s") or name in IGNORE:
            continue
        if name not in hb:
            out.append(f"{fa}: column {name} missing in B")
            continue
        d = hb.index(name)
        for r in range(1, min(len(ra), len(rb))):
            if ra[r][c] != rb[r][d]:
                out.append(f"{fa}: row {r} {name}: {ra[r][c]} vs {rb[r][d]}")
    if len(ra) != len(rb):
        out.append(f"{fa}: {len(ra)} vs {len(rb)} rows")


def cmp_h5(fa, fb, out):
    with h5py.File(fa, "r") as a, h5py.File(fb, "r") as b:
        def visit(name, obj):
            if timing(name):
                return
            if name not in b:
                out.append(f"{fa}:{name}: missing in B")
                return
            other = b[name]
            for k, v in obj.attrs.items():
                if timing(k) or k in FORMAT_KEYS:
                    continue
                # Strings: variable-length (str, run-file format 1) and fixed-length (bytes,
                # format 2, docs/run-file.md) are the same text.
                v, w = text(v), text(other.attrs.get(k))
                if w is None or not np.array_equal(np.asarray(v), np.asarray(w), equal_nan=np.asarray(v).dtype.kind == "f"):
                    out.append(f"{fa}:{name}@{k}: {v!r} vs {w!r}")
            if isinstance(obj, h5py.Dataset):
                x, y = obj[()], other[()]
                kind = np.asarray(x).dtype.kind
                if not np.array_equal(x, y, equal_nan=kind == "f"):
                    out.append(f"{fa}:{name}: datasets differ")
        a.visititems(visit)


def main(da, db):
    out, n = [], 0
    for root, _, files in os.walk(da):
        for f in sorted(files):
            fa = os.path.join(root, f)
            fb = os.path.join(db, os.path.relpath(fa, da))
            if not os.path.exists(fb):
                out.append(f"{fb}: missing")
                continue
            n += 1
            if f.endswith(".json"):
                cmp_json(json.load(open(fa)), json.load(open(fb)), f, out)
            elif f.endswith(".csv"):
                cmp_csv(fa, fb, out)
            elif f.endswith(".h5"):
                cmp_h5(fa, fb, out)
    for line in out[:200]:
        print(line)
    print(f"{n} files compared, {len(out)} differences")
    return 1 if out else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
