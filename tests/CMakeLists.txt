# One Catch2 executable per module; every test case is registered with CTest except [slow]
# (run those with: build/tests/<exe> "[slow]").
include(Catch)

# Catch2's runner comes precompiled with Debian's catch2 (Catch2::Catch2WithMain,
# libCatch2WithMain.a): compiling its implementation ourselves cost 20-35 CPU s per build.

set(JAMKIT_TEST_DEFS
  JAMKIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  JAMKIT_BINARY="$<TARGET_FILE:jamkit>"
  JAMKIT_PYTHON="${JAMKIT_PYTHON}")

# NO_CLI: the binary's tests never run the jamkit command, which it then does not wait for.
# JAMKIT_TESTS_WITHOUT_CLI (the sanitized CI subset, scripts/test.sh): no binary waits for the
# command and only tests not tagged [cli] are registered (of a binary with CI_SPEC, only those
# that spec selects), so a binary can be built and run without the command.
set(JAMKIT_TEST_SPEC "~[slow]")
if(JAMKIT_TESTS_WITHOUT_CLI)
  set(JAMKIT_TEST_SPEC "~[slow]~[cli]")
endif()
function(jamkit_add_tests name)
  cmake_parse_arguments(T "NO_CLI" "CI_SPEC" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain jamkit_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${JAMKIT_TEST_DEFS})
  if(NOT T_NO_CLI AND NOT JAMKIT_TESTS_WITHOUT_CLI)
    add_dependencies(${name} jamkit)
  endif()
  # Labelled with the binary's name: scripts/test.sh selects the sanitized CI subset so.
  set(spec "${JAMKIT_TEST_SPEC}")
  if(JAMKIT_TESTS_WITHOUT_CLI AND T_CI_SPEC)
    set(spec "${T_CI_SPEC}")
  endif()
  catch_discover_tests(${name} TEST_SPEC "${spec}" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES TIMEOUT 600 LABELS ${name})
endfunction()

add_subdirectory(fuzz)

jamkit_add_tests(jamkit_core_tests
  SOURCES core/test_packing.cpp core/test_scene.cpp core/test_run_store.cpp core/test_cli.cpp core/test_shared.cpp
    core/test_input_validation.cpp
    core/test_study.cpp
  LIBS jamkit::core jamkit::cli_support)

jamkit_add_tests(jamkit_network_tests
  SOURCES network/test_rattlers.cpp
    network/test_force_network.cpp
    network/test_analysis.cpp
    network/test_lammps.cpp
    network/test_analyze_cli.cpp
    network/test_fits.cpp
    network/test_fits_json.cpp
    network/test_rigidity.cpp
    network/test_indeterminacy.cpp
    network/test_rigidity_cli.cpp
    network/test_relaxed_state.cpp
    network/test_stress.cpp
    network/test_clusters.cpp
    network/pebble_reference.cpp
    network/generic_framework.cpp
    network/test_scaling.cpp
  LIBS jamkit::network jamkit::cli_support)

jamkit_add_tests(jamkit_solvers_tests
  SOURCES solvers/test_least_squares.cpp
    solvers/test_rank.cpp
    solvers/test_optimize.cpp
    solvers/test_min_norm.cpp
    solvers/test_linear_program.cpp
  LIBS jamkit::solvers
  NO_CLI)

jamkit_add_tests(jamkit_report_tests
  SOURCES report/test_vtk.cpp report/test_report_cli.cpp
  LIBS jamkit::core jamkit::cli_support)
target_compile_definitions(jamkit_report_tests PRIVATE JAMKIT_BUILD_DIR="${CMAKE_BINARY_DIR}")

jamkit_add_tests(jamkit_engine_tests
  SOURCES engine/test_contact_laws.cpp engine/test_properties.cpp engine/test_protocol.cpp
    engine/test_generate_cli.cpp engine/test_modes.cpp
    engine/test_file_safety_cli.cpp engine/test_law_properties.cpp
  LIBS jamkit::engine OpenMP::OpenMP_CXX)

# The engine's hard cases (blow-ups, NaN positions, the neighbour list, timestep limits, the
# (kn, damping, dt, friction) grid) in a binary of their own: the sanitized CI subset builds
# only this one of the engine's and runs its cases tagged [hard-case] (scripts/test.sh).
jamkit_add_tests(jamkit_engine_safety_tests
  SOURCES engine/test_hard_cases.cpp engine/test_engine_safety.cpp
  LIBS jamkit::engine OpenMP::OpenMP_CXX
  CI_SPEC "[hard-case]~[cli]~[slow]")

jamkit_add_tests(jamkit_apps_tests
  SOURCES apps/test_study_ensemble.cpp apps/test_study_cli.cpp
  LIBS jamkit::cli_support)

# The Python module (python/, docs/python.md): pytest under Debian's /usr/bin/python3, one CTest
# test per file, against the jamkit command of this build.
if(JAMKIT_BUILD_PYTHON)
  foreach(file test_python_module test_python_generate test_tile_packing)
    add_test(NAME python_${file}
      COMMAND ${JAMKIT_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/${file}.py)
    set_tests_properties(python_${file} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;JAMKIT_BINARY=$<TARGET_FILE:jamkit>;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()

# jamkit export/import lammps end to end (docs/lammps.md): its LAMMPS case exits 77 when lmp or
# mpirun is absent, which CTest reports as skipped.
add_executable(jamkit_lammps_tests apps/test_lammps_export_cli.cpp)
target_link_libraries(jamkit_lammps_tests PRIVATE Catch2::Catch2WithMain jamkit_warnings jamkit::engine jamkit::core
  nlohmann_json::nlohmann_json)
target_include_directories(jamkit_lammps_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(jamkit_lammps_tests PRIVATE ${JAMKIT_TEST_DEFS})
add_dependencies(jamkit_lammps_tests jamkit)
catch_discover_tests(jamkit_lammps_tests TEST_SPEC "~[slow]" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
