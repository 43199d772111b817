// Nothing is ever lost (docs/run-file.md, "What jamkit guarantees about files"): one writer per
// run file, checksums, outputs that never destroy inputs, exit code 2 for environment errors,
// and what `generate --resume` verifies. Every case runs the jamkit binary.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "helpers.hpp"
#include "jamkit/core/run_store.hpp"

using namespace jamkit;
namespace fs = std::filesystem;

namespace {

// 3 states of 64 disks in well under a second.
const char* kTiny = R"([system]
n_particles = 64
seed = 2
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-4
states_per_decade = 2
)";

std::string jk(const std::string& args) { return std::string(JAMKIT_BINARY) + " " + args; }
std::string py(const std::string& code) { return std::string(JAMKIT_PYTHON) + " -c \"" + code + "\""; }

std::string make_run(const test::TempDir& dir, const std::string& name = "run.h5") {
  const std::string scene = dir.file("tiny.toml"), out = dir.file(name);
  test::write_text(scene, kTiny);
  const auto r = test::run_command(jk("-q generate " + scene + " -o " + out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

// Temporaries a writer could leave next to `path`.
int temporaries(const std::string& path) {
  int n = 0;
  const fs::path p(path);
  for (const auto& e : fs::directory_iterator(p.has_parent_path() ? p.parent_path() : fs::path(".")))
    if (e.path().filename().string().find(".partial") != std::string::npos) ++n;
  return n;
}

}  // namespace

TEST_CASE("generate -o onto an existing file exits 2 unless --force; never onto an input", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const std::string scene = dir.file("tiny.toml");
  const std::string before = test::read_text(run);
  auto r = test::run_command(jk("-q generate " + scene + " -o " + run));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--force"));
  CHECK(test::read_text(run) == before);
  r = test::run_command(jk("-q generate " + scene + " -o " + run + " --force"));
  CHECK(r.exit_code == 0);
  CHECK(core::RunReader(run).n_states() == 3);

  // The scene file itself, even with --force.
  const std::string scene_text = test::read_text(scene);
  for (const char* force : {"", " --force"}) {
    r = test::run_command(jk("-q generate " + scene + " -o " + scene + force));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("is the input"));
    CHECK(test::read_text(scene) == scene_text);
  }

  // start.from = R.h5 with -o R.h5, directly and through a hard link.
  const std::string from = dir.file("from.toml");
  test::write_text(from, std::string(kTiny) + "[start]\nfrom = \"" + run + "\"\n");
  const std::string run_now = test::read_text(run);
  fs::create_hard_link(run, dir.file("link.h5"));
  for (const std::string& out : {run, dir.file("link.h5")}) {
    r = test::run_command(jk("-q generate " + from + " -o " + out));
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("start.from"));
    CHECK(test::read_text(run) == run_now);
  }
}

TEST_CASE("only regular files are replaced: symlinks, FIFOs and directories are refused", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const std::string scene = dir.file("tiny.toml");
  const std::string target = dir.file("target.txt");
  test::write_text(target, "keep me");
  fs::create_symlink(target, dir.file("link.h5"));
  REQUIRE(::mkfifo(dir.file("fifo.h5").c_str(), 0644) == 0);
  fs::create_directory(dir.file("adir.h5"));
  for (const char* name : {"link.h5", "fifo.h5", "adir.h5"})
    for (const char* force : {"", " --force"}) {
      const auto r = test::run_command(jk("-q generate " + scene + " -o " + dir.file(name) + force));
      INFO(name << force << ": " << r.output);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.output, Catch::Contains(dir.file(name)));
      CHECK_THAT(r.output, Catch::Contains("only regular files are replaced"));
    }
  CHECK(test::read_text(target) == "keep me");
  CHECK(fs::is_symlink(dir.file("link.h5")));
  CHECK(fs::is_fifo(dir.file("fifo.h5")));
  // Text outputs too: analyze --json onto the symlink leaves its target alone.
  const auto r = test::run_command(jk("-q analyze " + run + " --json " + dir.file("link.h5")));
  CHECK(r.exit_code == 2);
  CHECK(test::read_text(target) == "keep me");
  CHECK(temporaries(run) == 0);
}

TEST_CASE("analyze, rigidity, indeterminacy and report never write over their input", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const std::string before = test::read_text(run);
  for (const std::string args : {"analyze " + run + " --json " + run, "analyze " + run + " --csv " + run,
                                 "analyze " + run + " --all --csv " + run, "rigidity " + run + " --json " + run,
                                 "indeterminacy " + run + " --contacts 1 --json " + run}) {
    const auto r = test::run_command(jk("-q " + args));
    INFO(args << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("input"));
    CHECK(test::read_text(run) == before);
  }
  // report D/analysis.h5 -o D: the run is D's analysis.h5 and stays.
  fs::create_directory(dir.file("D"));
  const std::string in_d = dir.file("D/analysis.h5");
  fs::copy_file(run, in_d);
  const auto r = test::run_command(jk("-q report " + in_d + " -o " + dir.file("D") + " --no-figures"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  REQUIRE(fs::exists(in_d));
  CHECK(test::read_text(in_d) == before);
}

TEST_CASE("analyze writes no histograms into the run unless --hist names it", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const std::string before = test::read_text(run);
  auto r = test::run_command(jk("-q analyze " + run + " --all --json " + dir.file("a.json")));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_text(run) == before);  // not a byte changed
  CHECK_FALSE(core::has_group(run, "/analysis"));
  r = test::run_command(jk("-q analyze " + run + " --all --hist " + run));
  REQUIRE(r.exit_code == 0);
  CHECK(core::has_group(run, "/analysis"));
  CHECK(core::RunReader(run).n_states() == 3);
  CHECK(core::read_named_arrays(run, "/analysis/states/2/hist_fn_lin").columns.count("density"));
}

TEST_CASE("report --formats bogus exits 2 with a message, not a traceback", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const auto r = test::run_command(jk("-q report " + run + " -o " + dir.file("rep") + " --formats png,bogus"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("bogus"));
  CHECK_THAT(r.output, !Catch::Contains("Traceback"));
  CHECK_FALSE(fs::exists(dir.file("rep")));
  // The script's own check, for a format this matplotlib does not write.
  const auto s = test::run_command(std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR +
                                   "/apps/report/jamkit_report.py --analysis x.json --run " + run + " -o " +
                                   dir.file("rep2") + " --formats bogus");
  INFO(s.output);
  CHECK(s.exit_code == 2);
  CHECK_THAT(s.output, !Catch::Contains("Traceback"));
}

TEST_CASE("generate -o into a missing directory, onto a directory: exit 2 naming it, no temporary left", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("tiny.toml");
  test::write_text(scene, kTiny);
  auto r = test::run_command(jk("-q generate " + scene + " -o " + dir.file("none/run.h5")));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(dir.file("none")));
  r = test::run_command(jk("-q generate " + scene + " -o " + dir.path().string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("directory"));
  r = test::run_command(jk("-q rigidity --json " + dir.file("none/r.json") + " " + make_run(dir)));
  CHECK(r.exit_code == 2);
  CHECK(temporaries(dir.file("run.h5")) == 0);
}

TEST_CASE("generate -o into a read-only directory: exit 2 naming it", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("tiny.toml");
  test::write_text(scene, kTiny);
  const std::string ro = dir.file("ro");
  fs::create_directory(ro);
  // root ignores permissions: a read-only tmpfs instead (where root may mount), else chmod.
  bool mounted = false;
  if (::geteuid() == 0) mounted = test::run_command("mount -t tmpfs -o ro,size=1m tmpfs " + ro).exit_code == 0;
  if (!mounted) fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  const auto r = test::run_command(jk("-q generate " + scene + " -o " + ro + "/run.h5"));
  if (mounted) test::run_command("umount " + ro);
  fs::permissions(ro, fs::perms::owner_all);
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(ro));
}

TEST_CASE("disk full (file size limit): exit 2, no temporary, --resume continues from the last stored state",
          "[engine][cli]") {
  test::TempDir dir;
  const std::string ref = make_run(dir, "ref.h5");
  const std::string scene = dir.file("tiny.toml"), out = dir.file("run.h5");
  // A limit a little above the file with one state: the first state is stored, a later one not.
  const auto one_state = fs::file_size(ref);  // 3 states; the limit leaves room for fewer
  const std::string limit = std::to_string(one_state * 2 / 3 / 1024 + 1);
  auto r = test::run_command("bash -c \"trap '' XFSZ; ulimit -f " + limit + "; " +
                             jk("-q generate " + scene + " -o " + out) + "\"");
  INFO("limit " << limit << " KiB: " << r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(out));
  CHECK_THAT(r.output, Catch::Contains("--resume"));
  CHECK(temporaries(out) == 0);
  const std::size_t kept = core::RunReader(out).n_states();
  CHECK(kept >= 1);
  CHECK(kept < 3);
  r = test::run_command(jk("-q generate --resume " + out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  core::RunReader a(out), b(ref);
  REQUIRE(a.n_states() == b.n_states());
  for (std::size_t k = 0; k < a.n_states(); ++k) CHECK(a.read_state(k).packing.x == b.read_state(k).packing.x);
}

TEST_CASE("disk full (a full tmpfs): exit 2 and the run stays readable", "[engine][cli]") {
  if (::geteuid() != 0) return;  // needs mount; the file size limit case above runs everywhere
  test::TempDir dir;
  const std::string mnt = dir.file("small");
  fs::create_directory(mnt);
  if (test::run_command("mount -t tmpfs -o size=64k tmpfs " + mnt).exit_code != 0) return;
  const std::string scene = dir.file("big.toml");
  test::write_text(scene, "[system]\nn_particles = 400\nseed = 3\n[protocol]\nfirst_mean_overlap = 1e-5\n"
                          "target_mean_overlap = 1e-3\nstates_per_decade = 4\n");
  const auto r = test::run_command(jk("-q generate " + scene + " -o " + mnt + "/run.h5"));
  const int stale = temporaries(mnt + "/run.h5");
  const bool readable = [&] {
    try {
      core::RunReader rr(mnt + "/run.h5");
      for (std::size_t k = 0; k < rr.n_states(); ++k) (void)rr.read_state(k);
      return true;
    } catch (const std::exception&) {
      return !fs::exists(mnt + "/run.h5");  // nothing stored at all is fine too
    }
  }();
  test::run_command("umount " + mnt);
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("No space left on device"));
  CHECK(stale == 0);
  CHECK(readable);
}

TEST_CASE("a second writer exits 2 at once naming the holder; the first finishes with all states",
          "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), out = dir.file("run.h5");
  test::write_text(scene, "[system]\nn_particles = 150\nseed = 3\n[protocol]\nfirst_mean_overlap = 1e-5\n"
                          "target_mean_overlap = 1e-3\nstates_per_decade = 2\n");
  const std::string log = dir.file("log.txt");
  const auto r = test::run_command(
      "(" + jk("-q generate " + scene + " -o " + out) + " > " + log + " 2>&1 & pid=$!; " +
      "for i in $(seq 1000); do [ -e " + out + ".lock ] && break; sleep 0.01; done; " +
      jk("-q generate " + scene + " -o " + out + " --force") + "; echo second=$?; " +
      jk("-q generate --resume " + out) + "; echo resume=$?; wait $pid; echo first=$?)");
  INFO(r.output << test::read_text(log));
  CHECK_THAT(r.output, Catch::Contains("second=2"));
  CHECK_THAT(r.output, Catch::Contains("resume=2"));
  CHECK_THAT(r.output, Catch::Contains("first=0"));
  CHECK_THAT(r.output, Catch::Contains("another writer"));
  CHECK_THAT(r.output, Catch::Contains("pid "));
  CHECK(core::RunReader(out).n_states() == 5);
  CHECK_FALSE(fs::exists(out + ".lock"));
}

TEST_CASE("a reader beside a writer never breaks it", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), out = dir.file("run.h5");
  test::write_text(scene, "[system]\nn_particles = 150\nseed = 3\n[protocol]\nfirst_mean_overlap = 1e-5\n"
                          "target_mean_overlap = 1e-3\nstates_per_decade = 2\n");
  // analyze and info read the file over and over while generate appends to it.
  const auto r = test::run_command(
      jk("-q generate " + scene + " -o " + out) + " > " + dir.file("log") + " 2>&1 & pid=$!; bad=0; " +
      "while kill -0 $pid 2>/dev/null; do if [ -e " + out + " ]; then " +
      jk("-q analyze " + out + " --all --json " + dir.file("a.json")) + " > /dev/null 2>&1; rc=$?; " +
      "if [ $rc -ne 0 ] && [ $rc -ne 2 ]; then bad=1; fi; fi; done; wait $pid; echo first=$? bad=$bad");
  INFO(r.output << test::read_text(dir.file("log")));
  CHECK_THAT(r.output, Catch::Contains("first=0"));
  CHECK_THAT(r.output, Catch::Contains("bad=0"));
  core::RunReader reader(out);
  CHECK(reader.n_states() == 5);
  for (std::size_t k = 0; k < reader.n_states(); ++k) CHECK_NOTHROW(reader.read_state(k));
  CHECK_FALSE(core::has_group(out, "/analysis"));
  const auto again = test::run_command(jk("-q analyze " + out + " --all"));
  CHECK(again.exit_code == 0);
}

TEST_CASE("a corrupted state is refused with exit 2 naming the dataset", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  // Every dataset jamkit writes carries Fletcher-32.
  auto p = test::run_command(py("import h5py,sys; f=h5py.File(sys.argv[1]); s=f['states/1']; "
                                "assert s['x'].fletcher32 and s['contacts/fn'].fletcher32; print('ok')") + " " + run);
  INFO(p.output);
  CHECK(p.exit_code == 0);
  // Flip one byte inside the stored x of state 1.
  const auto x = core::RunReader(run).read_state(1).packing.x;
  std::string bytes = test::read_text(run);
  const std::string pattern(reinterpret_cast<const char*>(x.data()), x.size() * sizeof(double));
  const auto at = bytes.find(pattern);
  REQUIRE(at != std::string::npos);
  bytes[at + pattern.size() / 2] ^= 0x10;
  test::write_text(run, bytes);
  for (const std::string cmd : {"info " + run, "analyze " + run + " --state 1", "analyze " + run + " --all",
                                "rigidity " + run + " --state 1"}) {
    const auto r = test::run_command(jk("-q " + cmd));
    INFO(cmd << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("/states/1/x"));
    CHECK_THAT(r.output, Catch::Contains("checksum"));
  }
  // The other states are still read.
  CHECK(test::run_command(jk("-q analyze " + run + " --state 0")).exit_code == 0);
}

TEST_CASE("generate --resume verifies the stored scene, the seed and the grid state", "[engine][cli]") {
  test::TempDir dir;
  const std::string run = make_run(dir);
  const std::string scene = dir.file("tiny.toml");
  // A copy of the finished run with its last state removed: --resume would store it again.
  auto variant = [&](const std::string& name, const std::string& edit) {
    const std::string p = dir.file(name);
    fs::copy_file(run, p, fs::copy_options::overwrite_existing);
    const auto r = test::run_command(py("import h5py,sys,numpy as np; f=h5py.File(sys.argv[1],'r+'); del f['states/2']; " +
                                        edit) + " " + p);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return p;
  };
  struct Case {
    const char* name;
    std::string edit, expect;
  };
  const std::vector<Case> cases = {
      {"no_scene.h5", "del f.attrs['scene']", "/@scene"},
      {"int_scene.h5", "f.attrs['scene']=np.int64(3)", "/@scene"},
      // Strings of a run file are fixed-length (docs/run-file.md): h5py reads and writes them as bytes.
      {"edited_scene.h5",
       "f.attrs['scene']=np.bytes_(f.attrs['scene'].replace(b'n_particles = 64',b'n_particles = 80'))", "/@scene"},
      {"edited_friction.h5", "f.attrs['scene']=np.bytes_(f.attrs['scene']+b'[contact]\\nfriction = 0.2\\n')",
       "/@scene"},
      // The same scene as a str: a variable-length string, refused unread in a format-2 file.
      {"vlen_scene.h5", "f.attrs['scene']=f.attrs['scene'].decode()", "/@scene = variable-length string"},
      {"seed.h5", "f.attrs['seed']=np.int64(7)", "/@seed"},
      {"grid_dup.h5", "f['states/1'].attrs['grid_index']=f['states/0'].attrs['grid_index']", "grid_index"},
      {"grid_back.h5", "f['states/1'].attrs['grid_index']=f['states/1'].attrs['grid_index']-1.0", "grid_index"},
      {"grid_ahead.h5", "f['states/1'].attrs['grid_index']=f['states/1'].attrs['grid_index']+1.0", "grid_index"},
      {"grid_nan.h5", "f['states/1'].attrs['grid_index']=float('nan')", "grid_index"},
      {"grid_half.h5", "f['states/1'].attrs['grid_index']=0.5+f['states/1'].attrs['grid_index']", "grid_index"},
  };
  for (const auto& c : cases) {
    const std::string p = variant(c.name, c.edit);
    const std::string before = test::read_text(p);
    const auto r = test::run_command(jk("-q generate --resume " + p));
    INFO(c.name << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(c.expect));
    CHECK(test::read_text(p) == before);
  }
  // A bare HDF5 file is not a run to continue.
  REQUIRE(test::run_command(py("import h5py,sys; h5py.File(sys.argv[1],'w')") + " " + dir.file("bare.h5")).exit_code == 0);
  auto r = test::run_command(jk("-q generate --resume " + dir.file("bare.h5")));
  CHECK(r.exit_code == 2);
  CHECK(core::RunReader(dir.file("bare.h5")).n_states() == 0);

  // An intact copy continues, with the scene given or not; a different scene given is refused.
  const std::string ok = variant("ok.h5", "pass");
  const std::string other = dir.file("other.toml");
  test::write_text(other, std::string(kTiny) + "[contact]\nfriction = 0.3\n");
  r = test::run_command(jk("-q generate " + other + " --resume " + ok));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("contact.friction = 0.3"));
  r = test::run_command(jk("-q generate " + scene + " --resume " + ok));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(core::RunReader(ok).n_states() == 3);
  CHECK(core::RunReader(ok).read_state(2).packing.x == core::RunReader(run).read_state(2).packing.x);
  // A run written before jamkit stored scene_digest still resumes.
  const std::string old = variant("old.h5", "[f['states'][k].attrs.__delitem__('scene_digest') for k in f['states']]");
  r = test::run_command(jk("-q generate --resume " + old));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(core::RunReader(old).n_states() == 3);
}
