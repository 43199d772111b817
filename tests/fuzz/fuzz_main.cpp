// libFuzzer harness of one target of targets.hpp, chosen by -DJAMKIT_FUZZ_TARGET=<name>
// (tests/fuzz/CMakeLists.txt builds fuzz_scene, fuzz_run_file, fuzz_lammps_dump, fuzz_lammps_data).
#include <cstddef>
#include <cstdint>

#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  jamkit::fuzz::JAMKIT_FUZZ_TARGET(data, size);
  return 0;
}
