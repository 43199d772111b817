# jamkit::solvers — no sources yet; see ARCHITECTURE.md for what it will hold.
add_library(jamkit_solvers INTERFACE)
add_library(jamkit::solvers ALIAS jamkit_solvers)
target_include_directories(jamkit_solvers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
