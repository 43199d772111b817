add_executable(jamkit
  main.cpp
  cmd_bench.cpp
  cmd_generate.cpp
  cmd_info.cpp
  cmd_stubs.cpp
)
target_link_libraries(jamkit PRIVATE jamkit::core jamkit::engine jamkit::network jamkit::solvers
  CLI11::CLI11 fmt::fmt OpenMP::OpenMP_CXX jamkit_warnings)
install(TARGETS jamkit RUNTIME DESTINATION bin)
