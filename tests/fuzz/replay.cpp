// Replays fuzz inputs through the entry points of targets.hpp, without libFuzzer (built with the
// normal compiler; the test suite runs it on every corpus file, crash inputs included).
//
//   jamkit_fuzz_replay TARGET FILE_OR_DIR...
//
// Exit 0 when every input was accepted or refused with core::InputError; a crash, a sanitizer
// report or any other exception ends the process non-zero, naming the input first.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "targets.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s TARGET FILE_OR_DIR...\n", argv[0]);
    return 2;
  }
  const jamkit::fuzz::Target target = jamkit::fuzz::find_target(argv[1]);
  if (target == nullptr) {
    std::fprintf(stderr, "unknown target %s (scene, run_file, lammps_dump, lammps_data)\n", argv[1]);
    return 2;
  }
  std::vector<fs::path> inputs;
  for (int k = 2; k < argc; ++k) {
    const fs::path p(argv[k]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().filename() != "README.md") inputs.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      inputs.push_back(p);
    } else {
      std::fprintf(stderr, "%s: no such file or directory\n", argv[k]);
      return 2;
    }
  }
  std::sort(inputs.begin(), inputs.end());
  if (inputs.empty()) {
    std::fprintf(stderr, "no inputs\n");
    return 2;
  }
  for (const auto& p : inputs) {
    std::ifstream in(p, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "%s\n", p.c_str());  // the input that crashes is the last one printed
    target(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("%s: %zu inputs replayed, none crashed\n", argv[1], inputs.size());
  return 0;
}
