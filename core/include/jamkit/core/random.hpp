// jamkit::core random numbers: splitmix64 (Steele, Lea, Flood, OOPSLA 2014), the same stream on
// every platform, and an unbiased bounded draw (Lemire 2019, "Fast random integer generation in
// an interval": multiply-shift with rejection of the few low products that would bias it).
//
//   core::SplitMix64 rng{seed};
//   std::uint64_t k = rng.bounded(n);   // uniform in [0, n), exactly
//   double u = rng.uniform();           // uniform in [0, 1), 53 bits
#pragma once

#include <cstdint>

namespace jamkit::core {

struct SplitMix64 {
  std::uint64_t state = 0;

  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

  // Uniform in [0, n) without bias (n >= 1). The high word of next() * n is the draw; a low
  // word below 2^64 mod n marks one of the 2^64 mod n products that would make some values
  // more likely, and is redrawn (probability < n / 2^64).
  std::uint64_t bounded(std::uint64_t n) {
    __extension__ typedef unsigned __int128 U128;  // GCC/Clang: 64 x 64 -> 128 multiply
    U128 m = static_cast<U128>(next()) * n;
    auto low = static_cast<std::uint64_t>(m);
    if (low < n) {
      const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
      while (low < threshold) {
        m = static_cast<U128>(next()) * n;
        low = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64);
  }

  // Uniform in [0, 1) from the top 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

}  // namespace jamkit::core
