// `jamkit export lammps` / `jamkit import lammps` end to end (docs/lammps.md, "Running a jamkit
// scene on LAMMPS"): a small scene exported, run with `mpirun -np 2 lmp`, imported, and checked
// with jamkit's own computations: the grid of <xi_n>, force and torque balance from the
// imported contacts, the analysis, the start identical to the engine's placement. And the bad
// inputs: exit 2 naming file and field, nothing written.
// The LAMMPS case exits with kSkipCode (CTest SKIP_RETURN_CODE) when `lmp` or `mpirun` is absent.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/placement.hpp"
#include "jamkit/engine/protocol.hpp"

using namespace jamkit;
namespace fs = std::filesystem;

namespace {

constexpr int kSkipCode = 77;

// N = 300, the first state anywhere in [1e-3 / window, 3e-3], then the grid to 1e-2 at 2 per
// decade: 3 states, ~40k MD steps (40 s on this 2-core machine shared with other jobs).
const char* const kScene = R"([system]
n_particles = 300
initial_packing_fraction = 0.5
seed = 3

[contact]
friction = 0.5

[protocol]
relaxer = "damped"
tol = 1e-4
first_mean_overlap = 1e-3
first_state_max_overlap = 3e-3
target_mean_overlap = 1e-2
states_per_decade = 2
)";

bool have_lammps() {
  return test::run_command("command -v lmp && command -v mpirun").exit_code == 0;
}

// Force and torque residuals of a stored state recomputed here from its contacts alone
// (docs/run-file.md: the force on i is -fn n + ft t, on j the opposite, torque r ft on each).
std::pair<double, double> residuals(const core::Packing& p) {
  const std::size_t n = p.size();
  std::vector<double> fx(n, 0.0), fy(n, 0.0), tq(n, 0.0);
  double sum_fn = 0.0;
  for (const auto& c : p.contacts) {
    const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
    const core::Vec2 d = p.box.minimum_image(p.x[j] - p.x[i], p.y[j] - p.y[i]);
    const double len = std::hypot(d.x, d.y), nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;
    const double gx = -c.fn * nx + c.ft * tx, gy = -c.fn * ny + c.ft * ty;
    fx[i] += gx, fy[i] += gy, fx[j] -= gx, fy[j] -= gy;
    tq[i] += p.radius[i] * c.ft, tq[j] += p.radius[j] * c.ft;
    sum_fn += c.fn;
  }
  const double mean_fn = sum_fn / static_cast<double>(p.contacts.size());
  double f = 0.0, t = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    f = std::max(f, std::hypot(fx[k], fy[k]));
    t = std::max(t, std::abs(tq[k]) / p.radius[k]);
  }
  return {f / mean_fn, t / mean_fn};
}

}  // namespace

TEST_CASE("export lammps refuses what LAMMPS cannot honour, writing nothing", "[cli]") {
  test::TempDir dir;
  const std::string fire = dir.file("fire.toml");
  test::write_text(fire, "[system]\nn_particles = 300\n");
  auto r = test::run_jamkit("export lammps " + fire + " -o " + dir.file("out"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("protocol.relaxer") != std::string::npos);
  CHECK(r.output.find("fire") != std::string::npos);
  CHECK(!fs::exists(dir.file("out")));

  const std::string from = dir.file("from.toml");
  test::write_text(from, "[protocol]\nrelaxer = \"damped\"\n[start]\nfrom = \"x.data\"\n");
  r = test::run_jamkit("export lammps " + from + " -o " + dir.file("out"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("from.toml:4: start.from") != std::string::npos);
  CHECK(!fs::exists(dir.file("out")));

  // A non-empty directory is never written into.
  const std::string ok = dir.file("ok.toml");
  test::write_text(ok, kScene);
  fs::create_directory(dir.file("full"));
  test::write_text(dir.file("full/log.lammps"), "LAMMPS (29 Sep 2021)\n");
  r = test::run_jamkit("export lammps " + ok + " -o " + dir.file("full"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("not empty") != std::string::npos);
  CHECK(!fs::exists(dir.file("full/in.jamkit")));
}

TEST_CASE("export lammps: init.data is the engine's own random placement, bit for bit", "[cli]") {
  test::TempDir dir;
  const std::string scene_path = dir.file("s.toml");
  test::write_text(scene_path, kScene);
  auto r = test::run_jamkit("export lammps " + scene_path + " -o " + dir.file("out"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* f : {"in.jamkit", "init.data", "README", "scene.toml"}) CHECK(fs::exists(dir.file(std::string("out/") + f)));
  CHECK(test::read_text(dir.file("out/scene.toml")) == kScene);
  const core::Scene scene = core::load_scene(scene_path);
  const core::Packing want = engine::GenerateStart::from_scene(scene).packing;  // what generate starts from
  const core::Packing got = core::read_lammps_data(dir.file("out/init.data"));
  REQUIRE(got.size() == want.size());
  CHECK(got.box.lx == want.box.lx);
  CHECK(got.box.ly == want.box.ly);
  std::size_t same = 0;
  for (std::size_t k = 0; k < want.size(); ++k)
    same += got.x[k] == want.x[k] && got.y[k] == want.y[k] && got.radius[k] == want.radius[k];
  CHECK(same == want.size());
}

TEST_CASE("import lammps: bad directories exit 2 naming the file, nothing written", "[cli]") {
  test::TempDir dir;
  const std::string scene_path = dir.file("s.toml");
  test::write_text(scene_path, kScene);
  REQUIRE(test::run_jamkit("export lammps " + scene_path + " -o " + dir.file("out")).exit_code == 0);
  auto r = test::run_jamkit("import lammps " + dir.file("out") + " -o " + dir.file("run.h5"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("log.lammps") != std::string::npos);
  CHECK(!fs::exists(dir.file("run.h5")));

  test::write_text(dir.file("out/log.lammps"), "not a log\n");
  r = test::run_jamkit("import lammps " + dir.file("out") + " -o " + dir.file("run.h5"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("log.lammps:1: LAMMPS version") != std::string::npos);
  CHECK(!fs::exists(dir.file("run.h5")));
}

TEST_CASE("export a scene, run it on LAMMPS with 2 MPI ranks, import every state", "[cli]") {
  if (!have_lammps()) {
    std::puts("SKIP: lmp or mpirun not found (apt-get install lammps openmpi-bin)");
    std::exit(kSkipCode);
  }
  test::TempDir dir;
  const std::string scene_path = dir.file("s.toml");
  test::write_text(scene_path, kScene);
  const std::string out = dir.file("lmp");
  auto r = test::run_jamkit("export lammps " + scene_path + " -o " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_command("cd " + out + " && OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np 2 lmp -in in.jamkit -screen none");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_text(out + "/end.txt").find("end target_reached") == 0);

  const std::string run = dir.file("run.h5");
  r = test::run_jamkit("import lammps " + out + " -o " + run);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  const core::Scene scene = core::load_scene(scene_path);
  const auto& pr = scene.protocol;
  const double window = std::pow(10.0, 0.25 / pr.states_per_decade);
  core::RunReader rd(run);
  CHECK(rd.scene_text() == kScene);
  REQUIRE(rd.n_states() >= 2);
  double last_grid = -1.0;
  for (std::size_t k = 0; k < rd.n_states(); ++k) {
    const core::StoredState s = rd.read_state(k);
    INFO("state " << k);
    REQUIRE(s.info.extra.count("grid_index"));
    const double gi = s.info.extra.at("grid_index");
    CHECK(gi > last_grid);
    last_grid = gi;
    // <xi_n> from the positions, on the scene's grid (docs/engine.md, Protocol 3): the first
    // state anywhere in [first / window, first_state_max_overlap], the others within a
    // quarter grid spacing.
    const double xi = s.packing.mean_overlap();
    const double g = pr.first_mean_overlap * std::pow(10.0, gi / pr.states_per_decade);
    CHECK(xi >= g / window);
    CHECK(xi <= (k == 0 ? std::max(g * window, pr.first_state_max_overlap) : g * window));
    CHECK(s.info.termination == "converged");
    CHECK(s.info.wall_s >= 0.0);
    CHECK(s.info.extra.at("lammps_ranks") == 2.0);
    const auto [fres, tres] = residuals(s.packing);
    CHECK(fres <= pr.tol);
    CHECK(tres <= pr.tol);
    CHECK(s.info.max_residual == Approx(fres).epsilon(1e-6));
    CHECK(s.packing.friction == 0.5);
  }
  CHECK(last_grid == static_cast<double>(engine::expected_states(scene) - 1));

  // It analyses like a jamkit run.
  r = test::run_jamkit("analyze " + run + " --all --json " + dir.file("a.json"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto a = nlohmann::json::parse(test::read_text(dir.file("a.json")));
  REQUIRE(a["states"].size() == rd.n_states());
  for (const auto& st : a["states"]) {
    CHECK(st["z"].get<double>() > 3.0);
    CHECK(st["friction"].get<double>() == 0.5);
  }
  r = test::run_jamkit("info " + run);
  INFO(r.output);
  CHECK(r.exit_code == 0);

  // A state LAMMPS was writing when it stopped (dumps, no record): reported, skipped, the others kept.
  const std::size_t n = rd.n_states();
  fs::copy_file(out + "/state-0.atoms", out + "/state-" + std::to_string(n) + ".atoms");
  test::write_text(out + "/state-" + std::to_string(n) + ".contacts", "ITEM: TIMESTEP\n");
  r = test::run_jamkit("import lammps " + out + " -o " + dir.file("run2.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("state-" + std::to_string(n) + ": incomplete") != std::string::npos);
  CHECK(core::RunReader(dir.file("run2.h5")).n_states() == n);

  // A recorded state whose dump is truncated: exit 2 naming the file; nothing written.
  const std::string c1 = out + "/state-1.contacts";
  const std::string text = test::read_text(c1);
  test::write_text(c1, text.substr(0, text.size() / 2));
  r = test::run_jamkit("import lammps " + out + " -o " + dir.file("run3.h5"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("state-1.contacts") != std::string::npos);
  CHECK(!fs::exists(dir.file("run3.h5")));
  std::size_t leftovers = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) leftovers += e.path().filename().string().rfind(".run3", 0) == 0;
  CHECK(leftovers == 0);
  // An existing run file is not replaced without --force.
  r = test::run_jamkit("import lammps " + out + " -o " + run);
  CHECK(r.exit_code == 2);
}

TEST_CASE("export and import have --help and refuse other engines", "[cli]") {
  for (const char* sub : {"export", "import"}) {
    INFO(sub);
    auto r = test::run_jamkit(std::string(sub) + " --help");
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("lammps"));
    r = test::run_jamkit(std::string(sub) + " gromacs x -o y");
    CHECK(r.exit_code == 2);
  }
}
