// The small concepts every module shares (kNaN in packing.hpp, timer.hpp, random.hpp,
// termination.hpp): one definition each.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <thread>
#include <vector>

#include "jamkit/core/packing.hpp"  // core::kNaN
#include "jamkit/core/random.hpp"
#include "jamkit/core/termination.hpp"
#include "jamkit/core/timer.hpp"

using namespace jamkit;

TEST_CASE("splitmix64 gives the reference stream", "[unit][known-answer]") {
  // Steele, Lea, Flood's reference implementation seeded with 0 (and 1234567).
  core::SplitMix64 a{0};
  CHECK(a.next() == 0xE220A8397B1DCDAFull);
  CHECK(a.next() == 0x6E789E6AA1B965F4ull);
  CHECK(a.next() == 0x06C45D188009454Full);
  core::SplitMix64 b{1234567};
  CHECK(b.next() == 6457827717110365317ull);
  CHECK(b.next() == 3203168211198807973ull);
}

TEST_CASE("bounded draws are in range, uniform, and equal the multiply-shift draw unless rejected", "[unit][property]") {
  core::SplitMix64 rng{7};
  for (std::uint64_t n : {1ull, 2ull, 3ull, 1000ull, (1ull << 63) + 1ull, ~0ull})
    for (int k = 0; k < 1000; ++k) CHECK(rng.bounded(n) < n);
  // n = 2^63 + 1: 2^64 mod n = 2^63 - 1, so about half of the raw draws are rejected; the
  // accepted ones are uniform: P(k < 2^62) = 2^62 / n = 1/2, within 5 standard errors.
  const std::uint64_t big = (1ull << 63) + 1ull;
  int below = 0;
  const int draws = 20000;
  for (int k = 0; k < draws; ++k) below += rng.bounded(big) < (1ull << 62);
  CHECK(std::abs(below / static_cast<double>(draws) - 0.5) < 5.0 * std::sqrt(0.25 / draws));
  // Small n: every value equally often (chi-square with 5 degrees of freedom below 25).
  std::vector<int> count(6, 0);
  const int m = 60000;
  for (int k = 0; k < m; ++k) ++count[static_cast<std::size_t>(rng.bounded(6))];
  double chi2 = 0.0;
  for (int c : count) chi2 += (c - m / 6.0) * (c - m / 6.0) / (m / 6.0);
  CHECK(chi2 < 25.0);
  // Without rejection (low word >= n) the draw is the high word of next() * n.
  core::SplitMix64 x{99}, y{99};
  for (int k = 0; k < 1000; ++k) {
    __extension__ typedef unsigned __int128 U128;
    const std::uint64_t n = 1000003;
    const U128 prod = static_cast<U128>(y.next()) * n;
    REQUIRE(static_cast<std::uint64_t>(prod) >= n);  // no rejection for this seed and n
    CHECK(x.bounded(n) == static_cast<std::uint64_t>(prod >> 64));
  }
  const double u = rng.uniform();
  CHECK(u >= 0.0);
  CHECK(u < 1.0);
}

TEST_CASE("termination names round-trip and group the converged ones", "[unit]") {
  for (int k = 0; k <= static_cast<int>(core::Termination::backend_error); ++k) {
    const auto t = static_cast<core::Termination>(k);
    const auto back = core::parse_termination(core::to_string(t));
    REQUIRE(back.has_value());
    CHECK(*back == t);
  }
  CHECK(core::to_string(core::Termination::small_step) == "small_step");
  CHECK(core::to_string(core::Termination::optimal) == "optimal");
  CHECK(core::converged(core::Termination::acceptable));
  CHECK_FALSE(core::converged(core::Termination::max_iterations));
  CHECK_FALSE(core::parse_termination("no such thing").has_value());
}

TEST_CASE("kNaN and seconds_since", "[unit]") {
  CHECK(std::isnan(core::kNaN));
  const auto t0 = core::Clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double s = core::seconds_since(t0);
  CHECK(s >= 0.019);
  CHECK(s < 5.0);
}
