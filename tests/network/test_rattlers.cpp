#include <catch2/catch.hpp>

#include "jamkit/network/rattlers.hpp"

using namespace jamkit;

namespace {
// A chain 0-1-2-3 plus a triangle 3-4-5: with min_contacts = 2 the chain's end 0 goes first,
// then 1, then 2 (a cascade of three rounds); the triangle (each disk with 2 contacts) stays.
core::Packing chain_and_triangle() {
  core::Packing p;
  p.box = {100.0, 100.0};
  p.x = {10, 12, 14, 16, 18, 17};
  p.y = {10, 10, 10, 10, 10, 11.7};
  p.radius.assign(6, 1.0);
  for (auto [i, j] : {std::pair{0, 1}, {1, 2}, {2, 3}, {3, 4}, {3, 5}, {4, 5}})
    p.contacts.push_back({.i = i, .j = j, .fn = 1.0});
  return p;
}
}  // namespace

TEST_CASE("rattlers cascade along a dangling chain", "[unit][known-answer]") {
  const auto p = chain_and_triangle();
  const auto r = network::find_rattlers(p, {.min_contacts = 2});
  CHECK(r.n_rattlers == 3);
  CHECK(r.is_rattler == std::vector<char>{1, 1, 1, 0, 0, 0});
  CHECK(r.n_active_contacts == 3);
  CHECK(r.cascade_rounds == 3);  // 0, then 1, then 2
}

TEST_CASE("contacts without force do not hold a disk", "[unit]") {
  auto p = chain_and_triangle();
  p.contacts[5].fn = 0.0;  // 4-5 carries no force: 4 and 5 each keep one contact
  const auto r = network::find_rattlers(p, {.min_contacts = 2});
  CHECK(r.n_rattlers == 6);
  CHECK(r.n_active_contacts == 0);
}

TEST_CASE("frictionless default rule needs three contacts", "[unit]") {
  CHECK(network::default_rattler_options(0.0).min_contacts == 3);
  CHECK(network::default_rattler_options(0.5).min_contacts == 2);
  CHECK(network::default_rattler_options(core::kNaN).min_contacts == 2);
  const auto r = network::find_rattlers(chain_and_triangle(), network::default_rattler_options(0.0));
  CHECK(r.n_rattlers == 6);  // a triangle is not rigid for frictionless disks by this rule
}
