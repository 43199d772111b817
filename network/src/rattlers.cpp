#include "jamkit/network/rattlers.hpp"

#include <cmath>

#include <fmt/format.h>

namespace jamkit::network {

std::string RattlerOptions::rule() const {
  return fmt::format("fewer than {} force-bearing contacts, removed iteratively", min_contacts);
}

RattlerOptions default_rattler_options(double mu) {
  RattlerOptions o;
  o.min_contacts = (!std::isnan(mu) && mu == 0.0) ? 3 : 2;
  return o;
}

RattlerReport find_rattlers(const core::Packing& p, const RattlerOptions& opt) {
  const std::size_t n = p.size(), nc = p.contacts.size();
  RattlerReport r;
  r.is_rattler.assign(n, 0);
  r.contact_active.assign(nc, 0);
  const double mean_fn = p.mean_normal_force();
  const double threshold = opt.force_threshold * mean_fn;
  std::vector<int> degree(n, 0);
  for (std::size_t k = 0; k < nc; ++k) {
    const auto& c = p.contacts[k];
    if (c.fn > threshold && c.fn > 0.0) {
      r.contact_active[k] = 1;
      ++degree[static_cast<std::size_t>(c.i)];
      ++degree[static_cast<std::size_t>(c.j)];
    }
  }
  // Incidence lists, so that each removal touches only its own contacts: O(N + Nc) overall.
  std::vector<std::size_t> start(n + 1, 0), list(2 * nc);
  for (const auto& c : p.contacts) ++start[static_cast<std::size_t>(c.i) + 1], ++start[static_cast<std::size_t>(c.j) + 1];
  for (std::size_t k = 0; k < n; ++k) start[k + 1] += start[k];
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < nc; ++k) {
      list[fill[static_cast<std::size_t>(p.contacts[k].i)]++] = k;
      list[fill[static_cast<std::size_t>(p.contacts[k].j)]++] = k;
    }
  }
  std::vector<std::size_t> frontier;
  for (std::size_t k = 0; k < n; ++k)
    if (degree[k] < opt.min_contacts) frontier.push_back(k);
  int rounds = 0;
  while (!frontier.empty()) {
    ++rounds;
    std::vector<std::size_t> next;
    for (std::size_t a : frontier) {
      if (r.is_rattler[a]) continue;
      r.is_rattler[a] = 1;
      for (std::size_t q = start[a]; q < start[a + 1]; ++q) {
        const std::size_t k = list[q];
        if (!r.contact_active[k]) continue;
        r.contact_active[k] = 0;
        const auto& c = p.contacts[k];
        const std::size_t b = static_cast<std::size_t>(c.i) == a ? static_cast<std::size_t>(c.j)
                                                                  : static_cast<std::size_t>(c.i);
        if (--degree[b] < opt.min_contacts && !r.is_rattler[b]) next.push_back(b);
      }
    }
    frontier.swap(next);
  }
  r.cascade_rounds = rounds;
  r.n_rattlers = 0;
  for (char v : r.is_rattler) r.n_rattlers += v;
  r.n_active_contacts = 0;
  for (char v : r.contact_active) r.n_active_contacts += v;
  return r;
}

}  // namespace jamkit::network
