// Equilibrium matrix, rank, indeterminacy and floppy modes on packings whose answers are
// counted by hand; every rank test body runs over both rank backends.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamkit/core/error.hpp"
#include "jamkit/network/rigidity.hpp"
#include "network/rigidity_packings.hpp"

using namespace jamkit;
using solvers::RankBackend;

namespace {
struct SparseQr { static constexpr RankBackend backend = RankBackend::sparse_qr; };
struct DenseSvd { static constexpr RankBackend backend = RankBackend::dense_svd; };

// The rigidity of p's network (mu: p.friction) with rank backend b and rattler rule rattler_min
// (0: the default for mu).
network::RigidityReport rigidity(const core::Packing& p, RankBackend b, int rattler_min = 0) {
  network::RigidityOptions o;
  o.rank.backend = b;
  network::NetworkOptions n;
  n.rattler_min_contacts = rattler_min;
  return network::analyze_rigidity(p, o, n);
}
}  // namespace

TEST_CASE("equilibrium matrix signs for one contact", "[unit][known-answer]") {
  // Disks 0 at (0, 0) and 1 at (1.9, 0), radius 1: n = (1, 0), t = z x n = (0, 1).
  // Column fn: disk 0 (-1, 0, 0), disk 1 (+1, 0, 0). Column ft: disk 0 (0, +1, +1),
  // disk 1 (0, -1, +1): the force on 0 is -fn n + ft t, on 1 the opposite, torque/r +ft on both.
  core::Packing p = test::touching_pair(0.1, 0.02);
  network::RattlerOptions none;
  none.min_contacts = 0;
  const auto m = network::build_equilibrium_matrix(p, network::find_rattlers(p, none),
                                                   network::EquilibriumVariant::frictional);
  REQUIRE(m.a.rows() == 6);
  REQUIRE(m.a.cols() == 2);
  const auto d = m.a.to_dense();  // row-major 6 x 2
  const std::vector<double> expected{-1, 0, 0, 1, 0, 1, 1, 0, 0, -1, 0, 1};
  for (std::size_t k = 0; k < expected.size(); ++k) CHECK(d[k] == Approx(expected[k]).margin(1e-15));
  // Net force on disk 0 = -fn n + ft t = (-0.1, 0.02); torque/r = 0.02 on both.
  const auto af = m.a.multiply(m.forces);
  CHECK(af[0] == Approx(-0.1));
  CHECK(af[1] == Approx(0.02));
  CHECK(af[2] == Approx(0.02));
  CHECK(af[5] == Approx(0.02));
}

TEMPLATE_TEST_CASE("triangular lattice under isotropic compression: counts by hand", "[unit][known-answer]",
                   SparseQr, DenseSvd) {
  // N = 36 disks, Nc = 3N = 108 contacts, z = 6. The only motions that leave every contact
  // unstrained are the 2 translations (the central-force triangular lattice is rigid, and
  // w_i + w_j = 0 on a triangle forces w = 0), so rank = 3N - 2 frictional, 2N - 2 frictionless:
  // indeterminacy 2Nc - (3N - 2) = 3N + 2 = 110, and Nc - (2N - 2) = N + 2 = 38.
  const auto p = test::triangular_lattice(6, 6, 1e-3);
  const auto r = rigidity(p, TestType::backend);
  CHECK(r.n_nonrattlers == 36);
  CHECK(r.n_contacts == 108);
  CHECK(r.z == Approx(6.0));
  CHECK(r.n_mobilized == 0);
  CHECK(r.z_iso == Approx(3.0));
  CHECK(r.frictional.rank == 106);
  CHECK(r.frictional.indeterminacy == 110);
  CHECK(r.frictional.floppy_modes_total == 2);
  CHECK(r.frictional.floppy_modes == 0);
  CHECK(r.frictional.counting_estimate == 110);
  CHECK(r.frictionless.equations == 72);
  CHECK(r.frictionless.rank == 70);
  CHECK(r.frictionless.indeterminacy == 38);
  CHECK(r.mobilized.indeterminacy == 110);  // nothing is mobilized (ft = 0)
  // Exactly balanced by symmetry: the residual is rounding only.
  CHECK(r.frictional.residual < 1e-14);
  CHECK(r.frictionless.residual < 1e-14);
}

TEMPLATE_TEST_CASE("open three-disk chain is rank deficient", "[unit][known-answer]", SparseQr, DenseSvd) {
  // 0 - 1 - 2 along x in a large box: 9 equations, 4 unknowns. Columns are independent (rank 4,
  // indeterminacy 0): balance of disk 0 alone forces fn01 = ft01 = 0, and so on. 9 - 4 = 5
  // floppy motions: 2 translations, the chain's rotation, and two bendings.
  core::Packing p;
  p.box = {50.0, 50.0};
  p.x = {10.0, 11.9, 13.8};
  p.y = {10.0, 10.0, 10.0};
  p.radius.assign(3, 1.0);
  p.angle.assign(3, 0.0);
  p.contacts = {{.i = 0, .j = 1, .fn = 0.1}, {.i = 1, .j = 2, .fn = 0.1}};
  p.friction = 0.5;
  const auto r = rigidity(p, TestType::backend, 1);
  CHECK(r.frictional.rank == 4);
  CHECK(r.frictional.indeterminacy == 0);
  CHECK(r.frictional.floppy_modes_total == 5);
  CHECK(r.frictional.floppy_modes == 3);
  CHECK(r.frictionless.rank == 2);
  CHECK(r.frictionless.floppy_modes_total == 4);
  // Unbalanced: each end disk feels 0.1 net, the middle none: |A f| / |f| = sqrt(2) 0.1 / (sqrt(2) 0.1).
  CHECK(r.frictionless.residual == Approx(1.0));
}

TEMPLATE_TEST_CASE("periodic three-disk ring carries one self-stress", "[unit][known-answer]", SparseQr, DenseSvd) {
  // A ring closed through the boundary: the three fn columns sum to zero in the Fx rows, so the
  // frictionless rank is 2 (rank-deficient columns) and the uniform fn is the one self-stress.
  // Frictional: ft must vanish (Fy rows force equal ft, the torque rows 2 ft = 0): rank 5.
  const auto p = test::periodic_ring(3, 0.01, 0.5);
  const auto r = rigidity(p, TestType::backend, 2);
  CHECK(r.n_contacts == 3);
  CHECK(r.frictionless.rank == 2);
  CHECK(r.frictionless.indeterminacy == 1);
  CHECK(r.frictionless.floppy_modes_total == 4);  // x translation and the three y motions
  CHECK(r.frictional.rank == 5);
  CHECK(r.frictional.indeterminacy == 1);
  CHECK(r.frictionless.residual < 1e-15);
}

TEST_CASE("a packing of rattlers only has empty matrices", "[unit]") {
  const core::Packing p = test::touching_pair(0.1, 0.0);  // both disks have fewer than 2 contacts
  const auto r = network::analyze_rigidity(p, {});
  CHECK(r.n_rattlers == 2);
  CHECK(r.n_contacts == 0);
  CHECK(std::isnan(r.z));
  CHECK(r.frictional.equations == 0);
  CHECK(r.frictional.unknowns == 0);
  CHECK(r.frictional.rank == 0);
  CHECK(r.frictional.indeterminacy == 0);
  CHECK(r.frictional.floppy_modes == 0);
  CHECK(r.frictional.residual == 0.0);
}

TEST_CASE("mobilized contacts become one column each", "[unit][known-answer]") {
  auto p = test::triangular_lattice(4, 4, 1e-3);
  // Mobilize 5 contacts (|ft| = mu fn, alternating signs): 5 fewer unknowns.
  for (int k = 0; k < 5; ++k) p.contacts[static_cast<std::size_t>(k * 7)].ft = (k % 2 ? -1.0 : 1.0) * 0.5 * p.contacts[static_cast<std::size_t>(k * 7)].fn;
  const auto r = network::analyze_rigidity(p, {});
  CHECK(r.n_mobilized == 5);
  CHECK(r.z_iso == Approx(3.0 + 5.0 / 16.0));
  CHECK(r.delta_z == Approx(6.0 - 3.0 - 5.0 / 16.0));
  CHECK(r.mobilized.unknowns == r.frictional.unknowns - 5);
  // Maxwell-Calladine: unknowns - rank - (equations - rank) = unknowns - equations.
  CHECK(r.mobilized.indeterminacy - r.mobilized.floppy_modes_total == r.mobilized.unknowns - r.mobilized.equations);
  // The counting estimate N' (z - z_iso) + 2 equals the indeterminacy when nothing is floppy.
  CHECK(r.mobilized.floppy_modes == 0);
  CHECK(static_cast<double>(r.mobilized.counting_estimate) == Approx(16.0 * r.delta_z + 2.0));
}

TEST_CASE("mobilized variant is skipped when mu is unknown", "[unit]") {
  auto p = test::triangular_lattice(4, 4, 1e-3);
  p.friction = core::kNaN;
  const auto r = network::analyze_rigidity(p, {});
  CHECK_FALSE(r.mobilized.computed);
  CHECK(r.n_mobilized == -1);
  CHECK(r.frictional.computed);
}

TEST_CASE("sparse and dense ranks agree on random packings", "[unit][property]") {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const auto p = test::random_packing(14 + static_cast<int>(seed % 6), seed);
    const auto s = rigidity(p, RankBackend::sparse_qr);
    const auto d = rigidity(p, RankBackend::dense_svd);
    INFO("seed " << seed << " contacts " << s.n_contacts);
    for (auto [a, b] : {std::pair{&s.frictional, &d.frictional}, {&s.frictionless, &d.frictionless},
                        {&s.mobilized, &d.mobilized}}) {
      CHECK(a->rank == b->rank);
      CHECK(a->indeterminacy - a->floppy_modes_total == a->unknowns - a->equations);
    }
  }
}

TEST_CASE("balanced forces of a perturbed lattice satisfy A f = 0", "[unit][property]") {
  // Forces made by projecting onto the null space of A with the SPQR least-squares solve:
  // the residual is rounding, and the state stays close to the uniform one (all fn > 0).
  const auto p = test::perturbed_lattice(8, 8, 1e-2, 0.002, 3);
  const auto r = network::analyze_rigidity(p, {});
  CHECK(r.n_contacts == 192);
  CHECK(r.frictional.residual < 1e-12);
  for (const auto& c : p.contacts) CHECK(c.fn > 0.0);
}

TEST_CASE("rigidity options are validated", "[unit]") {
  network::NetworkOptions o;
  o.mobilized_threshold = 1.5;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  o = {};
  o.friction = -1.0;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  network::RigidityOptions r;
  r.rank.tolerance = std::nan("");
  CHECK_THROWS_AS(r.validate(), core::InputError);
}

TEST_CASE("kagome lattice is balanced and has z = 4", "[unit][known-answer]") {
  // 3 x 4 x 4 = 48 disks, 2 contacts per disk. Frictional counts: 192 - 144 + 2 = 50 expected
  // self-stresses if only the translations were floppy; the dense reference must agree.
  const auto p = test::kagome_lattice(4, 4, 1e-3);
  const auto s = rigidity(p, RankBackend::sparse_qr);
  const auto d = rigidity(p, RankBackend::dense_svd);
  CHECK(s.n_nonrattlers == 48);
  CHECK(s.n_contacts == 96);
  CHECK(s.z == Approx(4.0));
  CHECK(s.frictional.residual < 1e-14);
  CHECK(s.frictional.rank == d.frictional.rank);
  CHECK(s.frictionless.rank == d.frictionless.rank);
  CHECK(s.frictional.indeterminacy - s.frictional.floppy_modes_total == 192 - 144);
}

TEMPLATE_TEST_CASE("the self-stress of a ring is the uniform normal force", "[unit][known-answer]", SparseQr, DenseSvd) {
  // Frictionless ring of 3: the null space of A is one vector, fn equal on all three contacts,
  // i.e. +-(1, 1, 1)/sqrt(3).
  const auto p = test::periodic_ring(3, 0.01, 0.0);
  network::RattlerOptions ro;
  ro.min_contacts = 2;
  const auto m = network::build_equilibrium_matrix(p, network::find_rattlers(p, ro), network::EquilibriumVariant::frictionless);
  solvers::RankOptions o;
  o.backend = TestType::backend;
  o.null_space = true;
  const auto r = solvers::compute_rank(m.a, o);
  REQUIRE(r.null_space_columns == 1);
  const double s = r.null_space[0] > 0 ? 1.0 : -1.0;
  for (int k = 0; k < 3; ++k) CHECK(s * r.null_space[static_cast<std::size_t>(k)] == Approx(1.0 / std::sqrt(3.0)));
}
