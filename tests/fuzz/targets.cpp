#include "targets.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"

namespace jamkit::fuzz {

namespace {

// The readers take paths: the input goes into a file of this process's own.
std::string scratch(const char* name, const std::uint8_t* data, std::size_t size) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("jamkit_fuzz_" + std::to_string(::getpid()) + "_" + name))
                               .string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();  // the machine, not the input
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

template <class F>
void expect_input_error(F&& f) {
  try {
    f();
  } catch (const core::InputError&) {
    // refused with a message naming file, field and value: the documented outcome
  }
}

}  // namespace

void scene(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  expect_input_error([&] { (void)core::parse_scene(text, "fuzz.toml"); });
}

void run_file(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch("run.h5", data, size);
  expect_input_error([&] {
    core::RunReader r(path);
    (void)r.scene_text();
    (void)r.provenance();
    for (std::size_t k = 0; k < r.n_states() && k < 16; ++k) (void)r.read_state(k);
  });
  std::remove(path.c_str());
}

void lammps_dump(const std::uint8_t* data, std::size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const auto cut = all.find(kDumpSeparator);
  const std::string_view atoms = cut == std::string_view::npos ? all : all.substr(0, cut);
  const std::string_view contacts =
      cut == std::string_view::npos ? all : all.substr(cut + std::string_view(kDumpSeparator).size());
  const std::string a = scratch("atoms.dump", reinterpret_cast<const std::uint8_t*>(atoms.data()), atoms.size());
  const std::string c =
      scratch("contacts.dump", reinterpret_cast<const std::uint8_t*>(contacts.data()), contacts.size());
  expect_input_error([&] { (void)core::read_lammps_dumps(a, c, {}); });
  std::remove(a.c_str());
  std::remove(c.c_str());
}

void lammps_data(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch("packing.data", data, size);
  expect_input_error([&] { (void)core::read_lammps_data(path); });
  std::remove(path.c_str());
}

Target find_target(const std::string& name) {
  if (name == "scene") return &scene;
  if (name == "run_file") return &run_file;
  if (name == "lammps_dump") return &lammps_dump;
  if (name == "lammps_data") return &lammps_data;
  return nullptr;
}

}  // namespace jamkit::fuzz
