#!/usr/bin/python3
"""Simulate only what the scene calls for (issue 3): per-step cost of the force loop and
integration with friction 0 against 0.5 and with the dashpots on and off, on one packing.

    bench/friction_cost.py                  # N = 14,200, 2000 steps, 1 thread, 3 repeats
    bench/friction_cost.py --n 2000 --steps 500 --repeats 1   # a quick look

The packing is a relaxed *frictionless* jammed state (generated here with mu = 0 at
<xi_n> = 1e-2): it is in equilibrium with and without friction (frictionless forces balance
with ft = 0), so every variant times the same contacts. (A frictional packing would unjam
under the frictionless law and time fewer contacts.) Each variant runs `jamkit bench
throughput --run PACKING --params P` where P is data/scenes/throughput.toml (the LAMMPS
in.throughput parameters, dt = 0.04) with the variant's friction and damping; the median of
the repeats is printed, with the CPU time per particle-step next to the wall time.

Needs a built jamkit (build/apps/jamkit or $JAMKIT); /usr/bin/python3."""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import engine_study as es  # noqa: E402

VARIANTS = [  # title, law, friction, damping (gamma_n, gamma_t)
    ("linear, μ = 0.5, damped (in.throughput)", "linear", 0.5, (0.5, 0.25)),
    ("linear, μ = 0.5, undamped", "linear", 0.5, (0.0, 0.0)),
    ("linear, μ = 0, damped", "linear", 0.0, (0.5, 0.25)),
    ("linear, μ = 0, undamped", "linear", 0.0, (0.0, 0.0)),
    ("Hertz, μ = 0.5, damped", "hertz", 0.5, (0.5, 0.25)),
    ("Hertz, μ = 0, undamped", "hertz", 0.0, (0.0, 0.0)),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=14200)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", default="1", help="comma-separated thread counts")
    ap.add_argument("--workdir", default="/tmp/jamkit-friction-cost")
    ap.add_argument("--packing", default="", help="use this run file's last state instead of generating one")
    args = ap.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    print(f"# Per-step cost by physics: N = {args.n}, {args.steps} timed steps, median of {args.repeats}")
    print(f"# machine: {es.machine_line()}")
    print(f"# command: {' '.join(sys.argv)}")

    packing = args.packing
    if not packing:
        o = {("system", "n_particles"): args.n, ("contact", "friction"): 0.0, ("protocol", "tol"): 1e-6,
             ("protocol", "first_mean_overlap"): 1e-2, ("protocol", "target_mean_overlap"): 1e-2,
             ("protocol", "states_per_decade"): 1}
        r = es.generate(es.scene_with(os.path.join(es.ROOT, "data", "scenes", "default.toml"), o), args.workdir,
                        f"frictionless{args.n}", threads=2)
        packing = r["path"]
        print(f"# packing: frictionless jammed state, {r['states']} state(s), {r['md_steps']} MD steps, "
              f"{r['wall_s']:.1f} s ({packing})", flush=True)

    params = os.path.join(es.ROOT, "data", "scenes", "throughput.toml")
    rows, base = [], {}
    for threads in (int(t) for t in args.threads.split(",")):
        for title, law, mu, (gn, gt) in VARIANTS:
            text = es.scene_with(params, {("contact", "law"): law, ("contact", "friction"): mu,
                                          ("contact", "damping_normal"): gn, ("contact", "damping_tangential"): gt})
            pfile = os.path.join(args.workdir, f"params-{law}-{mu}-{gn}.toml")
            with open(pfile, "w") as f:
                f.write(text)
            res = []
            for _ in range(args.repeats):
                p = subprocess.run([es.jamkit_binary(), "bench", "throughput", "--run", packing, "--params", pfile,
                                    "--steps", str(args.steps), "--threads", str(threads)],
                                   capture_output=True, text=True, cwd=es.ROOT)
                if p.returncode != 0:
                    sys.exit(f"jamkit bench throughput failed ({p.returncode}):\n{p.stdout}{p.stderr}")
                res.append(json.loads(p.stdout))
            nan = float("nan")
            wall = float(np.median([x["ns_per_particle_step"] for x in res]))
            cpu = float(np.median([x.get("ns_per_particle_step_cpu", nan) for x in res]))
            if not base.get(threads):
                base[threads] = cpu
            rows.append([title, threads, f"{wall:.1f}", f"{cpu:.1f}", f"{res[0]['contacts_per_particle']:.3f}",
                         es.fmt(res[0].get("pairs_per_particle"), ".2f"), res[0].get("rebuilds", "—"),
                         f"{cpu / base[threads]:.2f}"])
            print(f"#   {title}, {threads} thread(s): {wall:.1f} ns wall, {cpu:.1f} ns CPU", flush=True)
    print()
    print(es.table(["contact law", "threads", "ns/particle-step (wall)", "ns/particle-step (CPU)",
                    "contacts/particle", "neighbour pairs/particle", "rebuilds", "CPU vs first row"], rows))


if __name__ == "__main__":
    main()
