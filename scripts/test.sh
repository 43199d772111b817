#!/usr/bin/env bash
# The test suite on a fresh Debian 12 machine: install what is missing, build, run. This is what
# CI runs (.ci/run). Suites:
#   normal        every test except [slow] in the normal build (build/)
#   sanitize-ci   an AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/) of the
#                 fuzz replay driver (the core library: every reader of user input), the solvers
#                 test binary and the engine's hard-case binary: the replay of every fuzzing
#                 corpus and past finding, every solvers test (unit, property, known-answer), and
#                 the engine's [hard-case] tests (blow-ups, NaN positions, the parameter grid).
#                 Only these: a sanitized build of the whole jamkit command does not fit CI's
#                 time (docs/fuzzing.md)
#   sanitize      the whole suite in the sanitized build
#   usage: scripts/test.sh [--normal | --sanitize-ci | --sanitize | --all]
#     (no option: normal, then sanitize-ci — CI; --all: normal, then sanitize)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  "") suites=(normal sanitize-ci) ;;
  --normal) suites=(normal) ;;
  --sanitize-ci) suites=(sanitize-ci) ;;
  --sanitize) suites=(sanitize) ;;
  --all) suites=(normal sanitize) ;;
  *) echo "usage: scripts/test.sh [--normal | --sanitize-ci | --sanitize | --all]" >&2; exit 2 ;;
esac
# The test binaries of sanitize-ci (their CTest label is the binary's name) and the fuzz replays;
# JAMKIT_TESTS_WITHOUT_CLI registers only their tests that need no jamkit command (tests/CMakeLists.txt).
ci_binaries=(jamkit_solvers_tests jamkit_engine_safety_tests)
scripts/install-deps.sh
for s in "${suites[@]}"; do
  start=$SECONDS
  labels=()
  case $s in
    normal)
      scripts/build.sh
      dir=build ;;
    sanitize)
      scripts/build.sh --sanitize
      dir=build-asan ;;
    sanitize-ci)
      dir=build-asan
      cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DJAMKIT_SANITIZE=ON -DJAMKIT_TESTS_WITHOUT_CLI=ON > "$dir.configure.log" 2>&1 \
        || { cat "$dir.configure.log"; exit 1; }
      cmake --build "$dir" -j "$(nproc)" --target "${ci_binaries[@]}" jamkit_fuzz_replay
      labels=(-L "^($(IFS='|'; echo "${ci_binaries[*]}")|fuzz_replay)\$") ;;
  esac
  built=$((SECONDS - start))
  # Sanitizers: no leak report (third-party caches), the first UB report fails the test.
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$dir" -j "$(nproc)" --output-on-failure "${labels[@]}"
  echo "test.sh: $s suite passed ($built s build, $((SECONDS - start - built)) s tests)"
done
