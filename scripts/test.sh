#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine: install what is missing, build, run every
# test except [slow]. usage: scripts/test.sh [--sanitize]   (ASan+UBSan build in build-asan/)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh "$@"
dir=build; [[ "${1:-}" == "--sanitize" ]] && dir=build-asan
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$dir" -j "$(nproc)" --output-on-failure
