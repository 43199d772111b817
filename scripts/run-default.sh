#!/usr/bin/env bash
# The main job on the bundled default scene, end to end: install, build, generate, analyse, report.
# Results go to results/default/ (run.h5, analysis.json, analysis.csv, analysis.h5, report/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
out=results/default
mkdir -p "$out"
jk=build/apps/jamkit
step() {  # runs one stage; a stage that is not built yet ends the job with a clear message
  set +e; "$@"; rc=$?; set -e
  if [[ $rc -ne 0 ]]; then
    echo "run-default: stopped at '$*' (exit code $rc); the stages after it need it." >&2
    exit $rc
  fi
}
step "$jk" generate data/scenes/default.toml -o "$out/run.h5" --force   # replaces an earlier result
step "$jk" analyze "$out/run.h5" --all --rigidity --json "$out/analysis.json" --csv "$out/analysis.csv" \
  --hist "$out/analysis.h5"
step "$jk" report "$out/run.h5" -o "$out/report" --analysis "$out/analysis.json" --csv "$out/analysis.csv" \
  --hist "$out/analysis.h5" --vtk
echo "run-default: results in $out/ (report: $out/report/report.md)"
