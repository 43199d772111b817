// apps/fit_json: the fit keys of docs/analysis-output.md, with null (never NaN) where undefined.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <vector>

#include "fit_json.hpp"
#include "network/fits_synthetic.hpp"

using namespace jamkit;
using json = nlohmann::ordered_json;

namespace {

// True if no number anywhere in j is NaN or infinite.
bool all_numbers_finite(const json& j) {
  if (j.is_number_float()) return std::isfinite(j.get<double>());
  if (j.is_structured())
    for (const auto& v : j) if (!all_numbers_finite(v)) return false;
  return true;
}

std::vector<double> paper_sample(std::size_t n) {
  const auto t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  auto v = jamkit::testing::sample_inverse_cdf(
      [&](double f) { return jamkit::testing::paper_form(t.nu, t.b, t.w, t.delta, f); }, 15.0, n, 4);
  jamkit::testing::normalise_to_unit_mean(v);
  return v;
}

}  // namespace

TEST_CASE("fit JSON has every documented key", "[network][fits][unit]") {
  const auto f = paper_sample(5000);
  network::FitOptions opt;
  opt.bootstrap_resamples = 10;
  json state = json::object();
  apps::add_fit_json(state, network::fit_normal_forces(f, opt), network::fit_tangential_forces(f, opt));
  for (const char* key : {"fit_fn", "fit_fn_exp", "fit_fn_gauss"}) {
    INFO(key);
    const json& j = state.at(key);
    for (const char* k : {"nu", "b", "w", "delta", "N", "chi2_red", "norm_error", "mean_error"})
      CHECK(j.at(k).is_number());
    for (const char* k : {"nu", "b", "w", "delta", "N"}) CHECK(j.at("errors").contains(k));
    CHECK(j.at("converged").get<bool>());
    CHECK(j.at("termination").is_string());
  }
  CHECK(state["fit_fn"]["errors"]["delta"].is_number());
  CHECK(state["fit_fn_exp"]["errors"]["delta"].is_null());  // fixed, not fitted
  CHECK(state["fit_fn_exp"]["delta"].get<double>() == 1.0);
  CHECK(state["fit_fn_gauss"]["delta"].get<double>() == 2.0);
  CHECK(state["fit_fn_gauss"]["delta_aic"].is_number());
  const auto preferred = state["fit_fn"]["preferred"].get<std::string>();
  CHECK((preferred == "free" || preferred == "gaussian" || preferred == "exponential"));
  CHECK(state["fit_fn"]["bootstrap"]["resamples"] == 10);
  for (const char* k : {"b", "w", "N", "b_error", "chi2_red", "converged", "termination"})
    CHECK(state["fit_ft"].contains(k));
  CHECK(all_numbers_finite(state));
  // Columns for the --all table carry the same numbers.
  const auto cols = apps::fit_columns(network::fit_normal_forces(f, opt), network::fit_tangential_forces(f, opt));
  bool found = false;
  for (const auto& [name, v] : cols) {
    if (name != "fit_fn.delta") continue;
    found = true;
    CHECK(v == state["fit_fn"]["delta"].get<double>());
  }
  CHECK(found);
}

TEST_CASE("fit JSON of failed and inapplicable fits holds null and no NaN", "[network][fits][unit]") {
  network::FitOptions opt;
  const std::vector<double> same(200, 1.0);
  json a = json::object();
  apps::add_fit_json(a, network::fit_normal_forces(same, opt), network::fit_tangential_forces({}, opt));
  CHECK(a["fit_ft"].is_null());  // frictionless: not applicable
  CHECK(a["fit_fn"]["delta"].is_null());
  CHECK(a["fit_fn"]["errors"]["nu"].is_null());
  CHECK(a["fit_fn"]["converged"] == false);
  CHECK(a["fit_fn"]["termination"] == "identical_samples");
  CHECK(a["fit_fn_gauss"]["delta_aic"].is_null());
  CHECK(all_numbers_finite(a));

  opt.max_iterations = 1;
  const auto f = paper_sample(3000);
  json b = json::object();
  const auto fn = network::fit_normal_forces(f, opt);
  apps::add_fit_json(b, fn, network::fit_tangential_forces(f, opt));
  CHECK(b["fit_fn"]["converged"] == false);
  CHECK(b["fit_fn"]["termination"] == "max_iterations");
  CHECK(all_numbers_finite(b));
  CHECK(b.dump().find("NaN") == std::string::npos);
  CHECK(apps::fit_brief(fn, network::fit_tangential_forces({}, opt)).find("not applicable") != std::string::npos);
}
