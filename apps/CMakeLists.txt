add_executable(jamkit
  main.cpp
  cmd_info.cpp
  cmd_stubs.cpp
  cmd_rigidity.cpp
  cmd_indeterminacy.cpp
)
target_link_libraries(jamkit PRIVATE jamkit::core jamkit::engine jamkit::network jamkit::solvers
  CLI11::CLI11 fmt::fmt jamkit_warnings)
install(TARGETS jamkit RUNTIME DESTINATION bin)
