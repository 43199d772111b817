#include "packing_input.hpp"
#include "analysis_output.hpp"

#include <cmath>
#include <map>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"

namespace jamkit::apps {

void PackingInputArgs::validate(const std::vector<std::pair<const char*, bool>>& run_only) const {
  const bool dumps = lammps();
  if (dumps && !run.empty())
    throw core::InputError("", 0, "run", run, "give either a run file or --lammps-atoms/--lammps-contacts, not both");
  if (!dumps && run.empty())
    throw core::InputError("", 0, "input", "", "give a run file (RUN.h5) or --lammps-atoms A --lammps-contacts C");
  if (dumps && (lammps_atoms.empty() || lammps_contacts.empty()))
    throw core::InputError("", 0, lammps_atoms.empty() ? "--lammps-atoms" : "--lammps-contacts", "",
                           "both LAMMPS dumps are needed (atoms and contacts)");
  if (dumps) {
    for (const auto& [flag, given] : run_only)
      if (given) throw core::InputError("", 0, flag, "", "applies to run files only");
    if (state >= 0) throw core::InputError("", 0, "--state", "", "applies to run files only");
  }
  if (mu_option != nullptr && mu_option->count() > 0 && !(std::isfinite(mu) && mu >= 0.0))
    throw core::InputError("", 0, "--mu", core::format_value(mu), "must be finite and >= 0");
}

namespace {
std::string shown(const std::string& s) { return s.size() <= 40 ? s : s.substr(0, 30) + "…"; }
}  // namespace

CLI::Validator integer_in(long long lo, unsigned long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        const std::string why = fmt::format("{}: must be an integer in [{}, {}]", shown(s), lo, hi);
        std::size_t k = 0;
        const bool neg = !s.empty() && s[0] == '-';
        if (!s.empty() && (s[0] == '-' || s[0] == '+')) k = 1;
        if (k == s.size()) return why;
        for (std::size_t q = k; q < s.size(); ++q)
          if (s[q] < '0' || s[q] > '9') return why;
        const std::string digits = s.substr(k);
        if (digits.size() > 19) return why;  // beyond any 64-bit integer
        const unsigned long long v = std::stoull(digits);
        if (neg ? (lo >= 0 || v > static_cast<unsigned long long>(-(lo + 1)) + 1) : v > hi) return why;
        if (!neg && lo > 0 && v < static_cast<unsigned long long>(lo)) return why;
        return {};
      },
      fmt::format("INT in [{}, {}]", lo, hi));
}

// The whole string as a finite double (no trailing characters, no nan/inf), else nullopt.
static std::optional<double> parse_finite(const std::string& s) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used == 0 || used != s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        const std::optional<double> v = parse_finite(s);
        if (!v || *v < lo || *v > hi)
          return fmt::format("{}: must be a finite number in [{}, {}]", shown(s), lo, hi);
        return {};
      },
      fmt::format("FLOAT in [{}, {}]", lo, hi));
}

CLI::Validator finite_positive() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::optional<double> v = parse_finite(s);
        if (!v || !(*v > 0.0))
          return fmt::format("{}: must be a finite number > 0", shown(s));
        return {};
      },
      "FLOAT > 0");
}

void add_packing_input_options(CLI::App& cmd, PackingInputArgs& a) {
  cmd.add_option("run", a.run, "jamkit run file (HDF5)");
  cmd.add_option("--state", a.state, "State of the run (default: the last one)")->check(integer_in(0, kMaxIndex));
  cmd.add_option("--lammps-atoms", a.lammps_atoms, "LAMMPS atom dump (dump custom: id x y radius ...)");
  cmd.add_option("--lammps-contacts", a.lammps_contacts, "LAMMPS local dump of the contacts");
  cmd.add_option("--contact-columns", a.contact_columns,
                 "Roles of the local dump's columns, comma separated (id1 id2 dist fn fnx fny ftx fty ftmag skip)")
      ->capture_default_str();
  a.mu_option = cmd.add_option("--mu", a.mu,
                               "Friction coefficient (sets or overrides the run's; required for LAMMPS dumps; "
                               "0 = frictionless)");
}

LammpsInput read_lammps_input(const PackingInputArgs& a) {
  LammpsInput in;
  in.columns = core::LammpsContactColumns::parse(a.contact_columns, "--contact-columns");
  in.imp = core::read_lammps_dumps(a.lammps_atoms, a.lammps_contacts, in.columns);
  if (std::isnan(a.mu))
    throw core::InputError(a.lammps_contacts, 0, "friction", "",
                           "LAMMPS dumps do not record mu: give --mu (0 for frictionless)");
  in.imp.packing.friction = a.mu;
  return in;
}

PackingInput read_packing_input(const PackingInputArgs& a) {
  PackingInput out;
  if (a.lammps()) {
    LammpsInput in = read_lammps_input(a);
    out.packing = std::move(in.imp.packing);
    out.source = a.lammps_contacts;
    out.title = fmt::format("{} (LAMMPS, timestep {})", a.lammps_contacts, in.imp.timestep);
    out.lammps_atoms = a.lammps_atoms;
    out.lammps_timestep = in.imp.timestep;
  } else {
    core::RunReader reader(a.run);
    const std::size_t n = reader.n_states();
    if (n == 0) throw core::InputError(a.run, 0, "states", "0", "the run holds no state");
    const std::size_t k = a.state >= 0 ? static_cast<std::size_t>(a.state) : n - 1;
    if (k >= n)
      throw core::InputError(a.run, 0, "--state", std::to_string(k), fmt::format("must be < {} (states stored)", n));
    out.packing = reader.read_state(k).packing;
    out.scene_text = reader.scene_text();
    out.source = a.run;
    out.state = static_cast<std::int64_t>(k);
    out.title = fmt::format("{} state {}", a.run, k);
  }
  return out;
}

nlohmann::json input_json(const PackingInput& p) {
  nlohmann::json j = {{"source", p.source}, {"state", p.state >= 0 ? nlohmann::json(p.state) : nlohmann::json(nullptr)}};
  if (!p.lammps_atoms.empty()) {
    j["lammps_atoms"] = p.lammps_atoms;
    j["lammps_timestep"] = p.lammps_timestep;
  }
  return j;
}

// Declared in analysis_output.hpp; here with the other shared options, where CLI11 is included.
void add_fit_weights_option(CLI::App& cmd, network::BinVariance& variance) {
  const std::map<std::string, network::BinVariance> names = {{"mighell", network::BinVariance::mighell},
                                                             {"observed", network::BinVariance::observed}};
  cmd.add_option("--fit-weights", variance,
                 "Weights of the P(f) fits: mighell (var n+1, the default) or observed (var n, the paper's "
                 "reciprocal variance); docs/fits.md")
      ->transform(CLI::CheckedTransformer(names, CLI::ignore_case))
      ->default_str("mighell");
}

}  // namespace jamkit::apps
