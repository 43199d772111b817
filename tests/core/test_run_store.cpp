#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"

using namespace jamkit;
using namespace jamkit::core;

namespace {

// A packing with bit-pattern-rich values whose contacts are touching pairs of the positions (the
// reader checks that, core::validate_packing): disks of radius ~1 on a jittered square lattice
// of spacing 1.9, each touching its right and upper neighbours; the first nc of those pairs.
Packing random_packing(std::uint64_t seed, int n, int nc) {
  std::mt19937_64 rng(seed);
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  int cols = 1;
  while (cols * cols < n) ++cols;
  while (n % cols != 0) ++cols;  // a full lattice: rows * cols = n
  const int rows = n / cols;
  const double a = 1.9;
  Packing p;
  p.box = {cols * a, rows * a};
  for (int k = 0; k < n; ++k) {
    p.x.push_back(Box::wrap((k % cols + 0.5) * a + 0.01 * (u() - 0.5), p.box.lx));
    p.y.push_back(Box::wrap((k / cols + 0.5) * a + 0.01 * (u() - 0.5), p.box.ly));
    p.radius.push_back(1.0 + 0.01 * u());
    p.angle.push_back(u() * 6.28);
    p.vx.push_back(u() - 0.5);
    p.vy.push_back(u() - 0.5);
    p.omega.push_back(u() - 0.5);
  }
  std::set<std::pair<int, int>> pairs;
  for (int k = 0; k < n && static_cast<int>(p.contacts.size()) < nc; ++k) {
    const int right = k / cols * cols + (k % cols + 1) % cols, up = (k + cols) % n;
    for (int m : {right, up}) {
      if (static_cast<int>(p.contacts.size()) == nc || m == k) continue;
      if (!pairs.insert({std::min(k, m), std::max(k, m)}).second) continue;  // 2 rows or columns
      Contact c;
      c.i = std::min(k, m);
      c.j = std::max(k, m);
      c.fn = u() * 1e-3;
      c.ft = (u() - 0.5) * 1e-3;
      c.spring = (u() - 0.5) * 1e-3;
      p.contacts.push_back(c);
    }
  }
  REQUIRE(static_cast<int>(p.contacts.size()) == nc);
  p.update_contact_geometry();  // overlap and branch vector from the positions
  p.friction = 0.5;
  return p;
}

StateInfo some_info(int k) {
  StateInfo in;
  in.mean_overlap = 1e-5 * (k + 1);
  in.packing_fraction = 0.84 + 1e-3 * k;
  in.max_residual = 3e-9;
  in.max_torque_residual = 1e-9;
  in.tol = 1e-8;
  in.mean_fn = 1e-5;
  in.steps = 1000 + k;
  in.total_steps = 5000 + k;
  in.wall_s = 0.25;
  in.total_wall_s = 1.5;
  in.termination = "converged";
  return in;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void require_same(const Packing& a, const Packing& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.contacts.size() == b.contacts.size());
  CHECK(same_bits(a.box.lx, b.box.lx));
  CHECK(same_bits(a.box.ly, b.box.ly));
  for (std::size_t k = 0; k < a.size(); ++k) {
    REQUIRE(same_bits(a.x[k], b.x[k]));
    REQUIRE(same_bits(a.y[k], b.y[k]));
    REQUIRE(same_bits(a.radius[k], b.radius[k]));
    REQUIRE(same_bits(a.angle[k], b.angle[k]));
    REQUIRE(same_bits(a.vx[k], b.vx[k]));
    REQUIRE(same_bits(a.vy[k], b.vy[k]));
    REQUIRE(same_bits(a.omega[k], b.omega[k]));
  }
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    const Contact &p = a.contacts[k], &q = b.contacts[k];
    REQUIRE(p.i == q.i);
    REQUIRE(p.j == q.j);
    REQUIRE(same_bits(p.fn, q.fn));
    REQUIRE(same_bits(p.ft, q.ft));
    REQUIRE(same_bits(p.overlap, q.overlap));
    REQUIRE(same_bits(p.branch_x, q.branch_x));
    REQUIRE(same_bits(p.branch_y, q.branch_y));
    REQUIRE(same_bits(p.spring, q.spring));
  }
  CHECK(same_bits(a.friction, b.friction));
}

}  // namespace

TEST_CASE("Packing -> HDF5 -> Packing round-trips bit for bit", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  const std::string scene = "[system]\nn_particles = 50\n# comment with unicode: ξ\n";
  auto w = RunWriter::create(path, scene, Provenance::current(42));
  std::vector<Packing> ps;
  for (int k = 0; k < 3; ++k) {
    ps.push_back(random_packing(static_cast<std::uint64_t>(k), 50, 80 + k));
    w.append_state(ps.back(), some_info(k));
  }
  CHECK(w.n_states() == 3);
  RunReader r(path);
  REQUIRE(r.n_states() == 3);
  CHECK(r.scene_text() == scene);
  const auto prov = r.provenance();
  REQUIRE(prov.has_value());
  CHECK(prov->seed == 42);
  CHECK_FALSE(prov->git_hash.empty());
  for (int k = 0; k < 3; ++k) {
    const StoredState s = r.read_state(static_cast<std::size_t>(k));
    require_same(ps[static_cast<std::size_t>(k)], s.packing);
    const StateInfo e = some_info(k);
    CHECK(same_bits(s.info.mean_overlap, e.mean_overlap));
    CHECK(same_bits(s.info.packing_fraction, e.packing_fraction));
    CHECK(same_bits(s.info.max_residual, e.max_residual));
    CHECK(s.info.steps == e.steps);
    CHECK(s.info.total_steps == e.total_steps);
    CHECK(s.info.termination == "converged");
  }
  // An empty state (no contacts) round-trips too.
  Packing empty = random_packing(9, 5, 0);
  w.append_state(empty, some_info(3));
  require_same(empty, RunReader(path).read_state(3).packing);
  // Appending after reopening continues the numbering.
  auto w2 = RunWriter::open_existing(path);
  CHECK(w2.n_states() == 4);
  w2.append_state(ps[0], some_info(4));
  CHECK(RunReader(path).n_states() == 5);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))  // no temporary left
    CHECK(e.path().filename().string().find(".partial") == std::string::npos);
}

TEST_CASE("a run file is readable by h5py with only the required names of docs/run-file.md", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  auto w = RunWriter::create(path, "[system]\nn_particles = 20\n", Provenance::current(1));
  const Packing p = random_packing(3, 20, 30);
  w.append_state(p, some_info(0));
  w.append_state(random_packing(4, 20, 31), some_info(1));
  const std::string script =
      std::string(JAMKIT_SOURCE_DIR) + "/tests/python/check_run_file.py";
  const auto r = test::run_command(std::string(JAMKIT_PYTHON) + " " + script + " " + path +
                                   " 2 20 30 31");
  INFO(r.output);
  CHECK(r.exit_code == 0);
}

TEST_CASE("a file written by a user's own h5py script with only the fixed names is read",
          "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("user.h5");
  const std::string script = std::string(JAMKIT_SOURCE_DIR) + "/tests/python/write_minimal_run.py";
  const auto w = test::run_command(std::string(JAMKIT_PYTHON) + " " + script + " " + path);
  INFO(w.output);
  REQUIRE(w.exit_code == 0);
  RunReader r(path);
  REQUIRE(r.n_states() == 1);
  CHECK_FALSE(r.provenance().has_value());
  const auto s = r.read_state(0);
  REQUIRE(s.packing.size() == 3);
  REQUIRE(s.packing.contacts.size() == 2);
  // Branch vectors are derived by minimum image when the file does not store them:
  // disks 1 (x = 9.5) and 2 (x = 0.5) in a box of 10 are 1.0 apart across the boundary.
  CHECK(s.packing.contacts[1].branch_x == Approx(1.0));
  CHECK(s.packing.contacts[0].fn == 0.5);  // float32 in the file, exact in double
  CHECK(std::isnan(s.packing.friction));
  CHECK(s.info.tol == Approx(1e-8));
}

TEST_CASE("a writer killed at any moment leaves every completed state readable", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  // Kill the writer at several moments; each time, every state it reported complete is read.
  for (int trial = 0; trial < 6; ++trial) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::close(fds[0]);
      auto w = RunWriter::create(path, "scene", Provenance::current(1));
      for (int k = 0;; ++k) {
        w.append_state(random_packing(static_cast<std::uint64_t>(k), 2000, 4000), some_info(k));
        const char byte = 1;
        if (::write(fds[1], &byte, 1) != 1) ::_exit(1);
      }
    }
    ::close(fds[1]);
    // Wait for 1 + trial completed states, then kill at a trial-dependent moment mid-write.
    int done = 0;
    char byte;
    while (done < 1 + trial && ::read(fds[0], &byte, 1) == 1) ++done;
    std::this_thread::sleep_for(std::chrono::microseconds(300 * trial));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    while (::read(fds[0], &byte, 1) == 1) ++done;  // states completed before the kill landed
    ::close(fds[0]);
    RunReader r(path);
    INFO("trial " << trial << ", completed " << done);
    REQUIRE(r.n_states() >= static_cast<std::size_t>(done));
    for (std::size_t k = 0; k < r.n_states(); ++k) {
      const auto s = r.read_state(k);
      CHECK(s.packing.size() == 2000);
      CHECK(s.info.steps == 1000 + static_cast<std::int64_t>(k));
    }
  }
  // The killed writers' temporaries (unique names) and lock file are taken over by the next one.
  { auto w = RunWriter::open_existing(path); }
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    CHECK(e.path().filename().string() == "run.h5");
}

TEST_CASE("malformed and truncated files are rejected with a clear error", "[unit]") {
  test::TempDir dir;
  SECTION("not HDF5") {
    test::write_text(dir.file("x.h5"), "this is not an hdf5 file");
    REQUIRE_THROWS_WITH(RunReader(dir.file("x.h5")), Catch::Contains("not an HDF5 file"));
  }
  SECTION("missing file") {
    REQUIRE_THROWS_WITH(RunReader(dir.file("none.h5")), Catch::Contains("no such file"));
  }
  SECTION("truncated") {
    const std::string path = dir.file("t.h5");
    auto w = RunWriter::create(path, "scene", Provenance::current(1));
    w.append_state(random_packing(1, 3000, 6000), some_info(0));
    const auto size = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, size / 2);
    REQUIRE_THROWS_AS([&] {
      RunReader r(path);
      for (std::size_t k = 0; k < r.n_states(); ++k) (void)r.read_state(k);
    }(), InputError);
  }
  SECTION("missing dataset, wrong sizes, bad state names") {
    const std::string script = std::string(JAMKIT_SOURCE_DIR) + "/tests/python/write_minimal_run.py";
    for (const char* flaw : {"no_radius", "short_fn", "bad_index", "bad_name", "nan_x", "no_lx"}) {
      INFO(flaw);
      const std::string path = dir.file(std::string(flaw) + ".h5");
      const auto w = test::run_command(std::string(JAMKIT_PYTHON) + " " + script + " " + path +
                                       " " + flaw);
      REQUIRE(w.exit_code == 0);
      try {
        RunReader r(path);
        for (std::size_t k = 0; k < r.n_states(); ++k) (void)r.read_state(k);
        FAIL("accepted a malformed file");
      } catch (const InputError& e) {
        const std::string expect = std::string(flaw) == "no_radius"   ? "/states/0/radius"
                                   : std::string(flaw) == "short_fn"  ? "contacts/fn"
                                   : std::string(flaw) == "bad_index" ? "contacts/j[1] = 5"
                                   : std::string(flaw) == "bad_name"  ? "/states/zero"
                                   : std::string(flaw) == "nan_x"     ? "x[0] = nan"
                                                                      : "Lx";
        CHECK_THAT(e.what(), Catch::Contains(expect));
        CHECK_THAT(e.what(), Catch::Contains(path));
      }
    }
  }
  SECTION("reading a state that does not exist") {
    const std::string path = dir.file("r.h5");
    RunWriter::create(path, "scene", Provenance::current(1));
    REQUIRE_THROWS_WITH(RunReader(path).read_state(0), Catch::Contains("holds no state"));
  }
}

TEST_CASE("named arrays go into a group of a run file without disturbing its states", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  auto w = RunWriter::create(path, "scene", Provenance::current(1));
  w.append_state(random_packing(1, 12, 12), some_info(0));
  NamedArrays a;
  a.columns["edges"] = {0.0, 0.5, 1.0};
  a.columns["counts"] = {3.0, 4.0};
  a.attributes["n"] = 7.0;
  a.text_attributes["kind"] = "linear";
  write_named_arrays(path, "/analysis/0/hist_fn", a);
  write_named_arrays(path, "/analysis/0/hist_fn", a);  // replacing is fine
  const NamedArrays b = read_named_arrays(path, "/analysis/0/hist_fn");
  CHECK(b.columns.at("edges") == a.columns.at("edges"));
  CHECK(b.columns.at("counts") == a.columns.at("counts"));
  CHECK(b.attributes.at("n") == 7.0);
  CHECK(b.text_attributes.at("kind") == "linear");
  CHECK(RunReader(path).n_states() == 1);
}

TEST_CASE("a run file has one writer: the lock names its holder and is shared within a process", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  auto w = RunWriter::create(path, "scene", Provenance::current(1));
  w.append_state(random_packing(1, 10, 12), some_info(0));
  REQUIRE(std::filesystem::exists(path + ".lock"));
  CHECK_THAT(test::read_text(path + ".lock"), Catch::Contains("pid " + std::to_string(::getpid())));
  // Another process is refused at once (exit 2 from the CLI, naming this process).
  const auto r = test::run_command(std::string(JAMKIT_BINARY) + " -q generate --resume " + path);
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("another writer"));
  CHECK_THAT(r.output, Catch::Contains("pid " + std::to_string(::getpid())));
  CHECK(RunReader(path).n_states() == 1);
  // This process may still add named arrays while it writes.
  NamedArrays a;
  a.columns["c"] = {1.0};
  write_named_arrays(path, "/analysis/x", a);
  w.append_state(random_packing(2, 10, 12), some_info(1));
  CHECK(RunReader(path).n_states() == 2);
}

TEST_CASE("only regular files are replaced by a writer", "[unit]") {
  test::TempDir dir;
  test::write_text(dir.file("target"), "keep");
  std::filesystem::create_symlink(dir.file("target"), dir.file("link.h5"));
  std::filesystem::create_directory(dir.file("d.h5"));
  REQUIRE(::mkfifo(dir.file("f.h5").c_str(), 0644) == 0);
  for (const char* name : {"link.h5", "d.h5", "f.h5"}) {
    INFO(name);
    REQUIRE_THROWS_AS(RunWriter::create(dir.file(name), "scene", Provenance::current(1)), InputError);
  }
  CHECK(test::read_text(dir.file("target")) == "keep");
  CHECK(std::filesystem::is_symlink(dir.file("link.h5")));
  // IfExists::refuse keeps an existing run.
  RunWriter::create(dir.file("r.h5"), "scene", Provenance::current(1));
  REQUIRE_THROWS_WITH(RunWriter::create(dir.file("r.h5"), "other", Provenance::current(1), IfExists::refuse),
                      Catch::Contains("--force"));
  CHECK(RunReader(dir.file("r.h5")).scene_text() == "scene");
  // --resume through a symlink updates its target and keeps the link.
  std::filesystem::create_symlink(dir.file("r.h5"), dir.file("alias.h5"));
  RunWriter::open_existing(dir.file("alias.h5")).append_state(random_packing(1, 10, 12), some_info(0));
  CHECK(std::filesystem::is_symlink(dir.file("alias.h5")));
  CHECK(RunReader(dir.file("r.h5")).n_states() == 1);
}

TEST_CASE("Fletcher-32: a flipped byte in a dataset is refused naming it; the digest is stored", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  const std::string scene = "[system]\nn_particles = 300\n";
  auto w = RunWriter::create(path, scene, Provenance::current(1));
  const Packing p = random_packing(5, 300, 500);
  w.append_state(p, some_info(0));
  w = RunWriter(std::move(w));  // movable, the lock moves with it
  CHECK(RunReader(path).read_state_info(0).scene_digest == scene_digest(scene));
  CHECK(scene_digest(scene) != scene_digest(scene + " "));
  std::string bytes = test::read_text(path);
  std::vector<double> fns;
  for (const auto& c : p.contacts) fns.push_back(c.fn);
  const std::string pattern(reinterpret_cast<const char*>(fns.data()), fns.size() * sizeof(double));
  const auto at = bytes.find(pattern);
  REQUIRE(at != std::string::npos);
  bytes[at + 17] ^= 0x01;
  test::write_text(path, bytes);
  REQUIRE_THROWS_WITH(RunReader(path).read_state(0),
                      Catch::Contains("/states/0/contacts/fn") && Catch::Contains("Fletcher-32"));
}

namespace {

// Everything a reader takes from a run file, as one comparable text: scene, provenance, and
// every state's packing and attributes (bit patterns of the doubles).
std::string everything_read(const std::string& path) {
  RunReader r(path);
  std::string out = r.scene_text() + "\n";
  if (const auto p = r.provenance()) out += p->version + "|" + p->git_hash + "|" + std::to_string(p->seed) + "|" + p->units;
  auto bits = [&](double v) {
    std::uint64_t b = 0;
    std::memcpy(&b, &v, sizeof b);
    out += std::to_string(b) + ",";
  };
  for (std::size_t k = 0; k < r.n_states(); ++k) {
    const StoredState s = r.read_state(k);
    const Packing& p = s.packing;
    for (const auto* v : {&p.x, &p.y, &p.radius, &p.angle, &p.vx, &p.vy, &p.omega})
      for (double d : *v) bits(d);
    for (const auto& c : p.contacts) {
      out += std::to_string(c.i) + "-" + std::to_string(c.j) + ",";
      for (double d : {c.fn, c.ft, c.overlap, c.branch_x, c.branch_y, c.spring}) bits(d);
    }
    bits(p.box.lx), bits(p.box.ly), bits(p.friction);
    const StateInfo& in = s.info;
    for (double d : {in.mean_overlap, in.packing_fraction, in.max_residual, in.max_torque_residual, in.tol,
                     in.mean_fn, in.wall_s, in.total_wall_s})
      bits(d);
    out += std::to_string(in.steps) + "," + std::to_string(in.total_steps) + "," + in.termination + "," +
           in.scene_digest + ";";
    for (const auto& [name, v] : in.extra) out += name + "=", bits(v);
  }
  return out;
}

std::string fixture(const std::string& name) {
  return std::string(JAMKIT_SOURCE_DIR) + "/tests/core/data/" + name;
}

}  // namespace

TEST_CASE("format 2: every string fixed-length in its object header, the 1.10 format, no global heap",
          "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  // UTF-8, a trailing newline, an empty string: stored and read back byte for byte.
  const std::string scene = "# \xce\xbc = 0.5, \xce\xbe\n[system]\nn_particles = 12\n";
  auto w = RunWriter::create(path, scene, Provenance::current(7));
  StateInfo info = some_info(0);
  info.termination = "";
  w.append_state(random_packing(9, 12, 10), info);
  w.append_state(random_packing(10, 12, 11), some_info(1));
  const std::string bytes = test::read_text(path);
  // Superblock version 3 (HDF5 1.10 format); no global heap collection (GCOL, unchecked), no
  // version-1 B-tree (TREE, the 1.8 format's chunk index, unchecked), no fractal heap (FRHP:
  // attributes in dense storage, where a text over 4 KiB is an unchecked "huge" object).
  REQUIRE(bytes.size() > 9);
  CHECK(static_cast<int>(bytes[8]) == 3);
  for (const char* sig : {"GCOL", "TREE", "FRHP"}) {
    INFO(sig);
    CHECK(bytes.find(sig) == std::string::npos);
  }
  RunReader r(path);
  CHECK(r.scene_text() == scene);
  CHECK(r.provenance()->seed == 7);
  CHECK(r.read_state_info(0).termination.empty());
  CHECK(r.read_state_info(1).termination == "converged");
  CHECK(r.read_state_info(1).scene_digest == scene_digest(scene));

  // Texts up to the limit fit in an object header; a longer one is refused naming it.
  const std::string big(60000, 'x');
  RunWriter::create(dir.file("big.h5"), big, Provenance::current(1));
  CHECK(RunReader(dir.file("big.h5")).scene_text() == big);
  CHECK(test::read_text(dir.file("big.h5")).find("FRHP") == std::string::npos);
  REQUIRE_THROWS_AS(RunWriter::create(dir.file("huge.h5"), big + "y", Provenance::current(1)), InputError);
  REQUIRE_THROWS_WITH(RunWriter::create(dir.file("huge.h5"), big + "y", Provenance::current(1)),
                      Catch::Contains("scene") && Catch::Contains("60001 bytes") &&
                          Catch::Contains("at most 60000"));
  CHECK_FALSE(std::filesystem::exists(dir.file("huge.h5")));

  // Named arrays (analysis files, histograms): text attributes fixed-length too, beyond 8
  // attributes still in the object header.
  NamedArrays a;
  a.columns["edges"] = {0.0, 1.0, 2.0};
  for (int k = 0; k < 12; ++k) a.attributes["n" + std::to_string(k)] = k;
  a.text_attributes["input_script"] = std::string(5000, 's');
  a.text_attributes["binning"] = "linear";
  write_named_arrays(dir.file("named.h5"), "analysis/x", a);
  const std::string named = test::read_text(dir.file("named.h5"));
  for (const char* sig : {"GCOL", "TREE", "FRHP"}) {
    INFO(sig);
    CHECK(named.find(sig) == std::string::npos);
  }
  const NamedArrays b = read_named_arrays(dir.file("named.h5"), "analysis/x");
  CHECK(b.text_attributes == a.text_attributes);
  CHECK(b.attributes == a.attributes);
}

// The guarantee of docs/run-file.md, Checksums, byte by byte: whichever byte of a run file is
// changed, the reader refuses the file (an InputError) or reads exactly what was written (the
// byte was unused space). A format-1 file (strings in the unchecked global heap, chunk indexes
// in unchecked B-trees) fails this. Every 5th byte here (~3,000 files); every byte: [slow].
static void changed_bytes_are_refused(std::size_t stride, const std::string& from = "") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  if (from.empty()) {
    auto w = RunWriter::create(path, "[system]\nn_particles = 9\n", Provenance::current(3));
    w.append_state(random_packing(11, 9, 8), some_info(0));
    w.append_state(random_packing(12, 9, 6), some_info(1));
  } else {
    std::filesystem::copy_file(from, path);
  }
  const std::string original = everything_read(path);
  const std::string bytes = test::read_text(path);
  const std::string bad = dir.file("bad.h5");
  int refused = 0, unchanged = 0;
  for (std::size_t at = 0; at < bytes.size(); at += stride) {
    std::string b = bytes;
    b[at] = static_cast<char>(b[at] ^ 0x5a);
    test::write_text(bad, b);
    try {
      const std::string got = everything_read(bad);
      if (got != original) FAIL("byte " << at << " of " << bytes.size() << " changed what is read, unnoticed");
      ++unchanged;
    } catch (const InputError&) {
      ++refused;
    }
  }
  INFO(refused << " refused, " << unchanged << " unchanged of " << bytes.size() / stride);
  CHECK(refused > static_cast<int>(bytes.size() / stride) / 2);
}

TEST_CASE("a changed byte anywhere in a run file is refused or changes nothing read", "[unit]") {
  changed_bytes_are_refused(5);
}

TEST_CASE("a changed byte anywhere in a run file is refused or changes nothing read: every byte", "[slow]") {
  changed_bytes_are_refused(1);
}

TEST_CASE("run files of format 1 (variable-length strings) stay readable and appendable", "[unit]") {
  test::TempDir dir;
  // v18: written by jamkit's writer before format 2 (HDF5 1.8 format); v0: by an earlier one
  // (the library's earliest format). Both N = 16, 2 states, the default physics.
  for (const char* name : {"run-format1-v18.h5", "run-format1-v0.h5"}) {
    INFO(name);
    const std::string path = dir.file(name);
    std::filesystem::copy_file(fixture(name), path);
    RunReader r(path);
    REQUIRE(r.n_states() == 2);
    CHECK(r.scene_text().find("n_particles = 16\n") != std::string::npos);
    CHECK(r.provenance()->units.find("rbar=1") == 0);
    const StoredState s1 = r.read_state(1);
    CHECK(s1.packing.size() == 16);
    CHECK(s1.info.termination == "converged");
    // --resume appends format-2 groups (fixed-length strings) to the format-1 file, which
    // stays format 1: its root scene is still variable-length.
    auto w = RunWriter::open_existing(path);
    w.append_state(s1.packing, s1.info);
    RunReader r2(path);
    REQUIRE(r2.n_states() == 3);
    CHECK(r2.scene_text() == r.scene_text());
    const StoredState s2 = r2.read_state(2);
    CHECK(s2.info.termination == "converged");
    CHECK(s2.info.scene_digest == scene_digest(r.scene_text()));
    require_same(s2.packing, s1.packing);
  }
}

TEST_CASE("a variable-length string in a format-2 file is refused unread; in a format-1 file read", "[unit]") {
  test::TempDir dir;
  const std::string path = dir.file("run.h5");
  {
    auto w = RunWriter::create(path, "[system]\nn_particles = 9\n", Provenance::current(3));
    w.append_state(random_packing(11, 9, 8), some_info(0));
  }
  const std::string old = dir.file("old.h5");
  std::filesystem::copy_file(fixture("run-format1-v18.h5"), old);
  // What h5py does to a string assigned as str: a variable-length string in the global heap.
  const auto edit = [&](const std::string& file, const std::string& code) {
    const auto r = test::run_command(std::string(JAMKIT_PYTHON) + " -c 'import h5py\nwith h5py.File(\"" + file +
                                     "\", \"a\") as f:\n    " + code + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  };
  edit(path, "f[\"states/0\"].attrs[\"termination\"] = \"edited\"");
  edit(old, "f[\"states/0\"].attrs[\"termination\"] = \"edited\"");
  REQUIRE_THROWS_WITH(RunReader(path).read_state(0),
                      Catch::Contains("/states/0@termination") && Catch::Contains("variable-length string") &&
                          Catch::Contains("numpy.bytes_"));
  CHECK(RunReader(old).read_state(0).info.termination == "edited");
  edit(path, "f.attrs[\"scene\"] = \"[system]\\nn_particles = 9\\n\"");
  REQUIRE_THROWS_WITH(RunReader(path).scene_text(), Catch::Contains("@scene") && Catch::Contains("variable-length"));
  // Stored as h5py stores bytes (fixed-length, null-padded): read.
  edit(path, "import numpy as np; f.attrs[\"scene\"] = np.bytes_(b\"[system]\\nn_particles = 9\\n\")");
  CHECK(RunReader(path).scene_text() == "[system]\nn_particles = 9\n");
}
