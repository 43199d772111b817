#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: install what is missing, build, run every
# test except [slow] in the normal build (build/) — this is what CI runs (.ci/run). --sanitize
# runs it in the AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/), --all both.
#   usage: scripts/test.sh [--normal | --sanitize | --all]
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  "" | --normal) suites=(normal) ;;
  --sanitize) suites=(sanitize) ;;
  --all) suites=(normal sanitize) ;;
  *) echo "usage: scripts/test.sh [--normal | --sanitize | --all]" >&2; exit 2 ;;
esac
scripts/install-deps.sh
for s in "${suites[@]}"; do
  start=$SECONDS
  if [[ $s == normal ]]; then
    scripts/build.sh
    dir=build
  else
    scripts/build.sh --sanitize
    dir=build-asan
  fi
  # Sanitizers: no leak report (third-party caches), the first UB report fails the test.
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$dir" -j "$(nproc)" --output-on-failure
  echo "test.sh: $s suite passed ($((SECONDS - start)) s build and tests)"
done
