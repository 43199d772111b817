// solvers::solve_least_squares: closed-form weighted regression, bounds, degeneracy, failures.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamkit/core/error.hpp"
#include "jamkit/solvers/least_squares.hpp"

using namespace jamkit;

namespace {

// y = a + c x with known sigma_i; the weighted normal equations give the answer in closed form.
struct Line {
  std::vector<double> x = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  std::vector<double> y = {1.1, 2.9, 5.2, 7.1, 8.8, 11.3};
  std::vector<double> sigma = {0.1, 0.2, 0.1, 0.3, 0.2, 0.1};
  solvers::LeastSquaresProblem problem(bool analytic) const {
    solvers::LeastSquaresProblem p;
    p.n_residuals = x.size();
    p.n_parameters = 2;
    p.residuals = [this](std::span<const double> q, std::span<double> r) {
      for (std::size_t i = 0; i < x.size(); ++i) r[i] = q[0] + q[1] * x[i] - y[i];
      return true;
    };
    if (analytic)
      p.jacobian = [this](std::span<const double>, std::span<double> J) {
        for (std::size_t i = 0; i < x.size(); ++i) J[2 * i] = 1.0, J[2 * i + 1] = x[i];
        return true;
      };
    for (double s : sigma) p.weights.push_back(1.0 / (s * s));
    return p;
  }
};

}  // namespace

TEST_CASE("weighted straight line matches the normal equations", "[solvers][least_squares][known-answer]") {
  const Line line;
  // S = sum w, Sx = sum w x, Sxx = sum w x^2, Sy, Sxy; D = S Sxx - Sx^2.
  double S = 0, Sx = 0, Sxx = 0, Sy = 0, Sxy = 0;
  for (std::size_t i = 0; i < line.x.size(); ++i) {
    const double w = 1.0 / (line.sigma[i] * line.sigma[i]);
    S += w, Sx += w * line.x[i], Sxx += w * line.x[i] * line.x[i], Sy += w * line.y[i], Sxy += w * line.x[i] * line.y[i];
  }
  const double D = S * Sxx - Sx * Sx;
  const double a = (Sxx * Sy - Sx * Sxy) / D, c = (S * Sxy - Sx * Sy) / D;
  double chi2 = 0;
  for (std::size_t i = 0; i < line.x.size(); ++i)
    chi2 += std::pow((a + c * line.x[i] - line.y[i]) / line.sigma[i], 2);
  for (bool analytic : {true, false}) {
    INFO("analytic Jacobian: " << analytic);
    const std::vector<double> x0 = {0.0, 0.0};
    const auto rep = solvers::solve_least_squares(line.problem(analytic), x0, {});
    REQUIRE(rep.converged);
    CHECK(rep.analytic_jacobian == analytic);
    CHECK(rep.parameters[0] == Approx(a).epsilon(1e-7));
    CHECK(rep.parameters[1] == Approx(c).epsilon(1e-7));
    CHECK(rep.chi2 == Approx(chi2).epsilon(1e-7));
    CHECK(rep.dof == 4);
    CHECK(rep.chi2_reduced == Approx(chi2 / 4).epsilon(1e-7));
    // Covariance of weighted regression: Var a = Sxx/D, Var c = S/D, Cov = -Sx/D.
    CHECK(rep.covariance[0] == Approx(Sxx / D).epsilon(1e-6));
    CHECK(rep.covariance[3] == Approx(S / D).epsilon(1e-6));
    CHECK(rep.covariance[1] == Approx(-Sx / D).epsilon(1e-6));
    CHECK(rep.standard_errors[1] == Approx(std::sqrt(S / D)).epsilon(1e-6));
    CHECK(rep.covariance_rank == 2);
    CHECK(rep.seconds >= 0.0);
  }
}

TEST_CASE("exponential decay: analytic and finite-difference Jacobians agree", "[solvers][least_squares][property]") {
  // y = A exp(-k t), exact data with A = 3, k = 0.7: zero residual at the solution.
  std::vector<double> t, y;
  for (int i = 0; i < 20; ++i) t.push_back(0.25 * i), y.push_back(3.0 * std::exp(-0.7 * 0.25 * i));
  solvers::LeastSquaresProblem p;
  p.n_residuals = t.size();
  p.n_parameters = 2;
  p.residuals = [&](std::span<const double> q, std::span<double> r) {
    for (std::size_t i = 0; i < t.size(); ++i) r[i] = q[0] * std::exp(-q[1] * t[i]) - y[i];
    return true;
  };
  p.bounds = {{0.0, INFINITY}, {0.0, 10.0}};
  const std::vector<double> x0 = {1.0, 2.0};
  const auto fd = solvers::solve_least_squares(p, x0, {});
  p.jacobian = [&](std::span<const double> q, std::span<double> J) {
    for (std::size_t i = 0; i < t.size(); ++i) {
      J[2 * i] = std::exp(-q[1] * t[i]);
      J[2 * i + 1] = -q[0] * t[i] * std::exp(-q[1] * t[i]);
    }
    return true;
  };
  const auto an = solvers::solve_least_squares(p, x0, {});
  for (const auto* rep : {&fd, &an}) {
    REQUIRE(rep->converged);
    CHECK(rep->parameters[0] == Approx(3.0).epsilon(1e-7));
    CHECK(rep->parameters[1] == Approx(0.7).epsilon(1e-7));
    CHECK(rep->chi2 < 1e-12);
  }
  CHECK(an.jacobian_evaluations > 0);
  CHECK(fd.jacobian_evaluations == 0);
  CHECK(fd.residual_evaluations > an.residual_evaluations);
}

TEST_CASE("an optimum outside the box ends on the bound and is flagged", "[solvers][least_squares][unit]") {
  const Line line;  // slope ~2; allow at most 1.5
  auto p = line.problem(true);
  p.bounds = {{-INFINITY, INFINITY}, {0.0, 1.5}};
  const std::vector<double> x0 = {0.0, 1.0};
  const auto rep = solvers::solve_least_squares(p, x0, {});
  CHECK(rep.parameters[1] == Approx(1.5).margin(1e-6));
  CHECK(rep.parameters[1] <= 1.5);
  CHECK(rep.at_bound[1]);
  CHECK_FALSE(rep.at_bound[0]);
  CHECK(std::isnan(rep.standard_errors[1]));
  CHECK(std::isfinite(rep.standard_errors[0]));
}

TEST_CASE("parameters entering only as a product are undetermined", "[solvers][least_squares][unit]") {
  // y = (a c) x: only a c is determined; the covariance has rank 1 and both errors are NaN.
  std::vector<double> x = {1, 2, 3, 4}, y = {2.1, 3.9, 6.2, 7.9};
  solvers::LeastSquaresProblem p;
  p.n_residuals = 4;
  p.n_parameters = 2;
  p.residuals = [&](std::span<const double> q, std::span<double> r) {
    for (std::size_t i = 0; i < 4; ++i) r[i] = q[0] * q[1] * x[i] - y[i];
    return true;
  };
  const std::vector<double> x0 = {1.0, 1.0};
  const auto rep = solvers::solve_least_squares(p, x0, {});
  CHECK(rep.parameters[0] * rep.parameters[1] == Approx(2.0).epsilon(0.05));
  CHECK(rep.covariance_rank == 1);
  CHECK(std::isnan(rep.standard_errors[0]));
  CHECK(std::isnan(rep.standard_errors[1]));
}

TEST_CASE("failures are reported, never thrown", "[solvers][least_squares][unit]") {
  const Line line;
  const std::vector<double> x0 = {0.0, 0.0};
  solvers::LeastSquaresOptions one;
  one.max_iterations = 1;
  // A curved problem cannot converge in one iteration from far away.
  solvers::LeastSquaresProblem curved;
  curved.n_residuals = 10;
  curved.n_parameters = 1;
  curved.residuals = [](std::span<const double> q, std::span<double> r) {
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = std::exp(q[0] * static_cast<double>(i) * 0.1) - 2.0;
    return true;
  };
  const std::vector<double> far = {5.0};
  const auto maxit = solvers::solve_least_squares(curved, far, one);
  CHECK_FALSE(maxit.converged);
  CHECK(maxit.termination == solvers::Termination::max_iterations);
  CHECK(std::isfinite(maxit.chi2));

  auto bad = line.problem(true);
  bad.residuals = [](std::span<const double>, std::span<double> r) {
    r[0] = std::nan("");
    return true;
  };
  const auto nan = solvers::solve_least_squares(bad, x0, {});
  CHECK(nan.termination == solvers::Termination::evaluation_failed);
  CHECK_FALSE(nan.converged);
  CHECK(solvers::to_string(nan.termination) == "evaluation_failed");  // std::string: compares text

  auto few = line.problem(true);
  few.n_parameters = 7;  // more parameters than residuals
  const std::vector<double> x7(7, 0.0);
  CHECK(solvers::solve_least_squares(few, x7, {}).termination == solvers::Termination::invalid_problem);

}

TEST_CASE("bad least-squares options are bad input (core::InputError, exit 2), naming field and value", "[solvers][least_squares][unit]") {
  // Was std::invalid_argument, which the command reports as an internal error (exit 1).
  solvers::LeastSquaresOptions o;
  o.xtol = 0.0;
  CHECK_THROWS_AS(o.validate(), core::InputError);
  o = {};
  o.max_iterations = 0;
  try {
    o.validate();
    FAIL("max_iterations = 0 accepted");
  } catch (const core::InputError& e) {
    CHECK(e.field() == "least_squares.max_iterations");
    CHECK(e.value() == "0");
  }
  const Line line;
  const std::vector<double> x0 = {0.0, 0.0};
  CHECK_THROWS_AS(solvers::solve_least_squares(line.problem(true), x0, o), core::InputError);
}
