// The rigidity and indeterminacy of a state relaxed by jamkit's own engine (issue 6): its forces
// satisfy A f ~ 0 to the relaxation tolerance.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "helpers.hpp"
#include "jamkit/core/run_store.hpp"
#include "jamkit/network/indeterminacy.hpp"
#include "jamkit/network/rigidity.hpp"

using namespace jamkit;

TEST_CASE("a relaxed jamkit state satisfies A f = 0 to its relaxation tolerance", "[cli][rigidity]") {
  test::TempDir dir;
  const std::string scene = dir.file("s.toml"), run = dir.file("run.h5");
  test::write_text(scene, "[system]\nn_particles = 100\nseed = 3\n[protocol]\ntol = 1e-8\n"
                          "first_mean_overlap = 1e-3\ntarget_mean_overlap = 2e-3\nstates_per_decade = 2\n");
  const auto g = test::run_jamkit("-q generate " + scene + " -o " + run);
  INFO(g.output);
  REQUIRE(g.exit_code == 0);
  core::RunReader reader(run);
  REQUIRE(reader.n_states() >= 1);
  const core::StoredState s = reader.read_state(reader.n_states() - 1);
  const auto r = network::analyze_rigidity(s.packing, {});
  REQUIRE(r.frictional.computed);
  // Each non-rattler row (Fx, Fy, tau/r) of A f is a net force bounded by the recorded residual
  // times <fn>, so |A f| <= sqrt(3 N') res <fn>, while |f| >= sqrt(Nc) <fn> (rms >= mean):
  // |A f| / |f| <= sqrt(3 N' / Nc) res. A factor 2 covers the contacts to rattlers left out of A.
  const double res = std::max(s.info.max_residual, s.info.max_torque_residual);
  REQUIRE(res <= 1e-8);
  const double bound = 2.0 * std::sqrt(3.0 * static_cast<double>(r.n_nonrattlers) /
                                       static_cast<double>(r.n_contacts)) * res;
  CHECK(r.frictional.residual <= bound);
  CHECK(r.frictional.residual > 0.0);
  // Rank and counting agree on the degree of indeterminacy of the frictional matrix:
  // unknowns - rank = 2 Nc - rank.
  CHECK(r.frictional.indeterminacy == 2 * r.n_contacts - r.frictional.rank);

  // The indeterminacy LPs run on it without failing. (Its distance to the admissible set, from
  // the interior-point QP, is 1e-6 to 1e-3 relative on such states: not yet understood, so not
  // asserted here; see the note on issue 6.)
  network::IndeterminacyOptions io;
  io.contacts = 1;
  const auto ind = network::analyze_indeterminacy(s.packing, io);
  CHECK(ind.n_failed == 0);
  CHECK_FALSE(ind.admissible_set_empty);
}
