#!/usr/bin/env bash
# Fuzzes every input reader with libFuzzer (docs/fuzzing.md): builds build-fuzz/ with clang-14,
# ASan and UBSan (-DJAMKIT_FUZZ=ON), then runs each harness for SECONDS (default 60), one after
# the other, starting from the committed seed corpus tests/fuzz/corpus/<target>/ (read only; new
# inputs go to build-fuzz/corpus/<target>/). Exit 1 if a harness found a crash: its input is in
# build-fuzz/artifacts/<target>/ — fix the bug, then add the input to tests/fuzz/corpus/<target>/
# so that the test suite replays it.
#   usage: scripts/fuzz.sh [SECONDS] [TARGET...]     (targets: scene run_file lammps_dump lammps_data)
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
shift || true
targets=("$@")
[[ ${#targets[@]} -eq 0 ]] && targets=(scene run_file lammps_dump lammps_data)
scripts/install-deps.sh --with-fuzz
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJAMKIT_FUZZ=ON "${launcher[@]}" > build-fuzz.configure.log 2>&1 \
  || { cat build-fuzz.configure.log; exit 1; }
cmake --build build-fuzz -j "$(nproc)" --target "${targets[@]/#/fuzz_}"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
found=0
for t in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/artifacts/$t"
  echo "fuzz.sh: $t for ${secs} s"
  # -timeout: an input taking longer than 10 s is a hang (a finding); -rss_limit_mb: so is 2 GB.
  build-fuzz/tests/fuzz/fuzz_"$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t/" \
    "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" 2>&1 | tee "build-fuzz/$t.log" | grep -E "^#[0-9]+.*(DONE|pulse)|ERROR|stat::" || true
  if compgen -G "build-fuzz/artifacts/$t/*" > /dev/null; then
    echo "fuzz.sh: $t: findings in build-fuzz/artifacts/$t/:"; ls "build-fuzz/artifacts/$t/"
    found=1
  fi
done
exit "$found"
