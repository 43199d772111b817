# The Python module `jamkit` (docs/python.md), built for Debian's /usr/bin/python3 (JAMKIT_PYTHON,
# whose numpy, h5py and matplotlib the tests and the worked example use): build/python/jamkit*.so.
# pybind11 is found by the top-level CMakeLists.txt (the module is skipped without it).

# NO_EXTRAS: no link-time optimization. The work is done in the libraries, built as for the
# command; the glue (argument conversion, JSON to dicts) is compiled at -O1 to keep the build
# of this one large translation unit short (its cost: docs/benchmarks.md, "Python module").
pybind11_add_module(jamkit_python MODULE NO_EXTRAS
  module.cpp
)
set_source_files_properties(module.cpp PROPERTIES COMPILE_OPTIONS -O1)
set_target_properties(jamkit_python PROPERTIES OUTPUT_NAME jamkit
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(jamkit_python PRIVATE jamkit::cli_support jamkit::core jamkit::engine
  jamkit::network jamkit::solvers OpenMP::OpenMP_CXX jamkit_warnings)
