#!/usr/bin/env bash
# Configures and builds jamkit. usage: scripts/build.sh [--sanitize]   (build dir: build/ or build-asan/)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=build; extra=()
if [[ "${1:-}" == "--sanitize" ]]; then
  dir=build-asan; extra=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DJAMKIT_SANITIZE=ON -DJAMKIT_TESTS_WITHOUT_CLI=OFF)
fi
cmake -S . -B "$dir" "${extra[@]}" > "$dir.configure.log" 2>&1 || { cat "$dir.configure.log"; exit 1; }
grep -E "^-- (jamkit|  )" "$dir.configure.log" || true
cmake --build "$dir" -j "$(nproc)"
