// Inputs are validated for meaning, not just shape (issue: lying inputs): run files, LAMMPS dumps
// and data files whose contents contradict themselves, flags out of their domain, long values.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/lammps_dump.hpp"
#include "jamkit/core/run_store.hpp"

using namespace jamkit;
using namespace jamkit::core;

namespace {

const std::string kSource = JAMKIT_SOURCE_DIR;
const std::string kAtoms = kSource + "/data/lammps/atoms.dump";
const std::string kContacts = kSource + "/data/lammps/contacts.dump";

// A run file made by tests/python/write_minimal_run.py with one flaw ("" = none).
std::string minimal_run(const test::TempDir& dir, const std::string& flaw) {
  const std::string path = dir.file((flaw.empty() ? "ok" : flaw) + ".h5");
  const auto w = test::run_command(std::string(JAMKIT_PYTHON) + " " + kSource +
                                   "/tests/python/write_minimal_run.py " + path + " " + flaw);
  INFO(w.output);
  REQUIRE(w.exit_code == 0);
  return path;
}

std::string read_all_states(const std::string& path) {
  try {
    RunReader r(path);
    for (std::size_t k = 0; k < r.n_states(); ++k) (void)r.read_state(k);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Replaces the first occurrence of `from` in `text` (which must contain it).
std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto p = text.find(from);
  REQUIRE(p != std::string::npos);
  return text.replace(p, from.size(), to);
}

std::string lammps_error(const std::string& atoms, const std::string& contacts,
                         const LammpsContactColumns& cols = {}) {
  try {
    (void)read_lammps_dumps(atoms, contacts, cols);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("run files whose data contradict themselves are refused, naming file and field", "[unit]") {
  test::TempDir dir;
  REQUIRE(read_all_states(minimal_run(dir, "")).empty());
  const std::pair<const char*, std::vector<const char*>> cases[] = {
      {"dup_contact", {"contacts[2] = (0, 1)", "listed twice (also contacts[0])"}},
      {"float_index", {"/states/0/contacts/i = floating point", "expected an integer dataset"}},
      {"far_contact", {"contacts/i[0] contacts/j[0] = 0 1", "do not touch"}},
      {"negative_overlap", {"contacts/overlap[0] = -0.02", ">= 0"}},
      {"bad_overlap", {"contacts/overlap[0] = 0.05", "disagrees with the positions"}},
      {"bad_branch", {"contacts/branch_x[1] = -9", "minimum image 1"}},
      {"x_outside", {"x[2] = 10.5", "outside the box"}},
      {"tiny_lx", {"x[0] = 8", "outside the box [0, 0.001)"}},
      {"neg_friction", {"friction = -0.5", ">= 0"}},
      {"short_x", {"y = 3 entries", "x has 2"}},
  };
  for (const auto& [flaw, expect] : cases) {
    INFO(flaw);
    const std::string path = minimal_run(dir, flaw);
    const std::string what = read_all_states(path);
    CHECK_THAT(what, Catch::Contains(path + ":"));
    for (const char* e : expect) CHECK_THAT(what, Catch::Contains(e));
  }
}

TEST_CASE("every command refuses a run file with invalid data (exit 2, one line)", "[cli]") {
  test::TempDir dir;
  for (const char* flaw : {"neg_friction", "dup_contact", "tiny_lx"}) {
    const std::string path = minimal_run(dir, flaw);
    for (const std::string cmd : {"analyze " + path, "rigidity " + path, "indeterminacy " + path + " --mu 0.5",
                                  "report " + path + " -o " + dir.file(std::string(flaw) + "_report")}) {
      INFO(cmd);
      const auto r = test::run_jamkit(cmd);
      INFO(r.output);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.output, Catch::Contains("jamkit: error: " + path + ":/states/0"));
      CHECK_THAT(r.output, !Catch::Contains("Traceback"));
    }
  }
}

TEST_CASE("report of a run with no states says so", "[cli]") {
  test::TempDir dir;
  const std::string path = dir.file("empty.h5");
  RunWriter::create(path, "# no states\n", Provenance::current(1));
  const auto r = test::run_jamkit("report " + path + " -o " + dir.file("rep"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(path + ": states = 0: the run holds no state"));
  CHECK_THAT(r.output, !Catch::Contains("analysis.h5"));
}

TEST_CASE("numeric flags out of their domain exit 2 with a short reason", "[cli]") {
  test::TempDir dir;
  const std::string run = minimal_run(dir, "");
  const std::string lammps = "--lammps-atoms " + kAtoms + " --lammps-contacts " + kContacts + " --mu 0.5";
  const std::pair<std::string, std::string> cases[] = {
      {"analyze " + run + " --state -1", "--state: -1: must be an integer in [0, 2147483647]"},
      {"rigidity " + run + " --state 1.5", "--state: 1.5: must be an integer"},
      {"analyze " + run + " --state 99999999999999999999", "must be an integer in [0, 2147483647]"},
      {"indeterminacy " + lammps + " --seed -1", "--seed: -1: must be an integer in [0, 18446744073709551615]"},
      {"indeterminacy " + lammps + " --contacts 99999999999999999999", "--contacts: 99999999999999999999: must be"},
      {"indeterminacy " + lammps + " --contacts -2", "--contacts: -2: must be an integer in [-1, 2147483647]"},
      {"indeterminacy " + lammps + " --tol nan", "--tol: nan: must be a finite number > 0"},
      {"indeterminacy " + lammps + " --tol 0", "--tol: 0: must be a finite number > 0"},
      {"analyze " + lammps + " --mobilized-threshold nan", "--mobilized-threshold: nan: must be a finite number"},
      {"analyze " + lammps + " --fit-seed -1", "--fit-seed: -1: must be an integer"},
      {"rigidity " + lammps + " --rank-tol nan", "--rank-tol: nan: must be a finite number > 0"},
      {"report " + run + " -o " + dir.file("r") + " --state -1", "--state: -1: must be an integer"},
      {"rigidity " + run + " --mu -0.5", "--mu = -0.5: must be finite and >= 0"},
      {"indeterminacy " + run + " --mu -0.5", "--mu = -0.5: must be finite and >= 0"},
  };
  for (const auto& [args, expect] : cases) {
    INFO(args);
    const auto r = test::run_jamkit(args);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(expect));
    CHECK(r.output.size() < 400);  // no 309-digit bound
  }
}

TEST_CASE("long values are cut in error messages", "[unit]") {
  const std::string big(1'000'000, 'x');
  const InputError e("scene.toml", 3, "contact.law", big, "unknown contact law");
  const std::string what = e.what();
  CHECK(what.size() < 200);
  CHECK_THAT(what, Catch::StartsWith("scene.toml:3: contact.law = xxxx"));
  CHECK_THAT(what, Catch::Contains("… (1000000 characters): unknown contact law"));
  CHECK(e.value() == big);  // the accessor keeps the whole value
  // A UTF-8 character is never split.
  std::string greek;
  for (int k = 0; k < 100; ++k) greek += "ξ";
  const std::string w2 = InputError("f", 0, "k", greek, "r").what();
  CHECK_THAT(w2, Catch::Contains("ξ… (200 characters)"));
  // Short values are shown whole.
  CHECK(std::string(InputError("f", 1, "k", "1e-3", "r").what()) == "f:1: k = 1e-3: r");
}

TEST_CASE("a 1 MB TOML value is not echoed whole", "[cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("big.toml");
  test::write_text(scene, "[contact]\nlaw = \"" + std::string(1'000'000, 'h') + "\"\n");
  const auto r = test::run_jamkit("generate " + scene + " -o " + dir.file("r.h5"));
  INFO(r.output.substr(0, 500));
  CHECK(r.exit_code == 2);
  CHECK(r.output.size() < 500);
  CHECK_THAT(r.output, Catch::Contains("contact.law"));
  CHECK_THAT(r.output, Catch::Contains("characters)"));
}

TEST_CASE("LAMMPS dumps whose header lies are refused naming file, line, field and value", "[unit]") {
  test::TempDir dir;
  const std::string atoms = test::read_text(kAtoms), contacts = test::read_text(kContacts);
  REQUIRE(lammps_error(kAtoms, kContacts).empty());
  const auto write = [&](const char* name, const std::string& text) {
    test::write_text(dir.file(name), text);
    return dir.file(name);
  };
  SECTION("a count smaller than the rows") {
    const auto c = write("c.dump", replace(contacts, "ENTRIES\n346\n", "ENTRIES\n300\n"));
    CHECK_THAT(lammps_error(kAtoms, c), Catch::Contains(c + ":310: row 301 of ITEM: ENTRIES"));
    CHECK_THAT(lammps_error(kAtoms, c), Catch::Contains("more rows than NUMBER OF ENTRIES = 300 (line 4)"));
    const auto a = write("a.dump", replace(atoms, "ATOMS\n200\n", "ATOMS\n199\n"));
    CHECK_THAT(lammps_error(a, kContacts), Catch::Contains("more rows than NUMBER OF ATOMS = 199"));
  }
  SECTION("a huge count is refused before allocating") {
    for (const char* n : {"1000000000000", "1e15", "100000"}) {
      INFO(n);
      const auto a = write("a.dump", replace(atoms, "ATOMS\n200\n", std::string("ATOMS\n") + n + "\n"));
      const std::string what = lammps_error(a, kContacts);
      CHECK_THAT(what, Catch::Contains(a + ":4: NUMBER OF ATOMS = "));
      CHECK_THAT(what, Catch::Contains("more rows than the rest of the file"));
    }
  }
  SECTION("a listed pair that does not overlap") {
    // Atoms 1 and 62 touch; atom 100 is far from atom 1.
    const auto c = write("c.dump", replace(contacts, "\n1 62 ", "\n1 100 "));
    CHECK_THAT(lammps_error(kAtoms, c), Catch::Contains(c + ":10: id1 id2 = 1 100: the listed pair does not overlap"));
  }
  SECTION("a dist column off by 3.2") {
    const auto c = write("c.dump", replace(contacts, "1 62 2.15376188444 ", "1 62 5.35376188444 "));
    CHECK_THAT(lammps_error(kAtoms, c), Catch::Contains(c + ":10: dist (column 3) = 5.35376188444: differs from the distance"));
  }
  SECTION("swapped column roles") {
    CHECK_THAT(lammps_error(kAtoms, kContacts, LammpsContactColumns::parse("id1,id2,fn,dist,fnx,fny,ftx,fty,ftmag", "f")),
               Catch::Contains("dist (column 4) = 0.0119947118607: differs from the distance"));
    CHECK_THAT(lammps_error(kAtoms, kContacts, LammpsContactColumns::parse("id2,id1,dist,fn,fnx,fny,ftx,fty,ftmag", "f")),
               Catch::Contains("fn (column 4) = 0.0119947118607: disagrees with -(fnx, fny).n"));
    CHECK_THAT(lammps_error(kAtoms, kContacts, LammpsContactColumns::parse("id1,id2,dist,fn,ftx,fty,fnx,fny,ftmag", "f")),
               Catch::Contains(":10: fn (column 4)"));
    // ftx and fty swapped: |F_t| is unchanged, but ft changes sign: torque balance is the only
    // witness, which the analysis reports (not a reader's check).
    REQUIRE(lammps_error(kAtoms, kContacts, LammpsContactColumns::parse("id1,id2,dist,fn,fnx,fny,ftx,fty,skip", "f")).empty());
    CHECK_THAT(lammps_error(kAtoms, kContacts, LammpsContactColumns::parse("id1,id2,dist,fn,fnx,fny,ftx,ftmag,fty", "f")),
               Catch::Contains("ftmag (column 8)"));
  }
  SECTION("x = 1e300") {
    const auto a = write("a.dump", replace(atoms, "\n1 1 15.9253557581 ", "\n1 1 1e300 "));
    CHECK_THAT(lammps_error(a, kContacts), Catch::Contains(a + ":10: x of atom 1 = 1e300: far outside the box"));
  }
  SECTION("a box with lo > hi") {
    const std::string box = "0.0000000000000000e+00 2.7517141043727200e+01\n";
    const std::string flipped = "2.7517141043727200e+01 0.0000000000000000e+00\n";
    const auto a = write("a.dump", replace(atoms, box, flipped));
    CHECK_THAT(lammps_error(a, kContacts), Catch::Contains(a + ":6: BOX BOUNDS xlo xhi = 2.7517141043727200e+01 "
                                                               "0.0000000000000000e+00: lo must be < hi"));
    const auto c = write("c.dump", replace(contacts, box, flipped));
    CHECK_THAT(lammps_error(kAtoms, c), Catch::Contains("lo must be < hi"));
  }
}

TEST_CASE("a LAMMPS dump with a huge count exits 2, not 1 (std::bad_alloc)", "[cli]") {
  test::TempDir dir;
  test::write_text(dir.file("c.dump"), replace(test::read_text(kContacts), "ENTRIES\n346\n", "ENTRIES\n1000000000000000\n"));
  const auto r = test::run_jamkit("analyze --lammps-atoms " + kAtoms + " --lammps-contacts " + dir.file("c.dump") + " --mu 0.5");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("NUMBER OF ENTRIES = 1000000000000000"));
}

TEST_CASE("LAMMPS data files: counts, boxes, positions and velocities are checked", "[unit]") {
  test::TempDir dir;
  const std::string good =
      "LAMMPS data file\n\n2 atoms\n1 atom types\n0 10 xlo xhi\n0 10 ylo yhi\n-0.5 0.5 zlo zhi\n\n"
      "Atoms # sphere\n\n1 1 2.0 1.0 1.0 1.0 0.0\n2 1 2.0 1.0 3.0 1.0 0.0\n\n"
      "Velocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n";
  const auto err = [&](const std::string& text, const char* name = "p.data") {
    test::write_text(dir.file(name), text);
    try {
      (void)read_lammps_data(dir.file(name));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  REQUIRE(err(good).empty());
  CHECK_THAT(err(replace(good, "\n2 atoms", "\n1000000000000 atoms")), Catch::Contains(":3: atoms = 1000000000000: the file has only"));
  CHECK_THAT(err(replace(good, "0 10 xlo", "10 0 xlo")), Catch::Contains(":5: xlo xhi = 10 0: xlo must be < xhi"));
  CHECK_THAT(err(replace(good, "1 1 2.0 1.0 1.0 1.0", "1 1 2.0 1.0 1e300 1.0")), Catch::Contains(":11: x = 1e+300: more than 1000 box lengths"));
  CHECK_THAT(err(replace(good, "1 1 2.0 1.0 1.0 1.0 0.0", "1 1 2.0 1.0 1.0 1.0 0.0 100000000000000 0 0")),
             Catch::Contains(":11: x = 1000000000000001 (with image flags)"));
  CHECK_THAT(err(replace(good, "2 0 0 0 0 0 0", "1 0 0 0 0 0 0")), Catch::Contains("Velocities: atom id = 1: duplicate"));
  CHECK_THAT(err(good + "3 0 0 0 0 0 0\n"), Catch::Contains("Velocities: atom id = 3: no atom with this id"));
  // start.from naming a scene file.
  CHECK_THAT(err("[system]\nn_particles = 10\n", "scene.toml"), Catch::Contains("scene.toml: a TOML scene, not a LAMMPS data file"));
  CHECK_THAT(err("hello\nworld\n", "x.txt"), Catch::Contains("not a LAMMPS data file: no \"N atoms\" header line"));
}

TEST_CASE("start.from naming a TOML file says so", "[cli]") {
  test::TempDir dir;
  test::write_text(dir.file("other.toml"), "[system]\nn_particles = 10\n");
  test::write_text(dir.file("s.toml"), "[system]\nn_particles = 10\n[start]\nfrom = \"" + dir.file("other.toml") + "\"\n");
  const auto r = test::run_jamkit("generate " + dir.file("s.toml") + " -o " + dir.file("r.h5"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("a TOML scene, not a LAMMPS data file"));
}
