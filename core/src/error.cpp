#include "jamkit/core/error.hpp"

#include <fmt/format.h>

namespace jamkit::core {

namespace {
// A value or field longer than this is cut in the message (a 1 MB TOML string, a whole line
// of a dump): its first kShown characters, "…" and its length.
constexpr std::size_t kMaxShown = 120, kShown = 80;

std::string cut(const std::string& s) {
  if (s.size() <= kMaxShown) return s;
  std::size_t n = kShown;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;  // not inside a UTF-8 character
  return fmt::format("{}… ({} characters)", s.substr(0, n), s.size());
}

std::string compose(const std::string& file, long line, const std::string& field,
                    const std::string& value, const std::string& rule) {
  std::string where = file.empty() ? std::string("<input>") : cut(file);
  if (line > 0) where += fmt::format(":{}", line);
  if (field.empty()) return fmt::format("{}: {}", where, rule);
  if (value.empty()) return fmt::format("{}: {}: {}", where, cut(field), rule);
  return fmt::format("{}: {} = {}: {}", where, cut(field), cut(value), rule);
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
