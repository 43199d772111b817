// The input packing of `jamkit analyze`, `rigidity` and `indeterminacy`: a state of a jamkit
// run file, or a LAMMPS snapshot (atom dump + local dump of the contacts, docs/lammps.md),
// with an optional friction override. One set of options, one validation, one reader, so the
// three commands accept the same inputs with the same messages.
//
//   auto in = std::make_shared<apps::PackingInputArgs>();
//   apps::add_packing_input_options(*cmd, *in);          // run, --state, --lammps-*, --mu
//   ...
//   in->validate();                                     // InputError (exit 2) on bad combinations
//   const apps::PackingInput p = apps::read_packing_input(*in);
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

// CLI11 is declared only: its header costs ~10 CPU s per unit, and only the command units
// (apps/commands.hpp) and the option definitions need it.
namespace CLI {
class App;
class Option;
class Validator;
}  // namespace CLI

#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/packing.hpp"

namespace jamkit::apps {

struct PackingInputArgs {
  std::string run;                       // run file (positional); empty with LAMMPS input
  long state = -1;                       // state of the run; -1 = the last one
  std::string lammps_atoms, lammps_contacts;  // both or neither
  std::string contact_columns = core::LammpsContactColumns{}.to_string();  // layout of the local dump
  double mu = core::kNaN;                // NaN = the run's own; required for LAMMPS dumps
  CLI::Option* mu_option = nullptr;      // to tell `--mu nan` from no --mu

  bool lammps() const { return !lammps_atoms.empty() || !lammps_contacts.empty(); }

  // Throws InputError for: a run file and dumps together, neither, one dump only, --state (or
  // any of `run_only`, pairs of flag name and "given") with dumps, a --mu that is not finite
  // and >= 0. The LAMMPS --mu requirement is checked after reading (read_lammps_input), so
  // that a bad dump is reported first.
  void validate(const std::vector<std::pair<const char*, bool>>& run_only = {}) const;
};

// Checks of numeric flags that CLI11's own (CLI::Range, CLI::NonNegativeNumber) let through or
// word badly: `nan` passes a Range, `--seed -1` wraps to 2^64-1, an integer beyond the type
// overflows, a range's bound prints as a 309-digit number. Each refuses with a short reason
// (exit 2, "--flag: VALUE: must be ...").
//   integer_in(lo, hi)   a decimal integer literal in [lo, hi] (no fraction, no exponent)
//   finite_in(lo, hi)    a finite number in [lo, hi]; finite_positive(): finite and > 0
CLI::Validator integer_in(long long lo, unsigned long long hi);
CLI::Validator finite_in(double lo, double hi);
CLI::Validator finite_positive();
inline constexpr long long kMaxIndex = 2147483647;  // particle, contact and state indices are int32

// Registers `run`, --state, --lammps-atoms, --lammps-contacts, --contact-columns and --mu on
// `cmd`, writing into `a` (which must outlive the parse).
void add_packing_input_options(CLI::App& cmd, PackingInputArgs& a);

// The LAMMPS snapshot with packing.friction = a.mu. Throws InputError for a bad dump or
// column list, and when --mu is missing (LAMMPS dumps do not record mu).
struct LammpsInput {
  core::LammpsImport imp;
  core::LammpsContactColumns columns;
};
LammpsInput read_lammps_input(const PackingInputArgs& a);

// One packing, from either source (both readers run core::validate_packing).
struct PackingInput {
  core::Packing packing;
  std::string source;         // the run file, or the contacts dump
  std::int64_t state = -1;    // -1 for LAMMPS input
  std::string title;          // "run.h5 state 3" or "contacts.dump (LAMMPS, timestep 12200)"
  std::string lammps_atoms;   // LAMMPS input only
  std::int64_t lammps_timestep = -1;
  std::string scene_text;     // the run's stored scene ("" for LAMMPS input or none stored)
};
PackingInput read_packing_input(const PackingInputArgs& a);

}  // namespace jamkit::apps

namespace jamkit::apps {

// The JSON keys naming the input: source, state (null for LAMMPS) and, for LAMMPS input,
// lammps_atoms and lammps_timestep.
nlohmann::json input_json(const PackingInput& p);

}  // namespace jamkit::apps
