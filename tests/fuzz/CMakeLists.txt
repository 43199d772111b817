# Fuzzing (docs/fuzzing.md). The entry points (targets.cpp) are built in every build: the replay
# driver runs the committed corpora as part of the test suite. With -DJAMKIT_FUZZ=ON and clang
# (scripts/fuzz.sh configures build-fuzz/ so) the libFuzzer harnesses fuzz_<target> are built too.
add_library(jamkit_fuzz_targets STATIC targets.cpp)
target_link_libraries(jamkit_fuzz_targets PUBLIC jamkit::core PRIVATE jamkit_warnings)
target_include_directories(jamkit_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(JAMKIT_FUZZ_TARGETS scene run_file lammps_dump lammps_data)

add_executable(jamkit_fuzz_replay replay.cpp)
target_link_libraries(jamkit_fuzz_replay PRIVATE jamkit_fuzz_targets jamkit_warnings)
foreach(t IN LISTS JAMKIT_FUZZ_TARGETS)
  add_test(NAME fuzz_replay_${t}
    COMMAND jamkit_fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 600 LABELS fuzz_replay
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endforeach()

if(JAMKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "JAMKIT_FUZZ needs clang (libFuzzer): CXX=clang++-14 CC=clang-14 cmake ...")
  endif()
  foreach(t IN LISTS JAMKIT_FUZZ_TARGETS)
    add_executable(fuzz_${t} fuzz_main.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE JAMKIT_FUZZ_TARGET=${t})
    target_link_libraries(fuzz_${t} PRIVATE jamkit_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
