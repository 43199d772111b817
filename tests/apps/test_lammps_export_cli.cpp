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
#include <fstream>
#include <sstream>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "jamkit/core/lammps_data.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/scene.hpp"
#include "jamkit/engine/placement.hpp"
#include "jamkit/engine/protocol.hpp"
#include "jamkit/engine/relax.hpp"
#include "jamkit/engine/simulation.hpp"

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

// A jammed start for start.from: N = 300 (kScene's system), FIRE to tol 1e-6, one state at
// <xi_n> = 7e-4, below the first grid value 1e-3 of from_scene() (a second or two). Made
// frictionless it has no tangential forces, so it is balanced with friction too and both
// engines start from the same state (LAMMPS cannot take the springs of a frictional start).
std::string start_scene(double mu) {
  return fmt::format("[system]\nn_particles = 300\nseed = 3\n\n[contact]\nfriction = {}\n\n[protocol]\ntol = 1e-6\n"
                     "first_mean_overlap = 7e-4\ntarget_mean_overlap = 7e-4\nstates_per_decade = 2\n",
                     mu);
}

// The damped scene above jamming from a start: states at 1e-3 and 10^-2.5, no first-state window.
std::string from_scene(const std::string& start) {
  return "[contact]\nfriction = 0.5\n\n[protocol]\nrelaxer = \"damped\"\ntol = 1e-4\nfirst_mean_overlap = 1e-3\n"
         "target_mean_overlap = 3e-3\nstates_per_decade = 2\n\n[start]\nfrom = \"" +
         start + "\"\n";
}

// jamkit generate of kStartScene into DIR/start.h5; its stored state.
core::StoredState make_start(const test::TempDir& dir, double mu) {
  test::write_text(dir.file("start.toml"), start_scene(mu));
  auto r = test::run_jamkit("generate " + dir.file("start.toml") + " -o " + dir.file("start.h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  core::RunReader rd(dir.file("start.h5"));
  REQUIRE(rd.n_states() == 1);
  return rd.read_state(0);
}

// Positions, radii, box and velocities identical, bit for bit.
void check_same_packing(const core::Packing& got, const core::Packing& want, bool spins) {
  REQUIRE(got.size() == want.size());
  CHECK(got.box.lx == want.box.lx);
  CHECK(got.box.ly == want.box.ly);
  CHECK(got.x == want.x);
  CHECK(got.y == want.y);
  CHECK(got.radius == want.radius);
  CHECK(got.vx == want.vx);
  CHECK(got.vy == want.vy);
  if (spins) CHECK(got.omega == want.omega);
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

TEST_CASE("export lammps from start.from: init.data is the start's packing, bit for bit", "[cli]") {
  test::TempDir dir;
  const core::StoredState start = make_start(dir, 0.5);
  REQUIRE(start.packing.vx.size() == start.packing.size());

  // A jamkit run's state: positions, radii, box, velocities and spins as the engine starts from.
  test::write_text(dir.file("h5.toml"), from_scene(dir.file("start.h5")));
  auto r = test::run_jamkit("export lammps " + dir.file("h5.toml") + " -o " + dir.file("h5"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::size_t with_ft = 0;
  for (const auto& c : start.packing.contacts) with_ft += c.ft != 0.0;
  REQUIRE(with_ft > 0);
  // The start's tangential forces cannot go into a data file: said, not hidden.
  CHECK(r.output.find(fmt::format("has {} contacts with a tangential force", with_ft)) != std::string::npos);
  CHECK(r.output.find("300 disks, 2 grid states") != std::string::npos);
  const core::Packing from_h5 = core::read_lammps_data(dir.file("h5/init.data"));
  check_same_packing(from_h5, start.packing, true);
  const core::Packing engine_start = engine::GenerateStart::from_scene(core::load_scene(dir.file("h5.toml"))).packing;
  check_same_packing(from_h5, engine_start, true);
  // The script relaxes the start first and continues the grid from a jammed one.
  const std::string script = test::read_text(dir.file("h5/in.jamkit"));
  const auto relax = script.find("# ---- relax the start");
  REQUIRE(relax != std::string::npos);
  CHECK(relax < script.find("label           compress"));
  CHECK(script.find("jump SELF skipgrid") != std::string::npos);

  // A LAMMPS data file (box not at the origin, a Velocities section): what jamkit reads of it.
  std::string data = "hand-made start\n\n300 atoms\n1 atom types\n\n";
  const core::Packing& sp = start.packing;
  data += fmt::format("-3 {:.17g} xlo xhi\n-2 {:.17g} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n", sp.box.lx - 3.0,
                      sp.box.ly - 2.0);
  for (std::size_t k = 0; k < sp.size(); ++k)
    data += fmt::format("{} 1 {:.17g} 1 {:.17g} {:.17g} 0\n", k + 1, 2.0 * sp.radius[k], sp.x[k] - 3.0, sp.y[k] - 2.0);
  data += "\nVelocities\n\n";
  for (std::size_t k = 0; k < sp.size(); ++k) data += fmt::format("{} {} -0.5 0 0 0 0.25\n", k + 1, 1e-3 * static_cast<double>(k));
  test::write_text(dir.file("start.data"), data);
  test::write_text(dir.file("data.toml"), from_scene(dir.file("start.data")));
  r = test::run_jamkit("export lammps " + dir.file("data.toml") + " -o " + dir.file("data"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("tangential force") == std::string::npos);  // a data file has no springs to lose
  const core::Packing want = core::read_lammps_data(dir.file("start.data"));
  check_same_packing(core::read_lammps_data(dir.file("data/init.data")), want, true);
  CHECK(core::read_lammps_data(dir.file("data/init.data")).vx[7] == 1e-3 * 7.0);
  CHECK(core::read_lammps_data(dir.file("data/init.data")).omega[7] == 0.25);
  CHECK(test::read_text(dir.file("data/init.data")).find("start.from = " + dir.file("start.data")) != std::string::npos);
}

TEST_CASE("export lammps: an unreadable start.from is exit 2 naming the file, nothing written", "[cli]") {
  test::TempDir dir;
  test::write_text(dir.file("junk.data"), "not a data file\n\n3 atoms\n");
  test::write_text(dir.file("junk.h5"), "not an HDF5 file\n");
  // a missing data file, a data file that is not one, an .h5 that is not HDF5
  for (const char* start : {"nowhere.data", "junk.data", "junk.h5"}) {
    const std::string scene = dir.file(std::string(start) + ".toml");
    test::write_text(scene, from_scene(dir.file(start)));
    const auto r = test::run_jamkit("export lammps " + scene + " -o " + dir.file("out"));
    INFO(start << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(dir.file(start)) != std::string::npos);
    CHECK(!fs::exists(dir.file("out")));
  }
  for (const auto& e : fs::directory_iterator(dir.path())) CHECK(e.path().filename().string().rfind(".out", 0) != 0);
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

namespace {

// Exits with the skip code (CTest: skipped) when LAMMPS or mpirun is absent.
void skip_without_lammps() {
  if (have_lammps()) return;
  std::puts("SKIP: lmp or mpirun not found (apt-get install lammps openmpi-bin)");
  std::exit(kSkipCode);
}

// jamkit export lammps SCENE -o OUT, then the script on LAMMPS with 2 MPI ranks.
void export_and_run(const std::string& scene_path, const std::string& out) {
  auto r = test::run_jamkit("export lammps " + scene_path + " -o " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = test::run_command("cd " + out + " && OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np 2 lmp -in in.jamkit -screen none");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

}  // namespace

TEST_CASE("export a scene, run it on LAMMPS with 2 MPI ranks, import every state", "[cli]") {
  skip_without_lammps();
  test::TempDir dir;
  const std::string scene_path = dir.file("s.toml");
  test::write_text(scene_path, kScene);
  const std::string out = dir.file("lmp");
  export_and_run(scene_path, out);
  test::CommandResult r;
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

TEST_CASE("export from a jammed start, run it on LAMMPS with 2 MPI ranks: the grid continues from the start", "[cli]") {
  skip_without_lammps();
  test::TempDir dir;
  const core::StoredState start = make_start(dir, 0.0);
  for (const auto& c : start.packing.contacts) REQUIRE(c.ft == 0.0);
  const double phi0 = start.packing.packing_fraction();
  const std::string scene_path = dir.file("s.toml");
  test::write_text(scene_path, from_scene(dir.file("start.h5")));
  const std::string out = dir.file("lmp");
  export_and_run(scene_path, out);
  test::CommandResult r;
  CHECK(test::read_text(out + "/end.txt").find("end target_reached states 2") == 0);
  // Progress of every relaxation in the log: its residuals and <xi_n> (thermo), the start's first.
  const std::string log = test::read_text(out + "/log.lammps");
  const auto head = log.find("Step v_res v_tres v_ximean v_z");
  REQUIRE(head != std::string::npos);
  std::istringstream first_row(log.substr(log.find('\n', head) + 1));
  double step0 = -1, res0 = -1, tres0 = -1, xi0 = -1;
  first_row >> step0 >> res0 >> tres0 >> xi0;
  CHECK(step0 == 0.0);
  CHECK(res0 < 1e-4);  // the start is balanced: frictionless, relaxed to 1e-6
  CHECK(xi0 == Approx(start.packing.mean_overlap()).epsilon(1e-6));  // thermo prints 8 digits
  const std::string run = dir.file("run.h5");
  r = test::run_jamkit("import lammps " + out + " -o " + run);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  // jamkit's engine on the same scene and start.
  const std::string own = dir.file("own.h5");
  r = test::run_jamkit("generate " + scene_path + " -o " + own);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  const core::Scene scene = core::load_scene(scene_path);
  const auto& pr = scene.protocol;
  const double window = std::pow(10.0, 0.25 / pr.states_per_decade);
  core::RunReader rd(run), ro(own);
  REQUIRE(rd.n_states() == 2);
  REQUIRE(ro.n_states() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    INFO("state " << k);
    const core::StoredState s = rd.read_state(k), o = ro.read_state(k);
    CHECK(s.info.extra.at("grid_index") == static_cast<double>(k));
    CHECK(o.info.extra.at("grid_index") == static_cast<double>(k));
    const double g = pr.first_mean_overlap * std::pow(10.0, static_cast<double>(k) / pr.states_per_decade);
    const double xi = s.packing.mean_overlap();
    CHECK(xi >= g / window);
    CHECK(xi <= g * window);
    CHECK(s.info.termination == "converged");
    const auto [fres, tres] = residuals(s.packing);
    CHECK(fres <= pr.tol);
    CHECK(tres <= pr.tol);
    // Both engines step up from the jammed start along <xi_n> ~ (phi - phi_J): the same packing
    // fraction to well within one coarse step (0.02, what an unjammed start would take first).
    CHECK(std::abs(s.info.packing_fraction - o.info.packing_fraction) < 1e-3);
    if (k == 0) {
      CHECK(s.info.packing_fraction - phi0 > 0.0);
      CHECK(s.info.packing_fraction - phi0 < 2e-3);
      CHECK(s.info.extra.at("relaxations") <= 6.0);
    }
  }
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

namespace {

// |F . t| of force (fx, fy) on disk 1 with disk 2 at (x2, y2) from disk 1 at the origin.
double tangential_part(double fx, double fy, double x2, double y2) {
  const double len = std::hypot(x2, y2);
  return std::abs(-fx * y2 / len + fy * x2 / len);
}

}  // namespace

TEST_CASE("Hertz tangential history: LAMMPS rescales the whole displacement with the overlap, jamkit's force is "
          "incremental (docs/lammps.md)",
          "[cli][known-answer]") {
  // Two unit disks (R_eff = 1/2, kn = 1, kt = 1/2, no damping, mu large), both moved at
  // prescribed velocities: disk 2 slides tangentially by delta = 1e-4 at overlap xi1 = 0.01,
  // then moves straight in to xi2 = 0.02 without tangential motion.
  // Incremental (jamkit): every increment is kt sqrt(xi R_eff) w_t dt, so ft = kt sqrt(xi1 R_eff)
  // delta and stays there while only the overlap changes.
  // Total form (LAMMPS gran/hertz/history): ft = kt sqrt(xi R_eff) * displacement, so it grows
  // by sqrt(xi2 / xi1) = sqrt(2) with the overlap.
  const double kt = 0.5, reff = 0.5, xi1 = 0.01, xi2 = 0.02, delta = 1e-4;
  const double ft1 = kt * std::sqrt(xi1 * reff) * delta, ft2_total = kt * std::sqrt(xi2 * reff) * delta;

  // jamkit: infinite masses (inverse mass and inertia 0) keep the prescribed velocities.
  {
    core::Packing p;
    p.box = {30.0, 30.0};
    p.x = {10.0, 12.0 - xi1};
    p.y = {10.0, 10.0};
    p.radius = {1.0, 1.0};
    p.vx = {0.0, 0.0};
    p.vy = {0.0, 1e-4};
    core::ContactParams c;
    c.law = core::ContactLaw::hertz;
    c.kn = 1.0;
    c.kt_over_kn = kt;
    c.friction = 100.0;
    c.damping_normal = 0.0;
    c.damping_tangential = 0.0;
    engine::Simulation s(p, c);
    for (std::size_t k = 0; k < 2; ++k) s.inv_mass[k] = 0.0, s.inv_inertia[k] = 0.0;
    s.compute_forces(0.0);
    engine::run_md(s, 1e-3, 1000);  // delta = 1e-4
    core::Packing a = s.to_packing();
    REQUIRE(a.contacts.size() == 1);
    CHECK(std::abs(a.contacts[0].ft) == Approx(ft1).epsilon(2e-3));
    s.vy[1] = 0.0;
    s.vx[1] = -1.0;
    engine::run_md(s, 1e-3, 10);  // xi 0.01 -> 0.02
    const core::Packing b = s.to_packing();
    REQUIRE(b.contacts.size() == 1);
    CHECK(b.contacts[0].overlap == Approx(xi2).epsilon(1e-6));
    // Unchanged, incremental (to 1%: the normal turns by delta / d while the disks close in by
    // 0.01, a real tangential slip of 0.5% of delta, which LAMMPS integrates too).
    CHECK(std::abs(b.contacts[0].ft) / std::abs(a.contacts[0].ft) == Approx(1.0).epsilon(1e-2));
  }

  if (!have_lammps()) {
    std::puts("SKIP (LAMMPS part): lmp not found (apt-get install lammps)");
    return;
  }
  test::TempDir dir;
  const std::string in = dir.file("in.hertz");
  {
    std::ofstream f(in);
    f << "units lj\ndimension 2\natom_style sphere\natom_modify map array\nboundary p p p\n"
         "region box block -10 10 -10 10 -0.5 0.5\ncreate_box 1 box\n"
         "create_atoms 1 single 0.0 0.0 0.0\ncreate_atoms 1 single 1.99 0.0 0.0\n"
         "set atom * diameter 2.0 density 1.0\ngroup a1 id 1\ngroup a2 id 2\n"
         "pair_style gran/hertz/history 1.0 0.5 0.0 0.0 100.0 0\npair_coeff * *\n"
         "comm_modify vel yes\nneighbor 0.3 bin\ntimestep 0.001\n"
         "fix f1 a1 move linear 0.0 0.0 0.0\nfix f2 a2 move linear 0.0 1.0e-4 0.0\nfix e all enforce2d\n"
         "variable fx1 equal fx[1]\nvariable fy1 equal fy[1]\nvariable x2 equal x[2]\nvariable y2 equal y[2]\n"
         "thermo_style custom step v_fx1\n"
         "run 1000\nprint \"SHEARED $(v_fx1:%.17g) $(v_fy1:%.17g) $(v_x2:%.17g) $(v_y2:%.17g)\"\n"
         "unfix f2\nfix f2 a2 move linear -1.0 0.0 0.0\n"
         "run 10\nprint \"PRESSED $(v_fx1:%.17g) $(v_fy1:%.17g) $(v_x2:%.17g) $(v_y2:%.17g)\"\n";
  }
  const auto r = test::run_command("cd " + dir.path().string() + " && lmp -in in.hertz -log log.lammps -screen none");
  REQUIRE(r.exit_code == 0);
  const std::string log = test::read_text(dir.file("log.lammps"));
  auto values = [&](const std::string& tag) {
    const auto at = log.find("\n" + tag + " ");
    REQUIRE(at != std::string::npos);
    std::istringstream ss(log.substr(at + tag.size() + 2));
    double fx = 0, fy = 0, x2 = 0, y2 = 0;
    ss >> fx >> fy >> x2 >> y2;
    return tangential_part(fx, fy, x2, y2);
  };
  const double lammps_sheared = values("SHEARED"), lammps_pressed = values("PRESSED");
  INFO("LAMMPS ft " << lammps_sheared << " -> " << lammps_pressed);
  CHECK(lammps_sheared == Approx(ft1).epsilon(2e-3));        // the same before the overlap changes
  CHECK(lammps_pressed == Approx(ft2_total).epsilon(1e-2));   // then sqrt(2) times larger
  CHECK(lammps_pressed / lammps_sheared == Approx(std::sqrt(xi2 / xi1)).epsilon(1e-2));
}
