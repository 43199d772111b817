// Private to core: what the TOML readers (scene.cpp, study.cpp) share to name the line and the
// value exactly as the user wrote them in an InputError. Only files that include toml++ use it.
#pragma once

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace jamkit::core::toml_source {

// Where a TOML text comes from: its name for messages and its lines.
struct Source {
  std::string name;
  std::vector<std::string> lines;

  Source(std::string n, const std::string& text) : name(std::move(n)) {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
};

inline long line_of(const toml::node& n) { return static_cast<long>(n.source().begin.line); }

// The node's text as written (one-line values), else a placeholder.
inline std::string node_text(const toml::node& n, const Source& src) {
  const auto& r = n.source();
  if (r.begin.line == r.end.line && r.begin.line >= 1 && r.begin.line <= src.lines.size()) {
    const std::string& l = src.lines[r.begin.line - 1];
    const std::size_t a = r.begin.column - 1, b = std::min<std::size_t>(r.end.column - 1, l.size());
    if (a < b) return l.substr(a, b - a);
  }
  if (n.is_table()) return "{table}";
  if (n.is_array()) return "[array]";
  return "?";
}

}  // namespace jamkit::core::toml_source
