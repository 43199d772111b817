# Benchmarks: one target per file (not run by ctest).
add_executable(bench_rigidity bench_rigidity.cpp)
target_link_libraries(bench_rigidity PRIVATE jamkit::network jamkit_warnings)
target_include_directories(bench_rigidity PRIVATE ${CMAKE_SOURCE_DIR}/tests)
