// What accuracy costs in time for the distribution fits (docs/benchmarks.md, "Fits").
//
// Synthetic states of the paper's form (nu = 0.5, w = 0.8, delta = 1.7, b from unit mean), with
// as many contacts as a state of the paper's N = 14,200 disks (z ~ 4: ~28,000 contacts):
//   1. bins: spread of delta and b over independent samples (the real stability), the mean
//      reported standard error, the bias, chi2_red and the seconds per fit (three fits);
//   2. bootstrap resamples: the bootstrap error of delta and b, how much it varies between
//      seeds (the precision of the error estimate itself), and the seconds.
//   build/bench/bench_fits [contacts] [samples]
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <fmt/format.h>

#include "jamkit/network/fits.hpp"
#include "network/fits_synthetic.hpp"

using namespace jamkit;

namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = v.size() > 1 ? std::sqrt(s.sd / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t contacts = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 28000;
  const int samples = argc > 2 ? std::atoi(argv[2]) : 20;
  const auto truth = jamkit::testing::unit_mean_truth(0.5, 0.8, 1.7);
  std::vector<std::vector<double>> data;
  for (int s = 0; s < samples; ++s) {
    auto v = jamkit::testing::sample_inverse_cdf(
        [&](double f) { return jamkit::testing::paper_form(truth.nu, truth.b, truth.w, truth.delta, f); }, 15.0,
        contacts, 1000 + static_cast<std::uint64_t>(s));
    jamkit::testing::normalise_to_unit_mean(v);
    data.push_back(std::move(v));
  }
  fmt::print("truth: nu {} w {} delta {} b {:.4f}; {} contacts, {} independent samples\n\n", truth.nu, truth.w,
             truth.delta, truth.b, contacts, samples);

  fmt::print("| weights | bins | converged | delta mean | delta spread | delta error (reported) | b mean | b spread | "
             "b error (reported) | chi2_red | dAIC gauss | s per state |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (auto variance : {network::BinVariance::observed, network::BinVariance::mighell}) {
    for (int bins : {0, 10, 20, 30, 50, 80, 120, 200}) {
      std::vector<double> delta, b, ed, eb, chi, daic, sec;
      int conv = 0, used = 0;
      for (const auto& v : data) {
        network::FitOptions opt;
        opt.bins = bins;
        opt.variance = variance;
        opt.bootstrap_resamples = 0;
        const auto rep = network::fit_normal_forces(v, opt);
        used = rep.bins_used;
        sec.push_back(rep.fit_seconds);
        if (!rep.free.converged) continue;
        ++conv;
        delta.push_back(rep.free.value.delta);
        b.push_back(rep.free.value.b);
        ed.push_back(rep.free.error.delta);
        eb.push_back(rep.free.error.b);
        chi.push_back(rep.free.chi2_red);
        daic.push_back(rep.gaussian.delta_aic);
      }
      const std::string label = bins == 0 ? fmt::format("auto ({})", used) : std::to_string(bins);
      fmt::print("| {} | {} | {}/{} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.2f} | {:.0f} | {:.4f} |\n",
                 variance == network::BinVariance::observed ? "observed" : "mighell", label, conv, samples,
                 stats(delta).mean, stats(delta).sd, stats(ed).mean, stats(b).mean, stats(b).sd, stats(eb).mean,
                 stats(chi).mean, stats(daic).mean, stats(sec).mean);
    }
  }

  fmt::print("\n| resamples | delta error (bootstrap) | its spread over seeds | b error (bootstrap) | its spread "
             "| s per state |\n");
  fmt::print("|---:|---:|---:|---:|---:|---:|\n");
  const int seeds = 5;
  for (int resamples : {10, 30, 100, 300}) {
    std::vector<double> ed, eb, sec;
    for (int s = 0; s < seeds; ++s) {
      network::FitOptions opt;
      opt.bootstrap_resamples = resamples;
      opt.seed = 77 + static_cast<std::uint64_t>(s);
      const auto rep = network::fit_normal_forces(data[0], opt);
      ed.push_back(rep.bootstrap.error.delta);
      eb.push_back(rep.bootstrap.error.b);
      sec.push_back(rep.bootstrap.seconds + rep.fit_seconds);
    }
    fmt::print("| {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", resamples, stats(ed).mean, stats(ed).sd,
               stats(eb).mean, stats(eb).sd, stats(sec).mean);
  }
  return 0;
}
