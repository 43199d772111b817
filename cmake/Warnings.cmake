# Warnings for jamkit's own targets (never for third-party headers, which are SYSTEM).
add_library(jamkit_warnings INTERFACE)
target_compile_options(jamkit_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
# No contraction of a*b+c into fused multiply-adds: a vectorised loop body and its scalar
# remainder then round alike, so results do not depend on how a loop is split (engine).
# No errno from sqrt (never read): otherwise a loop calling sqrt cannot be vectorised.
target_compile_options(jamkit_warnings INTERFACE -ffp-contract=off -fno-math-errno)
if(JAMKIT_NATIVE)
  target_compile_options(jamkit_warnings INTERFACE -march=native)
endif()
if(JAMKIT_FUZZ)
  # Every jamkit target gets the coverage instrumentation; the harnesses link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(JAMKIT_SANITIZE)
  # -O1 -g1 (after the build type's -O2 -g, so these win): the instrumented build compiles in
  # about half the time (Eigen's SVD in solvers/src/qr_dense.cpp: 362 -> 173 CPU s), and line
  # tables are all a sanitizer's report needs (docs/fuzzing.md, Sanitizers in CI).
  # (GCC 12 at -O1 warns (maybe-)uninitialized inside libstdc++'s <regex> and the AVX-512
  # intrinsics Eigen uses: known false positives; the normal build keeps both warnings.)
  target_compile_options(jamkit_warnings INTERFACE -O1 -g1 -Wno-maybe-uninitialized -Wno-uninitialized -fsanitize=address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(jamkit_warnings INTERFACE -fsanitize=address,undefined)
endif()
