// jamkit::core wall-clock timing of phases: the one `seconds_since` of the project.
//
//   const auto t0 = core::Clock::now();
//   ...;
//   report.build_s = core::seconds_since(t0);
#pragma once

#include <chrono>

namespace jamkit::core {

using Clock = std::chrono::steady_clock;

// Seconds of wall time since t0 (monotonic clock).
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace jamkit::core
