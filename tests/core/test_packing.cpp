#include <catch2/catch.hpp>

#include "jamkit/core/error.hpp"
#include "jamkit/core/packing.hpp"

using namespace jamkit::core;

TEST_CASE("minimum image picks the nearest periodic copy", "[unit]") {
  const Box b{10.0, 4.0};
  auto d = b.minimum_image(9.0, -3.5);  // nearest copies: -1 in x, +0.5 in y
  CHECK(d.x == Approx(-1.0));
  CHECK(d.y == Approx(0.5));
  d = b.minimum_image(4.9, 1.9);  // already nearest
  CHECK(d.x == Approx(4.9));
  CHECK(d.y == Approx(1.9));
  CHECK(Box::wrap(-1e-18, 10.0) < 10.0);
  CHECK(Box::wrap(-1e-18, 10.0) >= 0.0);
  CHECK(Box::wrap(23.0, 10.0) == Approx(3.0));
}

TEST_CASE("contact geometry across the periodic boundary", "[unit][known-answer]") {
  Packing p;
  p.box = {10.0, 10.0};
  // Two disks of radius 1 at x = 0.1 and x = 8.2: image distance 1.9, overlap 2 - 1.9 = 0.1.
  p.x = {0.1, 8.2};
  p.y = {5.0, 5.0};
  p.radius = {1.0, 1.0};
  p.contacts.push_back({.i = 0, .j = 1});
  p.update_contact_geometry();
  CHECK(p.contacts[0].branch_x == Approx(-1.9));
  CHECK(p.contacts[0].branch_y == Approx(0.0).margin(1e-15));
  CHECK(p.contacts[0].overlap == Approx(0.1));
  CHECK(p.packing_fraction() == Approx(2.0 * 3.141592653589793 / 100.0));
}

TEST_CASE("canonicalize_contacts orders pairs and keeps the physical force", "[unit]") {
  Packing p;
  p.box = {10.0, 10.0};
  p.x = {1.0, 2.5, 4.0};
  p.y = {1.0, 1.0, 1.0};
  p.radius = {1.0, 1.0, 1.0};
  p.contacts = {{.i = 2, .j = 1, .fn = 1.0, .ft = 0.25, .overlap = 0.5, .branch_x = -1.5},
                {.i = 0, .j = 1, .fn = 2.0, .ft = 0.0, .overlap = 0.5, .branch_x = 1.5}};
  // Force on disk 2 before: -fn n + ft t with n = (-1, 0), t = z x n = (0, -1): (1, -0.25).
  p.canonicalize_contacts();
  REQUIRE(p.contacts[1].i == 1);
  REQUIRE(p.contacts[1].j == 2);
  // Now disk 2 is j: force on j = +fn n - ft t with n = (1, 0), t = (0, 1), and ft unchanged.
  const auto& c = p.contacts[1];
  const double fx = c.fn * 1.0, fy = -c.ft * 1.0;
  CHECK(fx == Approx(1.0));
  CHECK(fy == Approx(-0.25));
  CHECK(c.branch_x == Approx(1.5));
  CHECK(p.contacts[0].i == 0);
}

TEST_CASE("validate_packing names the bad field and value", "[unit]") {
  Packing p;
  p.box = {5.0, 5.0};
  p.x = {1.0, 2.0};
  p.y = {1.0, 1.0};
  p.radius = {1.0, 1.0};
  REQUIRE_NOTHROW(validate_packing(p, "f.h5"));
  SECTION("NaN position") {
    p.x[1] = kNaN;
    REQUIRE_THROWS_WITH(validate_packing(p, "f.h5"), Catch::Contains("x[1] = nan"));
  }
  SECTION("infinite force") {
    p.contacts.push_back({.i = 0, .j = 1, .fn = std::numeric_limits<double>::infinity()});
    REQUIRE_THROWS_WITH(validate_packing(p, "f.h5"), Catch::Contains("contacts/fn[0] = inf"));
  }
  SECTION("zero radius") {
    p.radius[0] = 0.0;
    REQUIRE_THROWS_WITH(validate_packing(p, "f.h5"), Catch::Contains("radius[0] = 0"));
  }
  SECTION("index out of range") {
    p.contacts.push_back({.i = 0, .j = 7});
    REQUIRE_THROWS_WITH(validate_packing(p, "f.h5"), Catch::Contains("contacts/j[0] = 7"));
  }
  SECTION("size mismatch") {
    p.y.pop_back();
    REQUIRE_THROWS_AS(validate_packing(p, "f.h5"), InputError);
  }
}
