#!/bin/bash
# One timed run of docs/scale.md, "Measured here": jamkit's engine or the exported scene on
# LAMMPS, under /usr/bin/time -v and a wall-clock budget, with the machine's load sampled.
#
#   bench/scale_run.sh jamkit SCENE.toml OUT_PREFIX BUDGET_S [THREADS]
#   bench/scale_run.sh lammps EXPORT_DIR OUT_PREFIX BUDGET_S [RANKS]
#
# jamkit: `jamkit -v generate SCENE -o OUT.h5 --threads T`, stopped by SIGINT at the budget
# (it then reports what it reached). lammps: `mpirun --allow-run-as-root -np K lmp -in
# in.jamkit -screen none` in EXPORT_DIR, stopped by SIGTERM at the budget.
# Writes OUT.log (the run's output), OUT.time (/usr/bin/time -v: CPU time of the process and
# its children, i.e. all ranks summed), OUT.samples (every 2 s: time, 1-min load average, summed
# resident memory [kB] and summed CPU ticks of the engine's processes; for LAMMPS the ranks).
# JAMKIT (default build/apps/jamkit) names the binary.
set -u
what=$1 arg=$2 out=$3 budget=$4 par=${5:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
jamkit=${JAMKIT:-$here/build/apps/jamkit}
out=$(realpath -m "$out")
case $what in
  jamkit) cmd=(timeout -s INT "$budget" "$jamkit" -v generate "$arg" -o "$out.h5" --threads "$par"); pat=jamkit; dir=. ;;
  lammps) cmd=(timeout -s TERM "$budget" mpirun --allow-run-as-root -np "$par" lmp -in in.jamkit -screen none); pat=lmp; dir=$arg ;;
  *) echo "usage: $0 jamkit|lammps ..." >&2; exit 2 ;;
esac
descendants() {  # the processes below $1
  local c
  for c in $(pgrep -P "$1"); do echo "$c"; descendants "$c"; done
}
sample() {
  while sleep 2; do
    local rss=0 ticks=0 pid
    for pid in $(descendants "$1"); do
      [ "$(cat /proc/$pid/comm 2>/dev/null)" = "$pat" ] || continue
      [ -r /proc/$pid/status ] || continue
      rss=$((rss + $(awk '/^VmRSS/{print $2}' /proc/$pid/status 2>/dev/null || echo 0)))
      ticks=$((ticks + $(awk '{print $14 + $15}' /proc/$pid/stat 2>/dev/null || echo 0)))
    done
    echo "$(date +%s) $(cut -d' ' -f1 /proc/loadavg) $rss $ticks"
  done
}
echo "# $(date -u +%FT%TZ) $what $arg budget ${budget}s x$par; lscpu: $(lscpu | grep -m1 'Model name' | sed 's/ \+/ /g'); uptime: $(uptime)" > "$out.samples"
cd "$dir" || exit 2
/usr/bin/time -v -o "$out.time" "${cmd[@]}" > "$out.log" 2>&1 &
tpid=$!
sample $tpid >> "$out.samples" &
spid=$!
wait $tpid
rc=$?
kill $spid 2>/dev/null
echo "# end $(date -u +%FT%TZ) rc $rc; uptime: $(uptime)" >> "$out.samples"
exit $rc
