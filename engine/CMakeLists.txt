# jamkit::engine — no sources yet; see ARCHITECTURE.md for what it will hold.
add_library(jamkit_engine INTERFACE)
add_library(jamkit::engine ALIAS jamkit_engine)
target_include_directories(jamkit_engine INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jamkit_engine INTERFACE jamkit::core)
