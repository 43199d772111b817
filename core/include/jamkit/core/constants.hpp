// jamkit::core constants shared by every module: the one NaN of the project (unfilled report
// fields, "unknown" attributes), so no module defines its own.
#pragma once

#include <limits>

namespace jamkit::core {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace jamkit::core
