#include "fit_json.hpp"

#include <cmath>

#include <fmt/format.h>

namespace jamkit::apps {

namespace {

using json = nlohmann::ordered_json;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json count(long v) { return v >= 0 ? json(v) : json(nullptr); }

json params_json(const network::FnParameters& p) {
  return {{"nu", number(p.nu)}, {"b", number(p.b)}, {"w", number(p.w)}, {"delta", number(p.delta)}, {"N", number(p.N)}};
}

json fn_fit_json(const network::FnFit& f, bool special) {
  json j = params_json(f.value);
  j["errors"] = params_json(f.error);
  j["chi2_red"] = number(f.chi2_red);
  j["chi2"] = number(f.chi2);
  j["dof"] = count(f.dof);
  j["aic"] = number(f.aic);
  j["norm_error"] = number(f.norm_error);
  j["mean_error"] = number(f.mean_error);
  j["converged"] = f.converged;
  j["termination"] = f.termination;
  j["iterations"] = count(f.iterations);
  j["starts"] = count(f.starts);
  j["at_bound"] = f.at_bound;
  if (special) {
    j["delta_chi2"] = number(f.delta_chi2);
    j["delta_aic"] = number(f.delta_aic);
  }
  return j;
}

json bootstrap_json(const network::Bootstrap& b, bool fn) {
  json j = {{"resamples", b.resamples}, {"converged", count(b.converged)}, {"seconds", number(b.seconds)}};
  if (fn) j["errors"] = params_json(b.error);
  else j["b_error"] = number(b.b_error);
  return j;
}

}  // namespace

void add_fit_json(nlohmann::ordered_json& state, const network::FnFitReport& fn, const network::FtFitReport& ft) {
  add_fn_fit_json(state, fn);
  add_ft_fit_json(state, ft);
}

void add_fn_fit_json(nlohmann::ordered_json& state, const network::FnFitReport& fn) {
  json free = fn_fit_json(fn.free, false);
  free["preferred"] = fn.preferred;
  free["bins"] = count(fn.bins_used);
  free["seconds"] = number(fn.fit_seconds);
  free["bootstrap"] = bootstrap_json(fn.bootstrap, true);
  state["fit_fn"] = std::move(free);
  state["fit_fn_exp"] = fn_fit_json(fn.exponential, true);
  state["fit_fn_gauss"] = fn_fit_json(fn.gaussian, true);
}

void add_ft_fit_json(nlohmann::ordered_json& state, const network::FtFitReport& ft) {
  if (!ft.applicable) {
    state["fit_ft"] = nullptr;
    return;
  }
  state["fit_ft"] = {{"b", number(ft.b)},
                     {"w", number(ft.w)},
                     {"N", number(ft.N)},
                     {"b_error", number(ft.b_error)},
                     {"chi2_red", number(ft.chi2_red)},
                     {"chi2", number(ft.chi2)},
                     {"dof", count(ft.dof)},
                     {"converged", ft.converged},
                     {"termination", ft.termination},
                     {"iterations", count(ft.iterations)},
                     {"bins", count(ft.bins_used)},
                     {"seconds", number(ft.fit_seconds)},
                     {"bootstrap", bootstrap_json(ft.bootstrap, false)}};
}

std::vector<std::pair<std::string, double>> fit_columns(const network::FnFitReport& fn,
                                                        const network::FtFitReport& ft) {
  constexpr double nan = core::kNaN;
  std::vector<std::pair<std::string, double>> c;
  auto params = [&](const std::string& prefix, const network::FnParameters& p) {
    c.emplace_back(prefix + "nu", p.nu);
    c.emplace_back(prefix + "b", p.b);
    c.emplace_back(prefix + "w", p.w);
    c.emplace_back(prefix + "delta", p.delta);
    c.emplace_back(prefix + "N", p.N);
  };
  auto fit = [&](const std::string& key, const network::FnFit& f, bool special) {
    params(key + ".", f.value);
    params(key + ".errors.", f.error);
    c.emplace_back(key + ".chi2_red", f.chi2_red);
    c.emplace_back(key + ".norm_error", f.norm_error);
    c.emplace_back(key + ".mean_error", f.mean_error);
    c.emplace_back(key + ".converged", f.converged ? 1.0 : 0.0);
    if (special) {
      c.emplace_back(key + ".delta_chi2", f.delta_chi2);
      c.emplace_back(key + ".delta_aic", f.delta_aic);
    }
  };
  fit("fit_fn", fn.free, false);
  params("fit_fn.bootstrap.errors.", fn.bootstrap.error);
  fit("fit_fn_exp", fn.exponential, true);
  fit("fit_fn_gauss", fn.gaussian, true);
  const bool a = ft.applicable;
  c.emplace_back("fit_ft.b", a ? ft.b : nan);
  c.emplace_back("fit_ft.w", a ? ft.w : nan);
  c.emplace_back("fit_ft.N", a ? ft.N : nan);
  c.emplace_back("fit_ft.b_error", a ? ft.b_error : nan);
  c.emplace_back("fit_ft.chi2_red", a ? ft.chi2_red : nan);
  c.emplace_back("fit_ft.converged", a ? (ft.converged ? 1.0 : 0.0) : nan);
  c.emplace_back("fit_ft.bootstrap.b_error", a ? ft.bootstrap.b_error : nan);
  return c;
}

std::string fit_brief(const network::FnFitReport& fn, const network::FtFitReport& ft) {
  std::string s;
  if (fn.free.converged)
    s = fmt::format("P(fn): delta {:.3g} +- {:.2g}, chi2_red {:.3g}, preferred {} (dAIC exp {:.3g}, gauss {:.3g})",
                    fn.free.value.delta, fn.free.error.delta, fn.free.chi2_red, fn.preferred,
                    fn.exponential.delta_aic, fn.gaussian.delta_aic);
  else
    s = fmt::format("P(fn): not fitted ({})", fn.free.termination);
  if (!ft.applicable) return s + "; P(ft): not applicable";
  if (ft.converged) return s + fmt::format("; P(ft): b {:.3g} +- {:.2g}, chi2_red {:.3g}", ft.b, ft.b_error, ft.chi2_red);
  return s + fmt::format("; P(ft): not fitted ({})", ft.termination);
}

}  // namespace jamkit::apps
