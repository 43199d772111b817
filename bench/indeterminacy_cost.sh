#!/usr/bin/env bash
# What one contact's admissible range costs, every LP solver and factorization in one run.
#
#   bench/indeterminacy_cost.sh RUN.h5 STATE [CONTACTS] [OUTDIR]
#
# On the paper's state (docs/benchmarks.md, "Admissible range of one contact at N = 14,200"):
#   jamkit generate data/scenes/paper-linear.toml -o paper.h5 --threads 2
#   bench/indeterminacy_cost.sh paper.h5 26 8
# Each row runs `jamkit indeterminacy RUN.h5 --state STATE --contacts K --seed 1 ...` under
# /usr/bin/time and reads seconds, iterations and the ranges from its --json report. Prints a
# markdown table; the raw reports stay in OUTDIR (default: a temporary directory).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jamkit="${JAMKIT:-$here/build/apps/jamkit}"
run="${1:?usage: indeterminacy_cost.sh RUN.h5 STATE [CONTACTS] [OUTDIR]}"
state="${2:?usage: indeterminacy_cost.sh RUN.h5 STATE [CONTACTS] [OUTDIR]}"
contacts="${3:-8}"
out="${4:-$(mktemp -d)}"
mkdir -p "$out"
py=/usr/bin/python3

# name | extra flags | contacts
rows=(
  "supernodal-2t-1e-6|--threads 2 --tol 1e-6|$contacts"
  "cholmod-2t-1e-6|--threads 2 --tol 1e-6 --factor cholmod|$contacts"
  "supernodal-1t-1e-6|--threads 1 --tol 1e-6|$(( (contacts + 1) / 2 ))"
  "supernodal-2t-1e-5|--threads 2 --tol 1e-5|$contacts"
  "supernodal-2t-1e-7|--threads 2 --tol 1e-7|$contacts"
  "ipopt-1e-7|--solver ipopt|2"
)
echo "| run | flags | contacts | s per contact (wall) | iterations per contact | user + sys CPU s | failed | mean relative width |"
echo "|---|---|---|---|---|---|---|---|"
for row in "${rows[@]}"; do
  IFS='|' read -r name flags k <<<"$row"
  # shellcheck disable=SC2086
  /usr/bin/time -f "%U %S" -o "$out/$name.time" "$jamkit" indeterminacy "$run" --state "$state" --contacts "$k" \
    --seed 1 $flags --json "$out/$name.json" >"$out/$name.txt" 2>&1 || true  # failed ranges exit 3
  "$py" - "$out/$name.json" "$out/$name.time" "$name" "$flags" "$k" <<'EOF'
import json, sys
path, tpath, name, flags, k = sys.argv[1:]
try:
    d = json.load(open(path))
except (OSError, ValueError):
    print(f"| {name} | `{flags}` | {k} | (no report) | | | | |"); sys.exit()
user, sys_ = open(tpath).read().split()[-2:]
its = d["total_iterations"] / max(d["n_sampled"], 1)
print(f"| {name} | `{flags}` | {d['n_sampled']} | {d['mean_range_s']:.2f} | {its:.1f} | {user} + {sys_} | {d['n_failed']} | {d['mean_relative_width']:.6f} |")
EOF
done
echo
echo "reports: $out"
