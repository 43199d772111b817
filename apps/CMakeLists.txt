include(GNUInstallDirs)

# What the subcommands share (the input packing options; turning reports into JSON, CSV and
# histogram groups), as a library
# so that tests link the same code the command runs.
add_library(jamkit_cli_support
  analysis_output.cpp
  command_json.cpp
  fit_json.cpp
  output_path.cpp
  packing_input.cpp
  progress.cpp
  vtk.cpp
  study_ensemble.cpp
)
add_library(jamkit::cli_support ALIAS jamkit_cli_support)
target_include_directories(jamkit_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jamkit_cli_support PUBLIC jamkit::core jamkit::network
  nlohmann_json::nlohmann_json fmt::fmt CLI11::CLI11 PRIVATE jamkit_warnings)

add_executable(jamkit
  main.cpp
  cmd_analyze.cpp
  cmd_bench.cpp
  cmd_generate.cpp
  cmd_info.cpp
  cmd_report.cpp
  cmd_rigidity.cpp
  cmd_indeterminacy.cpp
  resume_check.cpp
  cmd_study.cpp
  cmd_export.cpp
  cmd_import.cpp
)
target_link_libraries(jamkit PRIVATE jamkit::cli_support jamkit::core jamkit::engine
  jamkit::network jamkit::solvers CLI11::CLI11 fmt::fmt OpenMP::OpenMP_CXX jamkit_warnings)
install(TARGETS jamkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The report's plotting script: installed to <prefix>/share/jamkit; the binary looks there first
# (relative to its own directory, so a relocated install works), then in this source tree.
install(PROGRAMS report/jamkit_report.py report/jamkit_study_report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/jamkit)
file(RELATIVE_PATH JAMKIT_REPORT_SCRIPT_REL ${CMAKE_INSTALL_FULL_BINDIR}
  ${CMAKE_INSTALL_FULL_DATADIR}/jamkit/jamkit_report.py)
target_compile_definitions(jamkit PRIVATE
  JAMKIT_PYTHON="${JAMKIT_PYTHON}"
  JAMKIT_REPORT_SCRIPT_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}/report/jamkit_report.py"
  JAMKIT_REPORT_SCRIPT_INSTALLED_REL="${JAMKIT_REPORT_SCRIPT_REL}")
