#!/usr/bin/env bash
# jamkit against LAMMPS, side by side in one run (same machine, same moment).
# usage: bench/compare_lammps.sh [throughput|protocol|all] [workdir=/tmp/jamkit-vs-lammps]
# Needs: lmp (apt-get install lammps), a Release build in build/. Prints one line per
# measurement and the ratios; copy them into docs/benchmarks.md with the machine's load.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
what=${1:-all}; W=${2:-/tmp/jamkit-vs-lammps}
L=/work/shared/bench/lammps; [[ -d $L ]] || L=$here/../shared/bench/lammps
jk=$here/build/apps/jamkit
mkdir -p "$W"; cd "$W"
MPI="mpirun --allow-run-as-root --bind-to core"
echo "# $(date -u +%FT%TZ) $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

if [[ $what == throughput || $what == all ]]; then
  N=14200; STEPS=${STEPS:-3000}
  [[ -f init$N.data ]] || python3 "$L/gen_init.py" $N 0.45 1 init$N.data
  if [[ ! -f packed$N.data ]]; then
    $MPI -np 2 lmp -in "$L/in.throughput" -var stage prep -var data init$N.data \
      -var out packed$N.data -var phit 0.815 -log prep.log -screen none
  fi
  for np in 1 2; do
    $MPI -np $np lmp -in "$L/in.throughput" -var stage time -var data packed$N.data \
      -var pair hooke -var nsteps $STEPS -log lmp_np$np.log -screen none
    lt=$(grep "^Loop time" lmp_np$np.log | sed -n 2p | awk '{print $4}')
    lns=$(awk -v t=$lt -v s=$STEPS -v n=$N 'BEGIN{printf "%.1f", t/(s*n)*1e9}')
    js=$(cd "$here" && "$jk" bench throughput --lammps-data "$W/packed$N.data" --steps $STEPS --threads $np)
    jns=$(echo "$js" | /usr/bin/python3 -c "import json,sys; print(round(json.load(sys.stdin)['ns_per_particle_step'],1))")
    echo "throughput N=$N hooke: LAMMPS $np rank(s) $lns ns/particle-step | jamkit $np thread(s) $jns | ratio $(awk -v a=$lns -v b=$jns 'BEGIN{printf "%.2f", a/b}')x"
    echo "  jamkit: $js"
  done
fi

if [[ $what == protocol || $what == all ]]; then
  N=1000; TOL=${TOL:-1e-8}
  t0=$(date +%s.%N)
  bash "$L/run-compress.sh" $N $TOL "$W/lmp_compress" 1 > /dev/null
  t1=$(date +%s.%N)
  sed "s/^target_mean_overlap = .*/target_mean_overlap = 1.5e-2/; s/^tol = .*/tol = $TOL/" \
    "$here/data/scenes/default.toml" > jk_compress.toml
  t2=$(date +%s.%N)
  "$jk" -q generate jk_compress.toml -o jk_compress.h5 --force --threads 1
  t3=$(date +%s.%N)
  lw=$(echo "$t1 - $t0" | bc); jw=$(echo "$t3 - $t2" | bc)
  echo "protocol N=$N tol=$TOL to <xi_n> = 1.5e-2: LAMMPS $(cat lmp_compress/summary.txt)"
  echo "protocol N=$N tol=$TOL: LAMMPS ${lw}s | jamkit ${jw}s | ratio $(awk -v a=$lw -v b=$jw 'BEGIN{printf "%.1f", a/b}')x"
  (cd "$here" && "$jk" info "$W/jk_compress.h5" | tail -n +3 | awk '{print "  jamkit state " $0}' | tail -4)
fi
