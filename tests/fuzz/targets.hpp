// Fuzz entry points: one per input reader (docs/fuzzing.md). Each takes arbitrary bytes, runs the
// reader on them and returns normally when the reader accepted them or refused them with
// core::InputError (the documented outcome for bad input). Anything else — another exception,
// a crash, a sanitizer report, a hang — is a finding.
//
// Built twice: into the libFuzzer harnesses (clang, -DJAMKIT_FUZZ=ON, fuzz_main.cpp) and into
// the replay driver of the normal test suite (replay.cpp), which feeds them every file of
// tests/fuzz/corpus/<target>/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace jamkit::fuzz {

using Target = void (*)(const std::uint8_t* data, std::size_t size);

void scene(const std::uint8_t* data, std::size_t size);        // core::parse_scene (TOML)
void run_file(const std::uint8_t* data, std::size_t size);     // core::RunReader, every state
void lammps_dump(const std::uint8_t* data, std::size_t size);  // atoms + kDumpSeparator + contacts
void lammps_data(const std::uint8_t* data, std::size_t size);  // core::read_lammps_data

// The LAMMPS dump target reads two files from one input: the atom dump, this line, the local
// dump of the contacts (without it, the whole input is both files).
inline constexpr const char* kDumpSeparator = "\n#### contacts ####\n";

Target find_target(const std::string& name);  // nullptr for an unknown name

}  // namespace jamkit::fuzz
