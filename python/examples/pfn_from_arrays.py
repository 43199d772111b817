"""The worked example of docs/python.md: a LAMMPS snapshot read with numpy alone (a user's own
arrays), turned into a jamkit.Packing in jamkit's sign conventions, analysed, and P(f~n) plotted
with its fit.

usage: PYTHONPATH=build/python /usr/bin/python3 python/examples/pfn_from_arrays.py \
           data/lammps/atoms.dump data/lammps/contacts.dump pfn.png
"""
import sys

import matplotlib
matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import jamkit

atoms_path, contacts_path, out = sys.argv[1:4]

# The atom dump: box on lines 6-7, then "id type x y radius ..." (docs/lammps.md).
with open(atoms_path) as f:
    lines = f.readlines()
lx = np.ptp([float(v) for v in lines[5].split()[:2]])
ly = np.ptp([float(v) for v in lines[6].split()[:2]])
atoms = np.loadtxt(atoms_path, skiprows=9)
atoms = atoms[np.argsort(atoms[:, 0])]
x, y, radius = atoms[:, 2] % lx, atoms[:, 3] % ly, atoms[:, 4]
index = {int(a): k for k, a in enumerate(atoms[:, 0])}

# The local dump: id1 id2 dist Fn Fn_x Fn_y Ft_x Ft_y |Ft|, force vectors acting on id1.
c = np.loadtxt(contacts_path, skiprows=9, ndmin=2)
i = np.array([index[int(a)] for a in c[:, 0]])
j = np.array([index[int(a)] for a in c[:, 1]])
dx = x[j] - x[i]
dy = y[j] - y[i]
dx -= lx * np.round(dx / lx)  # minimum image
dy -= ly * np.round(dy / ly)
dist = np.hypot(dx, dy)
nx, ny = dx / dist, dy / dist          # n from i to j
tx, ty = -ny, nx                       # t = z x n
fx, fy = c[:, 4] + c[:, 6], c[:, 5] + c[:, 7]   # the contact's force on i
# jamkit: the force on i is -fn n + ft t (docs/run-file.md).
fn = -(fx * nx + fy * ny)
ft = fx * tx + fy * ty
overlap = radius[i] + radius[j] - dist

packing = jamkit.Packing(lx=lx, ly=ly, x=x, y=y, radius=radius, i=i, j=j, fn=fn, ft=ft, overlap=overlap)
a = jamkit.analyze(packing, mu=0.5)
print(f"N = {a['n_particles']}, rattlers {a['n_rattlers']}, Nc = {a['n_contacts']}, "
      f"z = {a['z']:.3f}, z_iso = {a['z_iso']:.3f}")
fit = a["fit_fn"]
print(f"P(fn) fit: nu = {fit['nu']:.3f}, b = {fit['b']:.3f}, w = {fit['w']:.3f}, delta = {fit['delta']:.3f}, "
      f"chi2_red = {fit['chi2_red']:.2f}, preferred {fit['preferred']}")

# The histogram of f~n = fn / <fn> over the contacts bearing force, with Poisson errors.
f = fn[fn > 0] / fn[fn > 0].mean()
counts, edges = np.histogram(f, bins=fit["bins"], range=(0.0, f.max()))
width = np.diff(edges)
density = counts / (len(f) * width)
error = np.sqrt(counts) / (len(f) * width)
centers = 0.5 * (edges[1:] + edges[:-1])
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.errorbar(centers[counts > 0], density[counts > 0], yerr=error[counts > 0], fmt="o", ms=3, label="LAMMPS packing")
grid = np.linspace(1e-3, f.max(), 300)
for key, style in (("fit_fn", "-"), ("fit_fn_exp", "--"), ("fit_fn_gauss", ":")):
    if a[key]["converged"]:
        ax.plot(grid, jamkit.fn_density(a[key], grid), style,
                label=f"{key}: delta = {a[key]['delta']:.2f}")
ax.set_yscale("log")
ax.set_xlabel(r"$\tilde f_n = f_n / \langle f_n \rangle$")
ax.set_ylabel(r"$P(\tilde f_n)$")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out, dpi=120)
print("wrote", out)
