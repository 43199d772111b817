cmake_minimum_required(VERSION 3.20)
# C is enabled because FindHDF5 needs it.
project(jamkit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(JAMKIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(JAMKIT_BUILD_TESTS "Build the Catch2 test suite" ON)
option(JAMKIT_TESTS_WITHOUT_CLI "Register only the tests that do not run the jamkit command ([cli] excluded) and build no test binary after it (the sanitized CI subset: scripts/test.sh)" OFF)
option(JAMKIT_FUZZ "Build the libFuzzer harnesses (clang only; scripts/fuzz.sh)" OFF)
option(JAMKIT_NATIVE "Tune for the build machine (-march=native): the suite builds and runs on one machine" ON)
option(JAMKIT_PYTHON_MODULE "Build the Python module `jamkit` (pybind11, for /usr/bin/python3; docs/python.md)" ON)
# Not in the sanitized or fuzzing builds (an instrumented extension needs an instrumented
# interpreter).
set(JAMKIT_BUILD_PYTHON OFF)
if(JAMKIT_PYTHON_MODULE AND NOT JAMKIT_FUZZ AND NOT JAMKIT_SANITIZE)
  set(JAMKIT_BUILD_PYTHON ON)
endif()

include(cmake/Dependencies.cmake)
include(cmake/Warnings.cmake)

# Provenance compiled into every file jamkit writes.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE JAMKIT_GIT_HASH
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT JAMKIT_GIT_HASH)
  set(JAMKIT_GIT_HASH "unknown")
endif()
execute_process(COMMAND git status --porcelain --untracked-files=no
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE _jk_dirty ERROR_QUIET)
if(_jk_dirty)
  string(APPEND JAMKIT_GIT_HASH "-dirty")
endif()

add_subdirectory(core)
add_subdirectory(solvers)
add_subdirectory(engine)
add_subdirectory(network)
add_subdirectory(apps)
add_subdirectory(bench)
if(JAMKIT_BUILD_PYTHON)
  # FindPython pointed at Debian's interpreter (JAMKIT_PYTHON), whose numpy the module is used with.
  set(PYBIND11_FINDPYTHON ON)
  set(Python_EXECUTABLE ${JAMKIT_PYTHON})
  find_package(pybind11 2.10 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    message(WARNING "pybind11 not found: the Python module is not built (scripts/install-deps.sh installs pybind11-dev)")
    set(JAMKIT_BUILD_PYTHON OFF)
  endif()
endif()
if(JAMKIT_BUILD_PYTHON)
  # The libraries are linked into the Python extension, a shared object: position-independent
  # code (the executables stay as they are). -fno-semantic-interposition lets GCC inline and
  # call the libraries' own functions directly, as without -fPIC (nothing interposes them).
  foreach(lib jamkit_core jamkit_solvers jamkit_engine jamkit_network jamkit_cli_support)
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
  endforeach()
  add_subdirectory(python)
endif()

if(JAMKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

message(STATUS "jamkit ${PROJECT_VERSION} (${JAMKIT_GIT_HASH}), build type ${CMAKE_BUILD_TYPE}, sanitizers ${JAMKIT_SANITIZE}")
message(STATUS "  Eigen ${Eigen3_VERSION}; HDF5 ${HDF5_VERSION}; GSL ${GSL_VERSION}; Ipopt ${IPOPT_VERSION}")
message(STATUS "  SuiteSparse: SPQR ${SPQR_LIBRARY}, CHOLMOD ${CHOLMOD_LIBRARY}")
message(STATUS "  OpenMP ${OpenMP_CXX_FOUND}; Catch2 ${Catch2_VERSION}; python ${JAMKIT_PYTHON}; Python module ${JAMKIT_BUILD_PYTHON}")
