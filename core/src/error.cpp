#include "jamkit/core/error.hpp"

#include <fmt/format.h>

namespace jamkit::core {

namespace {
std::string compose(const std::string& file, long line, const std::string& field,
                    const std::string& value, const std::string& rule) {
  std::string where = file.empty() ? std::string("<input>") : file;
  if (line > 0) where += fmt::format(":{}", line);
  if (field.empty()) return fmt::format("{}: {}", where, rule);
  if (value.empty()) return fmt::format("{}: {}: {}", where, field, rule);
  return fmt::format("{}: {} = {}: {}", where, field, value, rule);
}
}  // namespace

InputError::InputError(std::string file, long line, std::string field, std::string value,
                       std::string rule)
    : std::runtime_error(compose(file, line, field, value, rule)),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

std::string format_value(double v) { return fmt::format("{}", v); }

}  // namespace jamkit::core
