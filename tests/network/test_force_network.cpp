// network::ForceNetwork: one network per packing, shared by analysis, rigidity and indeterminacy.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamkit/core/error.hpp"
#include "jamkit/network/analysis.hpp"
#include "jamkit/network/force_network.hpp"
#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"
#include "network/packings.hpp"

using namespace jamkit;

TEST_CASE("force network: counts by hand on a disordered packing, and every consumer reports them", "[unit][property]") {
  const core::Packing p = test::disordered_packing(8, 8, 0.5, 3);
  for (int rule : {0, 3}) {
    network::NetworkOptions o;
    o.rattler_min_contacts = rule;
    o.mobilized_threshold = 0.9;
    const network::ForceNetwork net = network::build_force_network(p, o);
    INFO("rule " << rule);
    CHECK(net.friction == 0.5);
    CHECK(net.friction_source == "packing");
    CHECK(net.rattler_options.min_contacts == (rule == 0 ? 2 : 3));
    // Independently: iterate the rule on the contacts with fn > 0 until nothing changes.
    std::vector<char> alive(p.size(), 1);
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<int> deg(p.size(), 0);
      for (const auto& c : p.contacts)
        if (c.fn > 0.0 && alive[c.i] && alive[c.j]) ++deg[c.i], ++deg[c.j];
      for (std::size_t k = 0; k < p.size(); ++k)
        if (alive[k] && deg[k] < net.rattler_options.min_contacts) alive[k] = 0, changed = true;
    }
    std::int64_t n_alive = 0, nc = 0, nm = 0, nf = 0;
    double sum_fn = 0.0;
    for (char a : alive) n_alive += a;
    for (const auto& c : p.contacts) {
      if (c.fn > 0.0) ++nf, sum_fn += c.fn;
      if (c.fn > 0.0 && alive[c.i] && alive[c.j]) {
        ++nc;
        if (std::abs(c.ft) / (0.5 * c.fn) > 0.9) ++nm;
      }
    }
    REQUIRE(n_alive > 0);
    CHECK(net.n_nonrattlers == n_alive);
    CHECK(net.n_contacts == nc);
    CHECK(static_cast<std::int64_t>(net.contacts.size()) == nc);
    CHECK(net.n_mobilized == nm);
    CHECK(net.n_force_contacts == nf);
    CHECK(net.mean_fn == Approx(sum_fn / static_cast<double>(nf)));
    CHECK(net.z == Approx(2.0 * static_cast<double>(nc) / static_cast<double>(n_alive)));
    CHECK(net.z_iso == Approx(3.0 + static_cast<double>(nm) / static_cast<double>(n_alive)));
    // The consumers report the network they were given, bit for bit.
    network::AnalysisOptions ao;
    ao.fits = false;
    const auto a = network::analyze(net, ao);
    const auto r = network::analyze_rigidity(net, {});
    CHECK(a.rattler_rule == net.rattler_rule);
    CHECK(r.rattler_rule == net.rattler_rule);
    CHECK(a.n_nonrattlers == net.n_nonrattlers);
    CHECK(r.n_nonrattlers == net.n_nonrattlers);
    CHECK(a.n_contacts == net.n_contacts);
    CHECK(r.n_contacts == net.n_contacts);
    CHECK(a.n_mobilized == net.n_mobilized);
    CHECK(r.n_mobilized == net.n_mobilized);
    CHECK(a.z == net.z);
    CHECK(r.z == net.z);
    CHECK(a.z_iso == net.z_iso);
    CHECK(r.z_iso == net.z_iso);
    CHECK(a.mean_fn == net.mean_fn);
    CHECK(r.frictional.unknowns == 2 * net.n_contacts - 0);
    CHECK(r.frictional.equations == 3 * net.n_nonrattlers);
    // The mobilized variant has one column per mobilized contact instead of two.
    CHECK(r.mobilized.unknowns == 2 * net.n_contacts - net.n_mobilized);
  }
}

TEST_CASE("force network: mu from the options or the packing; frictionless and unknown mu", "[unit]") {
  core::Packing p = test::square_lattice(4);
  network::NetworkOptions o;
  auto unknown = network::build_force_network(p, o);  // p.friction is NaN
  CHECK_FALSE(unknown.friction_known());
  CHECK(unknown.friction_source == "unknown");
  CHECK(std::isnan(unknown.z_iso));
  CHECK(unknown.n_mobilized == -1);
  CHECK_THROWS_AS(network::analyze(unknown, {}), core::InputError);
  CHECK_THROWS_AS(network::analyze_indeterminacy(unknown, {}), core::InputError);
  o.friction = 0.0;
  o.friction_source = "--mu";
  const auto fl = network::build_force_network(p, o);
  CHECK(fl.friction_source == "--mu");
  CHECK(fl.rattler_options.min_contacts == 3);  // the frictionless default
  CHECK(fl.z_iso == 4.0);
  CHECK(fl.z == 4.0);  // square lattice
  CHECK(fl.delta_z == 0.0);
  o.friction = -0.5;
  CHECK_THROWS_AS(network::build_force_network(p, o), core::InputError);
  o = {};
  o.rattler_min_contacts = 65;
  CHECK_THROWS_AS(o.validate(), core::InputError);
}
