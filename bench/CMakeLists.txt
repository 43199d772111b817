# Benchmarks: not part of the test suite; run by hand, results in docs/benchmarks.md.
add_executable(bench_fits bench_fits.cpp)
target_link_libraries(bench_fits PRIVATE jamkit::network fmt::fmt jamkit_warnings)
# The synthetic samplers are shared with the fit tests.
target_include_directories(bench_fits PRIVATE ${CMAKE_SOURCE_DIR}/tests)

add_executable(bench_analyze bench_analyze.cpp)
target_link_libraries(bench_analyze PRIVATE jamkit::network jamkit_warnings)

add_executable(bench_rigidity bench_rigidity.cpp)
target_link_libraries(bench_rigidity PRIVATE jamkit::network jamkit_warnings)
target_include_directories(bench_rigidity PRIVATE ${CMAKE_SOURCE_DIR}/tests)

add_executable(bench_pebble bench_pebble.cpp)
target_link_libraries(bench_pebble PRIVATE jamkit::network jamkit_warnings)

add_executable(bench_pebble_disks bench_pebble_disks.cpp)
target_link_libraries(bench_pebble_disks PRIVATE jamkit::network jamkit_warnings)
