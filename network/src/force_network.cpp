// The one contact network of a packing (docs/analysis.md, "The force network"): mu, rattlers,
// the Nc contacts, <fn>, z, z_iso and N_m are computed here and nowhere else.
#include "jamkit/network/force_network.hpp"

#include "jamkit/core/error.hpp"

namespace jamkit::network {

namespace {
void require(bool ok, const char* field, const std::string& value, const char* rule) {
  if (!ok) throw core::InputError("network options", 0, field, value, rule);
}
}  // namespace

void NetworkOptions::validate() const {
  require(std::isnan(friction) || (std::isfinite(friction) && friction >= 0.0), "friction",
          core::format_value(friction), "must be finite and >= 0 (or unset)");
  require(rattler_min_contacts >= 0 && rattler_min_contacts <= 64, "rattler_min_contacts",
          std::to_string(rattler_min_contacts), "must be in [0, 64] (0 = the default rule)");
  require(std::isfinite(rattler_force_threshold) && rattler_force_threshold >= 0.0,
          "rattler_force_threshold", core::format_value(rattler_force_threshold),
          "must be finite and >= 0");
  require(mobilized_threshold > 0.0 && mobilized_threshold <= 1.0, "mobilized_threshold",
          core::format_value(mobilized_threshold), "must be in (0, 1]");
}

ForceNetwork build_force_network(const core::Packing& p, const NetworkOptions& opt) {
  opt.validate();
  ForceNetwork net;
  net.packing = &p;

  // ---- mu: the option, else the packing's own ----
  const bool given = !std::isnan(opt.friction);
  const double mu = given ? opt.friction : p.friction;
  if (!std::isnan(mu) && !(std::isfinite(mu) && mu >= 0.0))
    throw core::InputError("analysis", 0, "friction", core::format_value(mu), "must be finite and >= 0");
  net.friction = mu;
  net.friction_source = !opt.friction_source.empty() ? opt.friction_source
                        : given                      ? std::string("options")
                        : std::isnan(mu)             ? std::string("unknown")
                                                     : std::string("packing");
  net.frictional = mu > 0.0;  // false for NaN
  net.mobilized_threshold = opt.mobilized_threshold;

  // ---- rattlers and the Nc contacts ----
  net.rattler_options = default_rattler_options(mu);
  if (opt.rattler_min_contacts > 0) net.rattler_options.min_contacts = opt.rattler_min_contacts;
  net.rattler_options.force_threshold = opt.rattler_force_threshold;
  net.rattler_rule = net.rattler_options.rule();
  net.rattlers = find_rattlers(p, net.rattler_options);
  net.n_particles = static_cast<std::int64_t>(p.size());
  net.n_rattlers = net.rattlers.n_rattlers;
  net.n_nonrattlers = net.n_particles - net.n_rattlers;
  net.n_contacts = net.rattlers.n_active_contacts;
  net.contacts.reserve(static_cast<std::size_t>(net.n_contacts));
  for (std::size_t k = 0; k < p.contacts.size(); ++k)
    if (net.rattlers.contact_active[k]) net.contacts.push_back(k);

  // ---- <fn> over the force sample (fn > 0), in contact order ----
  double s = 0.0;
  std::int64_t nf = 0;
  for (const auto& c : p.contacts)
    if (c.fn > 0.0) s += c.fn, ++nf;
  net.n_force_contacts = nf;
  if (nf > 0) net.mean_fn = s / static_cast<double>(nf);

  // ---- mobilization: eta = |ft| / (mu fn) > threshold ----
  net.mobilized.assign(p.contacts.size(), 0);
  if (net.frictional) {
    net.n_mobilized = 0;
    for (std::size_t k = 0; k < p.contacts.size(); ++k) {
      const auto& c = p.contacts[k];
      if (c.fn > 0.0 && mobilization(c.fn, c.ft, mu) > opt.mobilized_threshold) {
        net.mobilized[k] = 1;
        if (net.rattlers.contact_active[k]) ++net.n_mobilized;
      }
    }
  }

  // ---- z and z_iso (docs/analysis.md): frictional disks have 3 equations per disk and 2
  // unknowns per contact, 1 for a fully mobilized one (ft = +-mu fn): 2 Nc - N_m = 3 N' gives
  // z_iso = 3 + N_m / N'. Frictionless: 2 equations, 1 unknown per contact, z_iso = 4. ----
  const double n_prime = static_cast<double>(net.n_nonrattlers);
  if (net.n_nonrattlers > 0) net.z = 2.0 * static_cast<double>(net.n_contacts) / n_prime;
  if (mu == 0.0) net.z_iso = 4.0;
  else if (net.frictional && net.n_nonrattlers > 0) net.z_iso = 3.0 + static_cast<double>(net.n_mobilized) / n_prime;
  net.delta_z = net.z - net.z_iso;  // NaN propagates when z is undefined
  return net;
}

void require_friction(const ForceNetwork& net, const char* what) {
  if (!net.friction_known())
    throw core::InputError(what, 0, "friction", "unknown",
                           "the packing does not record mu: give it (--mu; 0 for frictionless)");
}

}  // namespace jamkit::network
