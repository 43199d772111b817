# jamkit::network — no sources yet; see ARCHITECTURE.md for what it will hold.
add_library(jamkit_network INTERFACE)
add_library(jamkit::network ALIAS jamkit_network)
target_include_directories(jamkit_network INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_network INTERFACE jamkit::core jamkit::solvers)
