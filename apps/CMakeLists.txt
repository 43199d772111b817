add_executable(jamkit
  main.cpp
  analysis_output.cpp
  cmd_analyze.cpp
  cmd_info.cpp
  cmd_stubs.cpp
)
target_link_libraries(jamkit PRIVATE jamkit::core jamkit::engine jamkit::network jamkit::solvers
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json jamkit_warnings)
install(TARGETS jamkit RUNTIME DESTINATION bin)
