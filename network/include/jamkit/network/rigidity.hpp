// jamkit::network rigidity — the equilibrium matrix of a packing, its rank, the degree of force
// indeterminacy and the floppy modes (definitions: docs/rigidity.md).
//
// Rows: 3 per non-rattler disk (net Fx, Fy and torque / radius); columns: 2 per force-bearing
// contact between non-rattlers (fn, ft), so that A f = 0 is force and torque balance. Variants:
// frictionless (fn columns only, 2 rows per disk) and mobilized (a contact with eta > threshold
// is one column, ft = s mu fn with s the sign of its observed ft).
//
//   const network::ForceNetwork net = network::build_force_network(packing, {});  // mu: p.friction
//   network::RigidityReport r = network::analyze_rigidity(net, {});        // SPQR rank
//   // r.frictional.rank, r.frictional.indeterminacy, r.frictional.floppy_modes, r.delta_z
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"
#include "jamkit/network/force_network.hpp"
#include "jamkit/network/rattlers.hpp"
#include "jamkit/solvers/rank.hpp"
#include "jamkit/solvers/sparse_matrix.hpp"

namespace jamkit::network {

enum class EquilibriumVariant { frictional, frictionless, mobilized };
const char* to_string(EquilibriumVariant v);

struct EquilibriumMatrix {
  EquilibriumVariant variant = EquilibriumVariant::frictional;
  solvers::SparseMatrix a;
  int rows_per_particle = 3;                   // 3 (Fx, Fy, tau/r) or 2 (frictionless)
  std::vector<std::int64_t> row_particle;      // particle of row block k (rows k*rpp ...)
  std::vector<std::int64_t> column_contact;    // index into packing.contacts of each column
  std::vector<char> column_kind;               // 'n' (fn), 't' (ft), 'm' (mobilized: fn, ft = s mu fn)
  std::vector<double> column_sign;             // s for 'm' columns, 0 otherwise
  std::vector<double> forces;                  // the packing's own unknowns in column order
};

// Builds A over the non-rattlers and active contacts of `rattlers`. mu is needed by the
// mobilized variant only (eta = |ft| / (mu fn) > mobilized_threshold).
EquilibriumMatrix build_equilibrium_matrix(const core::Packing& p, const RattlerReport& rattlers,
                                           EquilibriumVariant variant, double mu = core::kNaN,
                                           double mobilized_threshold = 0.99);

// The same over a network: its rattlers, mu and mobilized contacts.
EquilibriumMatrix build_equilibrium_matrix(const ForceNetwork& net, EquilibriumVariant variant);

// The network (mu, rattler rule, mobilization threshold) is the ForceNetwork's (NetworkOptions).
struct RigidityOptions {
  solvers::RankOptions rank;           // backend and rank tolerance (negative: backend default)
  void validate() const;               // throws core::InputError naming the field
};

struct VariantReport {
  std::string variant;                 // "frictional", "frictionless", "mobilized"
  bool computed = false;               // false when not applicable (mobilized with mu unknown/0)
  std::string skipped_because;
  std::int64_t equations = -1;         // rows
  std::int64_t unknowns = -1;          // columns
  std::int64_t rank = -1;
  std::int64_t indeterminacy = -1;     // unknowns - rank: dimension of the self-stress space
  std::int64_t floppy_modes_total = -1;  // equations - rank (includes the trivial ones)
  std::int64_t trivial_modes = -1;     // 2 global translations of a periodic box (0 without disks)
  std::int64_t floppy_modes = -1;      // floppy_modes_total - trivial_modes
  std::int64_t counting_estimate = -1; // unknowns - equations + trivial_modes (Maxwell counting)
  double residual = core::kNaN;        // ||A f|| / ||f|| of the packing's own forces
  double tolerance_used = core::kNaN;  // rank threshold applied
  std::string tolerance_rule;
  double build_s = core::kNaN, rank_s = core::kNaN;
  std::string termination;             // the rank backend's
};

struct RigidityReport {
  std::int64_t n_particles = -1, n_rattlers = -1, n_nonrattlers = -1;
  std::int64_t n_contacts = -1;        // force-bearing contacts between non-rattlers
  std::int64_t n_mobilized = -1;       // of those, eta > mobilized_threshold (-1: mu unknown)
  double friction = core::kNaN;
  std::string friction_source;         // ForceNetwork::friction_source
  double z = core::kNaN, z_iso = core::kNaN, delta_z = core::kNaN;
  std::string rattler_rule, rank_backend;
  double mobilized_threshold = core::kNaN;
  VariantReport frictional, frictionless, mobilized;
  double total_s = core::kNaN;
};

RigidityReport analyze_rigidity(const ForceNetwork& net, const RigidityOptions& opt);
// The same on the network of `p` under `network` (build_force_network).
RigidityReport analyze_rigidity(const core::Packing& p, const RigidityOptions& opt, const NetworkOptions& network = {});

}  // namespace jamkit::network
