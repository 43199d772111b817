// jamkit::core errors and exit codes.
//
// Three kinds of failure, never mixed (ARCHITECTURE.md, Errors):
//   * broken programmer contracts  -> assert / JAMKIT_ASSERT
//   * bad user input (files, flags, scene values) -> InputError, thrown at the boundary,
//     naming file, line, field and value
//   * numerical outcomes (not converged, singular, infeasible) -> fields of a Report
//
//   throw InputError("run.toml", 12, "contact.friction", "-0.1", "must be >= 0");
//   // what(): run.toml:12: contact.friction = -0.1: must be >= 0
// File, field and value longer than 120 characters are cut in what() (first 80, "…", length).
#pragma once

#include <stdexcept>
#include <string>

namespace jamkit::core {


class InputError : public std::runtime_error {
 public:
  // line = 0 when the input has no lines (an HDF5 attribute, a flag).
  InputError(std::string file, long line, std::string field, std::string value, std::string rule);

  const std::string& file() const noexcept { return file_; }
  long line() const noexcept { return line_; }
  const std::string& field() const noexcept { return field_; }
  const std::string& value() const noexcept { return value_; }
  const std::string& rule() const noexcept { return rule_; }

 private:
  std::string file_;
  long line_;
  std::string field_;
  std::string value_;
  std::string rule_;
};

// Formats a double so that an error message shows the value the user wrote (or nan/inf).
std::string format_value(double v);

}  // namespace jamkit::core
