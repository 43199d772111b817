#!/usr/bin/env bash
# Large-N scaling and memory of the force loop + integration (issue 3): the jammed N = 14,200
# packing of bench/compare_lammps.sh and its 9 x 9 periodic tiling (N = 1,150,200), same
# contact law and dt (data/scenes/throughput.toml), at 1 and 2 threads.
# usage: bench/scaling.sh [packed14200.data=/tmp/jamkit-vs-lammps/packed14200.data]
# Prints a markdown table: ns per particle-step (wall and CPU), pairs per particle, the
# simulation's own bytes per particle (array capacities) and the process's peak RSS per particle.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
data=${1:-/tmp/jamkit-vs-lammps/packed14200.data}
[[ -f $data ]] || { echo "no $data: run bench/compare_lammps.sh throughput first (it writes it)" >&2; exit 2; }
jk=$here/build/apps/jamkit
echo "# $(date -u +%FT%TZ) $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| N | threads | ns/particle-step (wall) | (CPU) | pairs/particle | engine bytes/particle | peak RSS bytes/particle |"
echo "|---|---|---|---|---|---|---|"
for tile in 1 9; do
  steps=$(( tile == 1 ? 3000 : 150 ))
  for t in 1 2; do
    (cd "$here" && "$jk" bench throughput --lammps-data "$data" --steps $steps --warmup 20 --threads $t --tile $tile) |
      /usr/bin/python3 -c "import json,sys; d=json.load(sys.stdin); print(f\"| {d['n_particles']:,} | {d['threads']} | {d['ns_per_particle_step']:.1f} | {d['ns_per_particle_step_cpu']:.1f} | {d['pairs_per_particle']:.2f} | {d['engine_bytes_per_particle']:.0f} | {d['max_rss_bytes_per_particle']:.0f} |\")"
  done
done
