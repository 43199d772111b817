# Warnings for jamkit's own targets (never for third-party headers, which are SYSTEM).
add_library(jamkit_warnings INTERFACE)
target_compile_options(jamkit_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
if(JAMKIT_NATIVE)
  target_compile_options(jamkit_warnings INTERFACE -march=native)
endif()
if(JAMKIT_SANITIZE)
  target_compile_options(jamkit_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(jamkit_warnings INTERFACE -fsanitize=address,undefined)
endif()
