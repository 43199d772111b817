# Benchmarks: built with the project, never run by CTest (figures in docs/benchmarks.md).
add_executable(bench_analyze bench_analyze.cpp)
target_link_libraries(bench_analyze PRIVATE jamkit::network jamkit_warnings)
