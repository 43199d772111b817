// VTK export: net contact loads by hand, files parsed back (xml.etree) against the packing.
#include <catch2/catch.hpp>

#include <cmath>

#include "helpers.hpp"
#include "jamkit/core/error.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/core/net_loads.hpp"
#include "vtk.hpp"

using namespace jamkit;

namespace {

// Three disks in a 10 x 10 box: 0 and 1 side by side, 2 across the x boundary from 0.
core::Packing three_disks() {
  core::Packing p;
  p.box = {10.0, 10.0};
  p.x = {0.5, 2.4, 9.6};
  p.y = {5.0, 5.0, 5.0};
  p.radius = {1.0, 1.0, 1.0};
  p.angle = {0.0, 0.0, 0.0};
  p.vx = {0.1, 0.0, -0.2};
  p.vy = {0.0, 0.3, 0.0};
  p.friction = 0.5;
  p.contacts = {{.i = 0, .j = 1, .fn = 0.1, .ft = 0.02, .overlap = 0.1},
                {.i = 0, .j = 2, .fn = 0.1, .ft = -0.05, .overlap = 0.1}};
  p.update_contact_geometry();
  return p;
}

}  // namespace

TEST_CASE("net contact loads follow the sign convention", "[unit][known-answer]") {
  const core::Packing p = three_disks();
  // Contact 0-1: n = (1, 0), t = z x n = (0, 1). Force on 0: -fn n + ft t = (-0.1, 0.02).
  // Contact 0-2 crosses the boundary: d = 9.6 - 0.5 - 10 = -0.9, n = (-1, 0), t = (0, -1).
  // Force on 0: -0.1 (-1, 0) + (-0.05) (0, -1) = (0.1, 0.05).
  const core::NetLoads l = core::net_contact_loads(p);
  CHECK(l.force[0].x == Approx(-0.1 + 0.1).margin(1e-15));
  CHECK(l.force[0].y == Approx(0.02 + 0.05));
  CHECK(l.force[1].x == Approx(0.1));
  CHECK(l.force[1].y == Approx(-0.02));
  CHECK(l.force[2].x == Approx(-0.1));
  CHECK(l.force[2].y == Approx(-0.05));
  // Torque r * ft on both disks of a contact, same sign.
  CHECK(l.torque[0] == Approx(1.0 * 0.02 + 1.0 * -0.05));
  CHECK(l.torque[1] == Approx(0.02));
  CHECK(l.torque[2] == Approx(-0.05));
  CHECK(l.coordination == std::vector<int>{2, 1, 1});
  // Newton's third law: the net force over all disks vanishes.
  CHECK(l.force[0].x + l.force[1].x + l.force[2].x == Approx(0.0).margin(1e-15));
  CHECK(l.force[0].y + l.force[1].y + l.force[2].y == Approx(0.0).margin(1e-15));
}

TEST_CASE("VTK series is well-formed XML with the packing's values", "[unit]") {
  test::TempDir dir;
  const core::Packing p = three_disks();
  // A run file with the same packing twice (two <xi_n>), so the checker reads the run.
  const std::string run = dir.file("run.h5");
  auto w = core::RunWriter::create(run, "[contact]\nfriction = 0.5\n", core::Provenance::current(1));
  core::StateInfo info;
  info.mean_overlap = 1e-3, info.packing_fraction = 0.1, info.max_residual = 0.0, info.tol = 1e-8;
  w.append_state(p, info);
  info.mean_overlap = 2e-3;
  w.append_state(p, info);

  apps::VtkSeriesWriter vtk(dir.file("vtk"), {});
  const auto files = vtk.add(0, p, 1e-3);
  vtk.add(1, p, 2e-3);
  const apps::VtkReport rep = vtk.finish();
  CHECK(files.n_disks == 3);
  CHECK(files.n_contacts == 2);
  CHECK(files.has_eta);
  CHECK(rep.n_states == 2);
  CHECK(rep.time_is_mean_overlap);
  CHECK(rep.bytes_written > 0);
  const std::string disks = test::read_text(files.disks);
  CHECK_THAT(disks, Catch::Contains("NumberOfPoints=\"3\""));
  CHECK_THAT(test::read_text(files.contacts), Catch::Contains("NumberOfLines=\"2\""));

  const auto r = test::run_command(std::string(JAMKIT_PYTHON) + " " + JAMKIT_SOURCE_DIR +
                                   "/tests/python/check_vtk.py " + dir.file("vtk") + " " + run + " 0.5");
  INFO(r.output);
  CHECK(r.exit_code == 0);
}

TEST_CASE("VTK times fall back to the state index and frictionless files have no eta", "[unit]") {
  test::TempDir dir;
  core::Packing p = three_disks();
  p.friction = 0.0;
  apps::VtkSeriesWriter vtk(dir.file("vtk"), {});
  const auto files = vtk.add(0, p, 0.0);  // <xi_n> = 0: not an increasing time
  vtk.add(1, p, 0.0);
  const apps::VtkReport rep = vtk.finish();
  CHECK_FALSE(files.has_eta);
  CHECK_FALSE(rep.time_is_mean_overlap);
  const std::string pvd = test::read_text(rep.pvd);
  CHECK_THAT(pvd, Catch::Contains("timestep=\"1\" part=\"1\" file=\"state_1_contacts.vtp\""));
  CHECK_THAT(test::read_text(files.contacts), !Catch::Contains("Name=\"eta\""));
  CHECK_THROWS_AS(apps::VtkSeriesWriter(dir.file("vtk"), {.friction = -1.0}), core::InputError);
}
