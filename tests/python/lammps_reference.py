"""Independent analysis of a LAMMPS atom dump + contact local dump (layout of
bench/lammps/in.compress: id1 id2 dist Fn Fnx Fny Ftx Fty |Ft|), written with numpy only,
to check `jamkit analyze --lammps-*` (tests/network/test_analyze_cli.cpp). Definitions of
docs/analysis.md. Prints a JSON object with the contract's keys.

usage: lammps_reference.py ATOMS CONTACTS MU
"""
import json
import sys

import numpy as np

atoms, contacts, mu = sys.argv[1], sys.argv[2], float(sys.argv[3])

lines = open(atoms).read().split("\n")
n = int(lines[3])
xlo, xhi = map(float, lines[5].split()[:2])
ylo, yhi = map(float, lines[6].split()[:2])
lx, ly = xhi - xlo, yhi - ylo
cols = lines[8].split()[2:]
a = np.array([[float(v) for v in l.split()] for l in lines[9:9 + n]])
ids = a[:, cols.index("id")].astype(int)
order = np.argsort(ids)
index = {int(ids[k]): int(np.where(order == k)[0][0]) for k in range(n)}
x = a[order, cols.index("x")]
y = a[order, cols.index("y")]
r = a[order, cols.index("radius")]

c = np.loadtxt(contacts, skiprows=9, ndmin=2)
i = np.array([index[int(v)] for v in c[:, 0]])
j = np.array([index[int(v)] for v in c[:, 1]])
fn = c[:, 3]
ft = np.hypot(c[:, 6], c[:, 7])  # |Ft| from the vector (jamkit projects on t)
dx = x[j] - x[i]; dx -= lx * np.round(dx / lx)
dy = y[j] - y[i]; dy -= ly * np.round(dy / ly)
xi = r[i] + r[j] - np.hypot(dx, dy)

force = fn > 0
# Rattlers: remove every disk with fewer than 2 force-bearing contacts, repeat until none.
alive = np.ones(n, bool)
while True:
    act = force & alive[i] & alive[j]
    deg = np.bincount(i[act], minlength=n) + np.bincount(j[act], minlength=n)
    drop = alive & (deg < 2)
    if not drop.any():
        break
    alive &= ~drop
act = force & alive[i] & alive[j]
nprime = int(alive.sum())
nc = int(act.sum())
eta = ft / (mu * fn)
nm = int((act & (eta > 0.99)).sum())
A = np.zeros((n, n))
A[i[act], j[act]] = 1
A[j[act], i[act]] = 1
triangles = int(round(np.trace(A @ A @ A) / 6))


def moments(v):
    v = v / v.mean()
    d = v - 1
    s = np.sqrt(np.mean(d ** 2))
    return s, np.mean(d ** 3) / s ** 3, np.mean(d ** 4) / s ** 4 - 3


f, t, e = fn[force], ft[force], eta[force]
fnn = f / f.mean()
weak = fnn <= 1
out = dict(n_particles=n, n_rattlers=n - nprime, n_contacts=nc, z=2 * nc / nprime,
           n_mobilized=nm, z_iso=3 + nm / nprime, delta_z=2 * nc / nprime - 3 - nm / nprime,
           mean_overlap=float(xi[force].mean()), packing_fraction=float(np.pi * np.sum(r ** 2) / (lx * ly)),
           mean_fn=float(f.mean()), mean_ft=float(t.mean()), triangles=triangles,
           n_weak=int(weak.sum()), n_strong=int((~weak).sum()),
           z_weak=2 * int((act & (fn / f.mean() <= 1)).sum()) / nprime,
           z_strong=2 * int((act & (fn / f.mean() > 1)).sum()) / nprime,
           rf_weak=float(np.mean(e[weak] > 0.99)), rf_strong=float(np.mean(e[~weak] > 0.99)),
           pearson_weak=float(np.corrcoef(f[weak], e[weak])[0, 1]),
           pearson_strong=float(np.corrcoef(f[~weak], e[~weak])[0, 1]))
# Stress from LAMMPS's own force vectors (Fn, Ft: the force on one disk of the pair; which one
# is read off the sign of d . Fn, repulsive), sigma_ab = (1/A) sum d_a F_b with F the force on j.
fvec = np.stack([c[:, 4] + c[:, 6], c[:, 5] + c[:, 7]], axis=1)
on_j = np.sign(np.sum(dx * c[:, 4] + dy * c[:, 5]))
fvec *= on_j if on_j != 0 else 1.0
area = lx * ly
sxx, sxy = np.sum(dx * fvec[:, 0]) / area, np.sum(dx * fvec[:, 1]) / area
syx, syy = np.sum(dy * fvec[:, 0]) / area, np.sum(dy * fvec[:, 1]) / area
out["stress"] = dict(xx=float(sxx), yy=float(syy), xy=float(sxy), yx=float(syx))
# The virial, -(1/2A) sum r_ij . F_ij with r_ij = x_j - x_i and F_ij the force on i.
out["pressure"] = float(-np.sum(dx * -fvec[:, 0] + dy * -fvec[:, 1]) / (2 * area))
out["shear_stress"] = float(np.hypot((sxx - syy) / 2, (sxy + syx) / 2))
nx, ny = dx[act] / np.hypot(dx[act], dy[act]), dy[act] / np.hypot(dx[act], dy[act])
R = np.array([[np.mean(nx * nx), np.mean(nx * ny)], [np.mean(nx * ny), np.mean(ny * ny)]])
lam = np.linalg.eigvalsh(R)
out["fabric"] = dict(xx=float(R[0, 0]), yy=float(R[1, 1]), xy=float(R[0, 1]))
out["fabric_anisotropy"] = float(2 * (lam[1] - lam[0]))
for name, v in (("fn", f), ("ft", t)):
    s, g1, g2 = moments(v)
    out[name + "_sigma"], out[name + "_skewness"], out[name + "_excess_kurtosis"] = map(float, (s, g1, g2))
print(json.dumps(out))
