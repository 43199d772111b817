// LAMMPS dump import: conventions (sign of ft), the fixture in data/lammps/ in force and
// torque balance in jamkit's convention, and clear errors for broken dumps.
#include <catch2/catch.hpp>

#include <cmath>
#include <algorithm>
#include <iterator>
#include <random>
#include <sstream>
#include <string>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/lammps_dump.hpp"

using namespace jamkit;

namespace {

const std::string kFixtureAtoms = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/atoms.dump";
const std::string kFixtureContacts = std::string(JAMKIT_SOURCE_DIR) + "/data/lammps/contacts.dump";

std::string atom_dump(const std::string& rows, const std::string& columns = "id type x y radius",
                      int n = 2, long step = 100) {
  return "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(n) +
         "\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n-0.5 0.5\nITEM: ATOMS " + columns + "\n" + rows;
}

std::string contact_dump(const std::string& rows, int n = 1, long step = 100,
                         const std::string& cols = "c_pp[1] c_pp[2] c_pd[1] c_pd[2] c_pd[3] c_pd[4] c_pd[5] c_pd[6] c_pd[7]") {
  return "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ENTRIES\n" + std::to_string(n) +
         "\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n-0.5 0.5\nITEM: ENTRIES " + cols + "\n" + rows;
}

struct Files {
  test::TempDir dir;
  std::string atoms = dir.file("atoms.dump"), contacts = dir.file("contacts.dump");
  Files(const std::string& a, const std::string& c) {
    test::write_text(atoms, a);
    test::write_text(contacts, c);
  }
  core::LammpsImport read(const core::LammpsContactColumns& cols = {}) const {
    return core::read_lammps_dumps(atoms, contacts, cols);
  }
};

}  // namespace

TEST_CASE("LAMMPS import: sign of ft in jamkit's convention", "[unit][known-answer]") {
  // Atom 1 (index 0) at x = 5, atom 2 (index 1) at x = 6.9: n from 0 to 1 is +x, t = z x n = +y.
  // The pair is listed as (2, 1), so the vector forces act on atom 2: normal (+0.1, 0) pushes
  // it away from atom 1 (fn = 0.1), tangential (0, +0.05) on atom 2. jamkit: the force on
  // index 1 is +fn n - ft t, so -ft = +0.05 and ft = -0.05.
  const Files f(atom_dump("1 1 5 5 1\n2 1 6.9 5 1\n"),
                contact_dump("2 1 1.9 0.1 0.1 0 0 0.05 0.05\n"));
  const auto m = f.read();
  REQUIRE(m.packing.contacts.size() == 1);
  const auto& c = m.packing.contacts[0];
  CHECK(c.i == 0);
  CHECK(c.j == 1);
  CHECK(c.fn == Approx(0.1));
  CHECK(c.ft == Approx(-0.05));
  CHECK(c.overlap == Approx(0.1));  // 1 + 1 - 1.9
  CHECK(c.branch_x == Approx(1.9));
  CHECK(m.max_dist_mismatch < 1e-12);
  // Listed the other way round, with the forces on atom 1 (opposite): the same contact.
  const Files g(atom_dump("1 1 5 5 1\n2 1 6.9 5 1\n"),
                contact_dump("1 2 1.9 0.1 -0.1 0 0 -0.05 0.05\n"));
  CHECK(g.read().packing.contacts[0].ft == Approx(-0.05));
}

TEST_CASE("LAMMPS import: minimum image across the boundary and unsorted ids", "[unit][known-answer]") {
  // Atom 7 at x = 9.5 and atom 3 at x = 0.4: 0.9 apart through the boundary. Ids sort to
  // index 0 = atom 3, index 1 = atom 7; n from atom 3 to atom 7 is -x.
  const Files f(atom_dump("7 1 9.5 5 0.5\n3 1 0.4 5 0.5\n"),
                contact_dump("7 3 0.9 0.1 -0.1 0 0 0 0\n"));  // -fn n on atom 7, n = +x
  const auto m = f.read();
  CHECK(m.ids == std::vector<std::int64_t>{3, 7});
  const auto& c = m.packing.contacts[0];
  CHECK(c.i == 0);
  CHECK(c.branch_x == Approx(-0.9));
  CHECK(c.overlap == Approx(0.1));
  CHECK(m.packing.x[0] == Approx(0.4));
}

TEST_CASE("LAMMPS fixture is in force and torque balance in jamkit's convention", "[unit][property]") {
  // data/lammps/ was relaxed by LAMMPS to max |F_i| / <fn> < 1e-7. If fn, ft and n are
  // converted right, -fn n + ft t summed over each disk's contacts and r ft for the torques
  // vanish to that tolerance; a wrong sign of ft would leave residuals of order <|ft|>.
  const auto m = core::read_lammps_dumps(kFixtureAtoms, kFixtureContacts, {});
  const auto& p = m.packing;
  REQUIRE(p.size() == 200);
  REQUIRE(p.contacts.size() == 346);
  CHECK(m.timestep == 12200);
  CHECK(m.max_dist_mismatch < 1e-8);
  CHECK(m.max_ftmag_mismatch < 1e-8);  // the tangential force is tangential
  std::vector<double> fx(p.size(), 0.0), fy(p.size(), 0.0), tau(p.size(), 0.0);
  double mean_fn = 0.0;
  for (const auto& c : p.contacts) {
    const double len = std::hypot(c.branch_x, c.branch_y);
    const double nx = c.branch_x / len, ny = c.branch_y / len, tx = -ny, ty = nx;
    const double gx = -c.fn * nx + c.ft * tx, gy = -c.fn * ny + c.ft * ty;  // force on i
    fx[c.i] += gx, fy[c.i] += gy, fx[c.j] -= gx, fy[c.j] -= gy;
    tau[c.i] += p.radius[c.i] * c.ft, tau[c.j] += p.radius[c.j] * c.ft;
    mean_fn += c.fn / static_cast<double>(p.contacts.size());
  }
  double fmax = 0.0, tmax = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    fmax = std::max(fmax, std::hypot(fx[k], fy[k]));
    tmax = std::max(tmax, std::abs(tau[k]) / p.radius[k]);
  }
  CHECK(fmax / mean_fn < 1e-6);
  CHECK(tmax / mean_fn < 1e-6);
}

TEST_CASE("LAMMPS import: broken dumps give clear errors", "[unit]") {
  const std::string two = "1 1 5 5 1\n2 1 6.9 5 1\n";
  const std::string row = "1 2 1.9 0.1 -0.1 0 0 -0.05 0.05\n";
  SECTION("missing radius column") {
    const Files f(atom_dump("1 1 5 5\n2 1 6.9 5\n", "id type x y"), contact_dump(row));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("radius") && Catch::Contains("atoms.dump"));
  }
  SECTION("contact of an atom id not in the atom dump") {
    const Files f(atom_dump(two), contact_dump("1 9 1.9 0.1 -0.1 0 0 -0.05 0.05\n"));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("id2 = 9") && Catch::Contains("contacts.dump:10"));
  }
  SECTION("duplicate atom id") {
    const Files f(atom_dump("1 1 5 5 1\n1 1 6.9 5 1\n"), contact_dump(row));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("appears twice"));
  }
  SECTION("fewer columns than the layout names") {
    const Files f(atom_dump(two), contact_dump("1 2 1.9 0.1 -0.1 0 0\n", 1, 100,
                                               "c_pp[1] c_pp[2] c_pd[1] c_pd[2] c_pd[3] c_pd[4] c_pd[5]"));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("7 columns") && Catch::Contains("--contact-columns"));
    // ... and it reads with a layout that says what the columns are.
    const auto cols = core::LammpsContactColumns::parse("id1,id2,dist,fn,fnx,fny,skip", "--contact-columns");
    const auto m = f.read(cols);
    CHECK(!m.tangential);
    CHECK(m.packing.contacts[0].ft == 0.0);
  }
  SECTION("NaN and Inf values") {
    Files f(atom_dump("1 1 nan 5 1\n2 1 6.9 5 1\n"), contact_dump(row));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("x of atom 1 = nan") && Catch::Contains("finite"));
    Files g(atom_dump(two), contact_dump("1 2 1.9 inf -0.1 0 0 -0.05 0.05\n"));
    CHECK_THROWS_WITH(g.read(), Catch::Contains("fn (column 4, c_pd[2]) = inf"));
  }
  SECTION("a row with a value missing") {
    const Files f(atom_dump(two), contact_dump("1 2 1.9 0.1 -0.1 0 0 -0.05\n"));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("8 values") && Catch::Contains("expected 9"));
  }
  SECTION("truncated atom dump") {
    const Files f(atom_dump("1 1 5 5 1\n"), contact_dump(row));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("truncated"));
  }
  SECTION("snapshots of different timesteps") {
    const Files f(atom_dump(two), contact_dump(row, 1, 200));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("TIMESTEP"));
  }
  SECTION("a pair listed twice") {
    const Files f(atom_dump(two), contact_dump(row + "2 1 1.9 0.1 0.1 0 0 0.05 0.05\n", 2));
    CHECK_THROWS_WITH(f.read(), Catch::Contains("listed twice"));
  }
  SECTION("not a dump") {
    const Files f("hello\n", contact_dump(row));
    CHECK_THROWS_AS(f.read(), core::InputError);
  }
  SECTION("bad layouts") {
    CHECK_THROWS_WITH(core::LammpsContactColumns::parse("id1,id2,force", "--contact-columns"),
                      Catch::Contains("unknown column role"));
    CHECK_THROWS_WITH(core::LammpsContactColumns::parse("id1,fn", "--contact-columns"),
                      Catch::Contains("id1 and id2"));
    CHECK_THROWS_AS(core::LammpsContactColumns::parse("id1,id2,ftx,fty", "--contact-columns"), core::InputError);
  }
}

TEST_CASE("LAMMPS import: order of rows and of the pair does not matter", "[unit][property]") {
  // Shuffle the atom rows and the contact rows, and list every other pair the other way round
  // with the vector forces (which act on the first atom) negated: the same packing.
  const auto lines = [](const std::string& text) {
    std::vector<std::string> v;
    std::size_t a = 0;
    while (a < text.size()) {
      const std::size_t b = text.find('\n', a);
      v.push_back(text.substr(a, b - a));
      a = b == std::string::npos ? text.size() : b + 1;
    }
    return v;
  };
  auto atoms = lines(test::read_text(kFixtureAtoms)), contacts = lines(test::read_text(kFixtureContacts));
  std::mt19937_64 rng(5);
  std::shuffle(atoms.begin() + 9, atoms.end(), rng);
  std::shuffle(contacts.begin() + 9, contacts.end(), rng);
  for (std::size_t k = 9; k < contacts.size(); k += 2) {
    std::istringstream in(contacts[k]);
    std::vector<std::string> w{std::istream_iterator<std::string>(in), {}};
    REQUIRE(w.size() == 9);
    std::swap(w[0], w[1]);
    for (int c : {4, 5, 6, 7}) w[static_cast<std::size_t>(c)] = w[static_cast<std::size_t>(c)][0] == '-' ? w[static_cast<std::size_t>(c)].substr(1) : "-" + w[static_cast<std::size_t>(c)];
    std::string row;
    for (const auto& x : w) row += x + " ";
    contacts[k] = row;
  }
  std::string a_text, c_text;
  for (const auto& l : atoms) a_text += l + "\n";
  for (const auto& l : contacts) c_text += l + "\n";
  const Files f(a_text, c_text);
  const auto ref = core::read_lammps_dumps(kFixtureAtoms, kFixtureContacts, {});
  const auto m = f.read();
  REQUIRE(m.packing.contacts.size() == ref.packing.contacts.size());
  CHECK(m.packing.x == ref.packing.x);
  for (std::size_t k = 0; k < m.packing.contacts.size(); ++k) {
    const auto &u = m.packing.contacts[k], &v = ref.packing.contacts[k];
    CHECK(u.i == v.i);
    CHECK(u.j == v.j);
    CHECK(u.fn == v.fn);
    CHECK(u.ft == Approx(v.ft).margin(1e-15));
    CHECK(u.overlap == Approx(v.overlap).margin(1e-15));
  }
}
