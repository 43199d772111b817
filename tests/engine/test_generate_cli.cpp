// The `jamkit generate` command: exit codes, output readable by h5py, clean interruption.
#include <catch2/catch.hpp>

#include <filesystem>

#include <csignal>
#include <string>
#include <thread>

#include "helpers.hpp"
#include "jamkit/core/run_store.hpp"

using namespace jamkit;

namespace {

const char* kTiny = R"([system]
n_particles = 64
seed = 2
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-4
states_per_decade = 2
)";

std::string jamkit_cmd(const std::string& args) { return std::string(JAMKIT_BINARY) + " " + args; }

}  // namespace

TEST_CASE("jamkit generate writes a run readable by h5py", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("tiny.toml"), out = dir.file("run.h5");
  test::write_text(scene, kTiny);
  const test::CommandResult r = test::run_command(jamkit_cmd("-q generate " + scene + " -o " + out));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("3 states") != std::string::npos);
  core::RunReader reader(out);
  CHECK(reader.n_states() == 3);
  const std::string py = std::string(JAMKIT_PYTHON) +
                         " -c \"import h5py,sys; f=h5py.File(sys.argv[1]); s=[f['states'][k] for k in sorted(f['states'], key=int)]; "
                         "xs=[x.attrs['mean_overlap'] for x in s]; assert xs==sorted(xs); "
                         "assert all(x.attrs['max_residual']<=x.attrs['tol'] for x in s); print(len(s))\" " + out;
  const test::CommandResult p = test::run_command(py);
  INFO(p.output);
  CHECK(p.exit_code == 0);
  CHECK(p.output.find("3") != std::string::npos);
  // Resuming a finished run adds nothing and succeeds.
  const test::CommandResult again = test::run_command(jamkit_cmd("-q generate --resume " + out));
  INFO(again.output);
  CHECK(again.exit_code == 0);
  CHECK(core::RunReader(out).n_states() == 3);
}

TEST_CASE("jamkit generate rejects bad input with exit code 2", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("tiny.toml");
  test::write_text(scene, kTiny);
  CHECK(test::run_command(jamkit_cmd("generate " + scene)).exit_code == 2);  // no -o
  test::write_text(dir.file("bad.toml"), "[protocol]\ntol = -1\n");
  CHECK(test::run_command(jamkit_cmd("generate " + dir.file("bad.toml") + " -o " + dir.file("x.h5"))).exit_code == 2);
  test::write_text(dir.file("from.toml"), "[start]\nfrom = \"" + dir.file("missing.data") + "\"\n");
  CHECK(test::run_command(jamkit_cmd("generate " + dir.file("from.toml") + " -o " + dir.file("y.h5"))).exit_code == 2);
}

TEST_CASE("SIGTERM stops generate cleanly and --resume finishes the run", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), out = dir.file("run.h5");
  test::write_text(scene, R"([system]
n_particles = 400
seed = 3
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-3
states_per_decade = 4
)");
  const std::string log = dir.file("log.txt");
  // Start in the background, stop it after a moment, and check the exit line and the file.
  const std::string cmd = jamkit_cmd("-q generate " + scene + " -o " + out) + " > " + log + " 2>&1 & pid=$!; sleep 1.5; kill -TERM $pid; wait $pid; echo rc=$?";
  const test::CommandResult r = test::run_command(cmd);
  const std::string text = test::read_text(log);
  INFO(r.output << text);
  // Either it was still running (128 + 15) or it had already finished (0).
  const bool interrupted = r.output.find("rc=143") != std::string::npos;
  CHECK((interrupted || r.output.find("rc=0") != std::string::npos));
  if (interrupted) CHECK(text.find("--resume") != std::string::npos);
  const test::CommandResult res = test::run_command(jamkit_cmd("-q generate --resume " + out));
  INFO(res.output);
  CHECK(res.exit_code == 0);
  core::RunReader reader(out);
  CHECK(reader.n_states() == 9);
}

TEST_CASE("generate is never silent: plain progress lines while searching, 'interrupted' after SIGINT", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), out = dir.file("run.h5"), log = dir.file("err.txt");
  // N = 400: the search for the first jammed state takes thousands of MD steps.
  test::write_text(scene, R"([system]
n_particles = 400
seed = 3
[protocol]
first_mean_overlap = 1e-5
target_mean_overlap = 1e-3
states_per_decade = 4
)");
  // stderr to a file (not a terminal): plain lines, here at every report (interval 0). Once the
  // first line is there, SIGINT; the run must stop saying "interrupted", not "done".
  const std::string cmd = "JAMKIT_PROGRESS_INTERVAL=0 " + jamkit_cmd("generate " + scene + " -o " + out) + " > " +
                          dir.file("out.txt") + " 2> " + log +
                          " & pid=$!; for i in $(seq 600); do grep -q 'searching' " + log +
                          " 2>/dev/null && break; sleep 0.1; done; kill -INT $pid; wait $pid; echo rc=$?";
  const test::CommandResult r = test::run_command(cmd);
  const std::string text = test::read_text(log);
  INFO(r.output << text);
  CHECK(r.output.find("rc=130") != std::string::npos);  // 128 + SIGINT
  // A plain progress line of the search: no terminal control characters, every field named.
  const auto at = text.find("generate: 0/");
  REQUIRE(at != std::string::npos);
  const std::string line = text.substr(at, text.find('\n', at) - at);
  CHECK(line.find("searching for the first jammed state: compression step ") != std::string::npos);
  CHECK(line.find("phi 0.") != std::string::npos);
  CHECK(line.find("<xi_n> ") != std::string::npos);
  CHECK(line.find(" relaxations, ") != std::string::npos);
  CHECK(line.find(" MD steps") != std::string::npos);
  CHECK(line.find(" after ") != std::string::npos);  // elapsed seconds
  CHECK(text.find('\r') == std::string::npos);
  CHECK(text.find("generate: interrupted after") != std::string::npos);
  CHECK(text.find("done in") == std::string::npos);
  CHECK(text.find("--resume") != std::string::npos);
}

TEST_CASE("generate from start.from with a protocol.dt the file's disks refuse: exit 2, no run file left", "[engine][cli]") {
  test::TempDir dir;
  const std::string scene = dir.file("tiny.toml"), run = dir.file("start.h5");
  test::write_text(scene, kTiny);
  const auto made = test::run_jamkit("-q generate " + scene + " -o " + run);
  INFO(made.output);
  REQUIRE(made.exit_code == 0);
  // dt = 100 is far past any stability limit (docs/engine.md, Timestep and stability).
  const std::string from = dir.file("from.toml"), out = dir.file("out.h5");
  test::write_text(from, std::string(kTiny) + "dt = 100\n[start]\nfrom = \"" + run + "\"\n");
  const auto r = test::run_jamkit("generate " + from + " -o " + out);
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("protocol.dt"));
  CHECK_FALSE(std::filesystem::exists(out));  // was: an empty run (0 states) that blocked a rerun
  const auto again = test::run_jamkit("generate " + from + " -o " + out);
  CHECK(again.exit_code == 2);
  CHECK_THAT(again.output, Catch::Contains("protocol.dt"));  // the same refusal, not "exists: use --force"
}
