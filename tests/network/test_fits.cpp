// Distribution fits (network/fits.hpp): constraints, synthetic data of known density, hard cases.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamkit/network/fits.hpp"
#include "network/fits_synthetic.hpp"

using namespace jamkit;
using jamkit::testing::FnTruth;

namespace {

network::FitOptions quick_options() {
  network::FitOptions o;
  o.bootstrap_resamples = 0;
  return o;
}

std::vector<double> draw_paper_form(const FnTruth& t, std::size_t n, std::uint64_t seed) {
  auto v = jamkit::testing::sample_inverse_cdf(
      [&](double f) { return jamkit::testing::paper_form(t.nu, t.b, t.w, t.delta, f); }, 15.0, n, seed);
  jamkit::testing::normalise_to_unit_mean(v);
  return v;
}

}  // namespace

TEST_CASE("P(ft) constraints give unit norm and unit mean over a range of b", "[network][fits][known-answer]") {
  // Independent check: composite Simpson of (1/N) exp(-(f/w - b)^2) with the closed-form w(b), N(b),
  // integrated up to where the exponent has fallen by 60 below its value at f = 0.
  for (double b : {-6.0, -4.0, -2.0, -1.0, -0.5, 0.0, 0.3, 1.0, 2.0, 4.0, 8.0, 10.0}) {
    const auto s = network::ft_constraints(b);
    INFO("b = " << b << " w = " << s.w << " N = " << s.N);
    REQUIRE(s.w > 0.0);
    REQUIRE(s.N > 0.0);
    const double upper = s.w * (b + std::sqrt(b * b + 60.0));
    auto p = [&](double f) { return std::exp(-std::pow(f / s.w - b, 2)) / s.N; };
    const double norm = jamkit::testing::simpson(p, 0.0, upper, 200000);
    const double mean = jamkit::testing::simpson([&](double f) { return f * p(f); }, 0.0, upper, 200000);
    CHECK(std::abs(norm - 1.0) < 1e-10);
    CHECK(std::abs(mean - 1.0) < 1e-10);
    CHECK(network::ft_density(b, 0.7) == Approx(p(0.7)).epsilon(1e-12));
  }
}

TEST_CASE("the printed P(ft) width misses unit mean", "[network][fits][known-answer]") {
  // The paper prints w = (1 + erf b) / (b + b erf b + exp(-2b)/sqrt(pi)); the derivation
  // (docs/fits.md) has exp(-b^2). They agree at b = 0 and b = 2 only; at b = 1 the printed one
  // gives a mean off by several percent, so it is not used.
  const double b = 1.0;
  const double w_printed = (1 + std::erf(b)) / (b + b * std::erf(b) + std::exp(-2 * b) / std::sqrt(M_PI));
  const double N = 0.5 * w_printed * std::sqrt(M_PI) * (1 + std::erf(b));
  auto p = [&](double f) { return std::exp(-std::pow(f / w_printed - b, 2)) / N; };
  const double mean = jamkit::testing::simpson([&](double f) { return f * p(f); }, 0.0, 20.0, 20000);
  CHECK(std::abs(mean - 1.0) > 0.03);
  CHECK(network::ft_constraints(0.0).w == Approx(std::sqrt(M_PI)));  // b = 0: w = 1/(1/sqrt(pi))
  CHECK(network::ft_constraints(2.0).w ==
        Approx((1 + std::erf(2.0)) / (2 + 2 * std::erf(2.0) + std::exp(-4.0) / std::sqrt(M_PI))));
}

TEST_CASE("P(ft) with b to minus infinity tends to the exponential", "[network][fits][known-answer]") {
  // Asymptotics (docs/fits.md): w -> 2|b|, so P(f) -> exp(-f) up to O(1/b^2).
  const double b = -6.0;
  for (double f : {0.0, 0.5, 1.0, 2.0}) CHECK(network::ft_density(b, f) == Approx(std::exp(-f)).epsilon(0.05));
}

TEST_CASE("fn_density is normalised for unit-mean truth", "[network][fits][known-answer]") {
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const network::FnParameters p{t.nu, t.b, t.w, t.delta, t.N};
  CHECK(jamkit::testing::simpson([&](double f) { return network::fn_density(p, f); }, 0.0, 20.0, 100000) ==
        Approx(1.0).epsilon(1e-6));
  CHECK(network::fn_density(p, 1.3) == Approx(jamkit::testing::paper_form(0.5, t.b, 0.8, 1.7, 1.3) / t.N));
}

TEST_CASE("fit of the paper form recovers known parameters", "[network][fits][property]") {
  // delta ~ 1.7 as in the paper; 20000 contacts (about one state of the paper's N = 14,200 disks).
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const auto f = draw_paper_form(t, 20000, 42);
  auto opt = quick_options();
  opt.bins = 50;
  const auto rep = network::fit_normal_forces(f, opt);
  const auto& fit = rep.free;
  INFO("termination " << fit.termination << " chi2_red " << fit.chi2_red << " nu " << fit.value.nu << "+-"
                      << fit.error.nu << " b " << fit.value.b << "+-" << fit.error.b << " w " << fit.value.w
                      << "+-" << fit.error.w << " delta " << fit.value.delta << "+-" << fit.error.delta);
  REQUIRE(fit.converged);
  CHECK(std::abs(fit.value.delta - t.delta) < 4.0 * fit.error.delta);
  CHECK(std::abs(fit.value.b - t.b) < 4.0 * fit.error.b);
  CHECK(std::abs(fit.value.w - t.w) < 4.0 * fit.error.w);
  CHECK(std::abs(fit.value.nu - t.nu) < 4.0 * fit.error.nu);
  CHECK(fit.chi2_red < 2.0);
  CHECK(fit.norm_error < 0.01);
  CHECK(fit.mean_error < 0.01);
  // Both special cases are rejected by a wide margin, and the report says so.
  CHECK(rep.preferred == "free");
  CHECK(rep.exponential.delta_aic > 10.0);
  CHECK(rep.gaussian.delta_aic > 10.0);
  CHECK(rep.exponential.delta_chi2 == Approx(rep.exponential.delta_aic + 2.0));
}

TEST_CASE("model comparison picks the exponential for exponential data", "[network][fits][property]") {
  jamkit::testing::TestRng rng{7};
  std::vector<double> f(20000);
  for (auto& x : f) x = -std::log(rng.uniform());
  jamkit::testing::normalise_to_unit_mean(f);
  const auto rep = network::fit_normal_forces(f, quick_options());
  INFO("free delta " << rep.free.value.delta << "+-" << rep.free.error.delta << " exp dAIC "
                     << rep.exponential.delta_aic << " gauss dAIC " << rep.gaussian.delta_aic << " preferred "
                     << rep.preferred);
  REQUIRE(rep.exponential.converged);
  CHECK(rep.exponential.delta_aic < 4.0);  // no significant gain from a free delta
  CHECK(rep.gaussian.delta_aic > 20.0);  // decisive (Burnham & Anderson: > 10)
  CHECK(rep.preferred != "gaussian");
  CHECK(rep.exponential.chi2_red < 2.0);
  // For exponential data b runs to its lower bound, where b, w and N are nearly degenerate: the
  // free delta is loosely determined, and its reported error says so.
  CHECK(std::abs(rep.free.value.delta - 1.0) < 3.0 * rep.free.error.delta);
}

TEST_CASE("model comparison picks the Gaussian for Gaussian data", "[network][fits][property]") {
  // A Gaussian of mean 1 and standard deviation 0.35, truncated at 0 (probability 0.2%).
  jamkit::testing::TestRng rng{11};
  std::vector<double> f;
  while (f.size() < 20000)
    if (const double x = 1.0 + 0.35 * rng.normal(); x > 0.0) f.push_back(x);
  jamkit::testing::normalise_to_unit_mean(f);
  const auto rep = network::fit_normal_forces(f, quick_options());
  INFO("free delta " << rep.free.value.delta << "+-" << rep.free.error.delta << " exp dAIC "
                     << rep.exponential.delta_aic << " gauss dAIC " << rep.gaussian.delta_aic << " preferred "
                     << rep.preferred);
  REQUIRE(rep.gaussian.converged);
  CHECK(rep.gaussian.delta_aic < 4.0);
  CHECK(rep.exponential.delta_aic > 100.0);
  CHECK(rep.preferred != "exponential");
  CHECK(rep.gaussian.chi2_red < 2.0);
}

TEST_CASE("fit converges from broad to narrow distributions", "[network][fits][property]") {
  // Near jamming (broad, nearly exponential peak at small f) to compressed (narrow around 1).
  for (const auto& [nu, w, delta] : std::vector<std::tuple<double, double, double>>{
           {0.2, 1.2, 1.2}, {0.5, 0.8, 1.7}, {1.0, 0.6, 1.8}, {2.0, 0.4, 1.65}, {0.3, 0.3, 2.0}}) {
    const FnTruth t = jamkit::testing::unit_mean_truth(nu, w, delta);
    const auto f = draw_paper_form(t, 14000, 3);
    const auto rep = network::fit_normal_forces(f, quick_options());
    INFO("truth nu " << nu << " w " << w << " delta " << delta << ": " << rep.free.termination << " delta "
                     << rep.free.value.delta << "+-" << rep.free.error.delta << " chi2_red " << rep.free.chi2_red);
    CHECK(rep.free.converged);
    CHECK(rep.free.chi2_red < 2.0);
    CHECK(rep.free.norm_error < 0.02);
    CHECK(rep.free.mean_error < 0.02);
  }
}

TEST_CASE("few contacts give a finite fit or a stated reason", "[network][fits][unit]") {
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const auto f = draw_paper_form(t, 50, 5);
  const auto rep = network::fit_normal_forces(f, quick_options());
  CHECK(rep.bins_used == 8);  // 2 * 50^(1/3) = 7.4 -> 8
  CHECK(rep.free.termination != "not_run");
  if (rep.free.converged) {
    CHECK(std::isfinite(rep.free.chi2));
    CHECK(rep.free.value.w > 0.0);
  }
  const auto ft = network::fit_tangential_forces(f, quick_options());
  CHECK(ft.applicable);
  CHECK(ft.termination != "not_run");
}

TEST_CASE("identical forces are reported and not fitted", "[network][fits][unit]") {
  const std::vector<double> f(500, 1.0);
  const auto rep = network::fit_normal_forces(f, quick_options());
  CHECK_FALSE(rep.free.converged);
  CHECK(rep.free.termination == "identical_samples");
  CHECK(std::isnan(rep.free.value.delta));
  CHECK(rep.preferred == "none");
  const auto ft = network::fit_tangential_forces(f, quick_options());
  CHECK(ft.applicable);
  CHECK(ft.termination == "identical_samples");
}

TEST_CASE("empty tail bins keep the fit sound", "[network][fits][unit]") {
  // Range far past the data: the upper half of the bins is empty. With observed-count variances
  // they are kept with the variance of one count (they pull the tail to ~0) or dropped; Mighell's
  // weights keep them with variance 1 by construction. All recover delta.
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const auto f = draw_paper_form(t, 20000, 9);
  struct Rule {
    network::BinVariance variance;
    network::EmptyBins empty;
  };
  for (const Rule rule : {Rule{network::BinVariance::observed, network::EmptyBins::one_count},
                          Rule{network::BinVariance::observed, network::EmptyBins::drop},
                          Rule{network::BinVariance::mighell, network::EmptyBins::one_count}}) {
    auto opt = quick_options();
    opt.bins = 60;
    opt.range_max = 8.0;
    opt.variance = rule.variance;
    opt.empty_bins = rule.empty;
    const auto rep = network::fit_normal_forces(f, opt);
    int empty = 0;
    for (double c : rep.histogram.counts) empty += (c == 0.0);
    const bool dropped = rule.variance == network::BinVariance::observed && rule.empty == network::EmptyBins::drop;
    INFO("dropped " << dropped << " delta " << rep.free.value.delta << "+-" << rep.free.error.delta);
    CHECK(empty >= 20);
    REQUIRE(rep.free.converged);
    CHECK(std::abs(rep.free.value.delta - t.delta) < 4.0 * rep.free.error.delta);
    CHECK(rep.free.dof == (dropped ? 60 - empty - 5 : 55));
  }
}

TEST_CASE("frictionless state: the P(ft) fit is not applicable", "[network][fits][unit]") {
  const auto empty = network::fit_tangential_forces({}, quick_options());
  CHECK_FALSE(empty.applicable);
  CHECK(empty.termination == "not_applicable");
  const std::vector<double> zeros(100, 0.0);
  CHECK_FALSE(network::fit_tangential_forces(zeros, quick_options()).applicable);
}

TEST_CASE("a fit that cannot converge reports why", "[network][fits][unit]") {
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const auto f = draw_paper_form(t, 5000, 13);
  auto opt = quick_options();
  opt.max_iterations = 1;
  const auto rep = network::fit_normal_forces(f, opt);
  CHECK_FALSE(rep.free.converged);
  CHECK(rep.free.termination == "max_iterations");
  CHECK(rep.preferred == "none");
  CHECK(std::isnan(rep.exponential.delta_aic));
}

TEST_CASE("P(ft) fit recovers b from samples of its own form", "[network][fits][property]") {
  for (double b_true : {-1.0, 0.0, 0.5}) {
    const auto s = network::ft_constraints(b_true);
    auto f = jamkit::testing::sample_inverse_cdf(
        [&](double x) { return std::exp(-std::pow(x / s.w - b_true, 2)); }, s.w * (b_true + 8.0), 15000, 21);
    jamkit::testing::normalise_to_unit_mean(f);
    auto opt = quick_options();
    opt.bootstrap_resamples = 30;
    const auto rep = network::fit_tangential_forces(f, opt);
    INFO("b_true " << b_true << " b " << rep.b << "+-" << rep.b_error << " boot " << rep.bootstrap.b_error
                   << " chi2_red " << rep.chi2_red << " " << rep.termination);
    REQUIRE(rep.converged);
    CHECK(std::abs(rep.b - b_true) < 4.0 * rep.b_error);
    CHECK(rep.chi2_red < 2.0);
    CHECK(rep.w == Approx(network::ft_constraints(rep.b).w));
    CHECK(rep.bootstrap.converged == 30);
    CHECK(rep.bootstrap.b_error > 0.2 * rep.b_error);
    CHECK(rep.bootstrap.b_error < 5.0 * rep.b_error);
  }
}

TEST_CASE("bootstrap is seeded and agrees with the covariance errors", "[network][fits][property]") {
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  const auto f = draw_paper_form(t, 10000, 17);
  network::FitOptions opt;
  opt.bootstrap_resamples = 40;
  opt.seed = 99;
  const auto a = network::fit_normal_forces(f, opt);
  const auto b = network::fit_normal_forces(f, opt);
  REQUIRE(a.free.converged);
  CHECK(a.bootstrap.converged >= 36);
  CHECK(a.bootstrap.error.delta == b.bootstrap.error.delta);  // same seed, same bytes
  CHECK(a.bootstrap.seconds >= 0.0);
  // 40 resamples estimate a standard deviation to ~11%: a factor 3 either way is a loose check.
  CHECK(a.bootstrap.error.delta > a.free.error.delta / 3.0);
  CHECK(a.bootstrap.error.delta < a.free.error.delta * 3.0);
  opt.seed = 100;
  const auto c = network::fit_normal_forces(f, opt);
  CHECK(c.bootstrap.error.delta != a.bootstrap.error.delta);
}

TEST_CASE("fit options are validated", "[network][fits][unit]") {
  network::FitOptions o;
  o.bins = 2;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("fits.bins"));
  o = {};
  o.bootstrap_resamples = -1;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("fits.bootstrap_resamples"));
}

TEST_CASE("Mighell weights remove the low-count bias of observed-count weights", "[network][fits][property]") {
  // 200 bins on 28,000 contacts leave many tail bins with a few counts. With variance n_i the fit
  // is pulled below the low fluctuations (Neyman's chi2) and delta comes out too large; Mighell's
  // chi2_gamma is nearly unbiased (docs/benchmarks.md: +0.048 versus +0.008 over 20 states).
  // Mean over 6 states: standard error ~0.03/sqrt(6) = 0.012.
  const FnTruth t = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  double observed = 0.0, mighell = 0.0;
  const int states = 6;
  for (int s = 0; s < states; ++s) {
    const auto f = draw_paper_form(t, 28000, 500 + static_cast<std::uint64_t>(s));
    auto opt = quick_options();
    opt.bins = 200;
    opt.special_cases = false;
    opt.variance = network::BinVariance::observed;
    const auto a = network::fit_normal_forces(f, opt);
    opt.variance = network::BinVariance::mighell;
    const auto b = network::fit_normal_forces(f, opt);
    REQUIRE(a.free.converged);
    REQUIRE(b.free.converged);
    observed += a.free.value.delta / states;
    mighell += b.free.value.delta / states;
  }
  INFO("mean delta: observed " << observed << " mighell " << mighell << " truth " << t.delta);
  CHECK(observed - t.delta > 0.02);
  CHECK(std::abs(mighell - t.delta) < 0.03);
  CHECK(observed > mighell);
}
