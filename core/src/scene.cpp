#include "jamkit/core/scene.hpp"

#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "jamkit/core/error.hpp"
#include "toml_source.hpp"

namespace jamkit::core {

const char* to_string(ContactLaw law) { return law == ContactLaw::linear ? "linear" : "hertz"; }
const char* to_string(Relaxer r) { return r == Relaxer::fire ? "fire" : "damped"; }
const char* to_string(RadiusDistribution d) {
  return d == RadiusDistribution::uniform ? "uniform" : "bidisperse";
}

namespace {

using toml_source::line_of;
using toml_source::node_text;
using toml_source::Source;

// One scene key: where it goes and how it is checked. Adding a key is one entry in keys().
struct Key {
  const char* table;
  const char* name;
  std::function<void(Scene&, const toml::node&, const Source& src)> read;
};

[[noreturn]] void fail(const Source& src, const toml::node& n, const std::string& key,
                       const std::string& rule) {
  throw InputError(src.name, line_of(n), key, node_text(n, src), rule);
}

double get_double(const toml::node& n, const Source& src, const std::string& key) {
  if (auto v = n.value_exact<double>()) return *v;
  if (auto v = n.value_exact<std::int64_t>()) return static_cast<double>(*v);
  fail(src, n, key, "expected a number");
}

std::int64_t get_int(const toml::node& n, const Source& src, const std::string& key) {
  if (auto v = n.value_exact<std::int64_t>()) return *v;
  fail(src, n, key, "expected an integer");
}

std::string get_string(const toml::node& n, const Source& src, const std::string& key) {
  if (auto v = n.value_exact<std::string>()) return *v;
  fail(src, n, key, "expected a string");
}

// Numeric key with a range check: [lo, hi], open at an end when *_open.
Key real_key(const char* table, const char* name, double lo, bool lo_open, double hi, bool hi_open,
             std::function<void(Scene&, double)> set) {
  return {table, name, [=](Scene& s, const toml::node& n, const Source& src) {
            const std::string key = fmt::format("{}.{}", table, name);
            const double v = get_double(n, src, key);
            if (!std::isfinite(v)) fail(src, n, key, "must be finite");
            const bool below = lo_open ? !(v > lo) : !(v >= lo);
            const bool above = hi_open ? !(v < hi) : !(v <= hi);
            if (below || above)
              fail(src, n, key,
                   fmt::format("must be in {}{:g}, {:g}{}", lo_open ? "(" : "[", lo, hi,
                               hi_open ? ")" : "]"));
            set(s, v);
          }};
}

Key int_key(const char* table, const char* name, std::int64_t lo, std::int64_t hi,
            std::function<void(Scene&, std::int64_t)> set) {
  return {table, name, [=](Scene& s, const toml::node& n, const Source& src) {
            const std::string key = fmt::format("{}.{}", table, name);
            const std::int64_t v = get_int(n, src, key);
            if (v < lo || v > hi) fail(src, n, key, fmt::format("must be in [{}, {}]", lo, hi));
            set(s, v);
          }};
}

template <class E>
Key enum_key(const char* table, const char* name, std::vector<std::pair<const char*, E>> choices,
             std::function<void(Scene&, E)> set) {
  return {table, name, [=](Scene& s, const toml::node& n, const Source& src) {
            const std::string key = fmt::format("{}.{}", table, name);
            const std::string v = get_string(n, src, key);
            std::string names;
            for (const auto& [c, e] : choices) {
              if (v == c) return set(s, e);
              names += names.empty() ? fmt::format("\"{}\"", c) : fmt::format(", \"{}\"", c);
            }
            fail(src, n, key, "expected one of " + names);
          }};
}

constexpr double kInf = std::numeric_limits<double>::infinity();

const std::vector<Key>& keys() {
  static const std::vector<Key> k = {
      int_key("system", "n_particles", 2, 100'000'000,
              [](Scene& s, std::int64_t v) { s.system.n_particles = static_cast<int>(v); }),
      enum_key<RadiusDistribution>(
          "system", "radius_distribution",
          {{"uniform", RadiusDistribution::uniform}, {"bidisperse", RadiusDistribution::bidisperse}},
          [](Scene& s, RadiusDistribution v) { s.system.radius_distribution = v; }),
      // Radii are in units of the mean radius (docs/scenes.md): far from 1 the masses r^2 and
      // inertias r^4 / 2 leave double range (1e200: dt = inf) or the fixed Verlet skin (0.3)
      // holds thousands of pairs per disk.
      real_key("system", "radius_min", 1e-3, false, 1e3, false,
               [](Scene& s, double v) { s.system.radius_min = v; }),
      real_key("system", "radius_max", 1e-3, false, 1e3, false,
               [](Scene& s, double v) { s.system.radius_max = v; }),
      real_key("system", "aspect_ratio", 0.0, true, kInf, true,
               [](Scene& s, double v) { s.system.aspect_ratio = v; }),
      real_key("system", "initial_packing_fraction", 1e-4, false, kMaxRandomPlacementFraction, false,
               [](Scene& s, double v) { s.system.initial_packing_fraction = v; }),
      int_key("system", "seed", 0, std::numeric_limits<std::int64_t>::max(),
              [](Scene& s, std::int64_t v) { s.system.seed = static_cast<std::uint64_t>(v); }),

      enum_key<ContactLaw>("contact", "law",
                           {{"linear", ContactLaw::linear}, {"hertz", ContactLaw::hertz}},
                           [](Scene& s, ContactLaw v) { s.contact.law = v; }),
      // kn only sets the unit of time, sqrt(m / kn); beyond [1e-12, 1e12] squared forces and
      // residuals at small overlaps leave the normal double range (1e308 overflowed to a
      // "converged" state with residual inf, 1e-308 underflowed).
      real_key("contact", "kn", 1e-12, false, 1e12, false, [](Scene& s, double v) { s.contact.kn = v; }),
      real_key("contact", "kt_over_kn", 0.0, true, 100.0, false,
               [](Scene& s, double v) { s.contact.kt_over_kn = v; }),
      real_key("contact", "friction", 0.0, false, kInf, true,
               [](Scene& s, double v) { s.contact.friction = v; }),
      real_key("contact", "damping_normal", 0.0, false, 1e12, false,
               [](Scene& s, double v) { s.contact.damping_normal = v; }),
      real_key("contact", "damping_tangential", 0.0, false, 1e12, false,
               [](Scene& s, double v) { s.contact.damping_tangential = v; }),

      real_key("protocol", "tol", 0.0, true, 1.0, false, [](Scene& s, double v) { s.protocol.tol = v; }),
      real_key("protocol", "target_mean_overlap", 0.0, false, 1.0, false,
               [](Scene& s, double v) { s.protocol.target_mean_overlap = v; }),
      real_key("protocol", "first_mean_overlap", 0.0, true, 1.0, false,
               [](Scene& s, double v) { s.protocol.first_mean_overlap = v; }),
      real_key("protocol", "first_state_max_overlap", 0.0, false, 1.0, false,
               [](Scene& s, double v) { s.protocol.first_state_max_overlap = v; }),
      int_key("protocol", "states_per_decade", 1, 1000,
              [](Scene& s, std::int64_t v) { s.protocol.states_per_decade = static_cast<int>(v); }),
      enum_key<Relaxer>("protocol", "relaxer", {{"fire", Relaxer::fire}, {"damped", Relaxer::damped}},
                        [](Scene& s, Relaxer v) { s.protocol.relaxer = v; }),
      real_key("protocol", "dt", 0.0, false, kInf, true, [](Scene& s, double v) { s.protocol.dt = v; }),
      int_key("protocol", "max_relax_steps", 1, std::numeric_limits<std::int64_t>::max(),
              [](Scene& s, std::int64_t v) { s.protocol.max_relax_steps = static_cast<long>(v); }),
      int_key("protocol", "max_states", 1, 1'000'000,
              [](Scene& s, std::int64_t v) { s.protocol.max_states = static_cast<int>(v); }),

      {"start", "from",
       [](Scene& s, const toml::node& n, const Source& src) {
         s.start.from = get_string(n, src, "start.from");
       }},
      int_key("start", "state", -1, std::numeric_limits<int>::max(),
              [](Scene& s, std::int64_t v) { s.start.state = static_cast<int>(v); }),
  };
  return k;
}

// Checks that involve several keys, after all keys are read.
void cross_check(const Scene& s, const toml::table& root, const Source& src) {
  auto fail_at = [&](const char* table, const char* name, const std::string& rule) {
    const std::string key = fmt::format("{}.{}", table, name);
    if (auto t = root[table].as_table())
      if (auto n = t->get(name)) fail(src, *n, key, rule);
    throw InputError(src.name, 0, key, "", rule);  // a default conflicts with a given key
  };
  if (s.system.radius_min > s.system.radius_max)
    fail_at("system", "radius_min",
            fmt::format("must not exceed system.radius_max = {}", s.system.radius_max));
  if (s.protocol.target_mean_overlap > 0.0 &&
      s.protocol.first_mean_overlap > s.protocol.target_mean_overlap)
    fail_at("protocol", "first_mean_overlap",
            fmt::format("must not exceed protocol.target_mean_overlap = {}",
                        s.protocol.target_mean_overlap));
  if (s.protocol.first_state_max_overlap > 0.0 &&
      s.protocol.first_state_max_overlap < s.protocol.first_mean_overlap)
    fail_at("protocol", "first_state_max_overlap",
            fmt::format("must be 0 (off) or at least protocol.first_mean_overlap = {}",
                        s.protocol.first_mean_overlap));
}

}  // namespace

Scene parse_scene(std::string_view text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source, static_cast<long>(e.source().begin.line), "", "",
                     std::string(e.description()));
  }
  Scene s;
  s.source = source;
  s.text = std::string(text);
  const Source src(source, s.text);

  for (auto&& [tkey, tnode] : root) {
    const std::string tname(tkey.str());
    const auto* table = tnode.as_table();
    bool known_table = false;
    for (const auto& k : keys()) known_table = known_table || tname == k.table;
    if (!known_table)
      throw InputError(source, line_of(tnode), tname, "",
                       "unknown table (known: system, contact, protocol, start)");
    if (!table) fail(src, tnode, tname, "expected a table");
    for (auto&& [key, node] : *table) {
      const std::string name(key.str());
      const Key* found = nullptr;
      for (const auto& k : keys())
        if (tname == k.table && name == k.name) found = &k;
      if (!found) {
        std::string known;
        for (const auto& k : keys())
          if (tname == k.table) known += (known.empty() ? "" : ", ") + std::string(k.name);
        throw InputError(source, line_of(node), tname + "." + name, node_text(node, src),
                         "unknown key (known in [" + tname + "]: " + known + ")");
      }
      found->read(s, node, src);
      s.key_lines[tname + "." + name] = line_of(node);
    }
  }
  cross_check(s, root, src);
  return s;
}

long Scene::line_of(std::string_view key) const {
  const auto it = key_lines.find(key);
  return it == key_lines.end() ? 0 : it->second;
}

std::string Scene::value_text(std::string_view key) const {
  const long line = line_of(key);
  if (line <= 0) return "";
  std::istringstream lines(text);
  std::string l;
  for (long k = 0; k < line && std::getline(lines, l); ++k) {
  }
  const std::size_t eq = l.find('=');
  if (eq == std::string::npos) return "";
  std::string v = l.substr(eq + 1);
  const std::size_t hash = v.find('#');
  if (hash != std::string::npos) v.resize(hash);
  const std::size_t a = v.find_first_not_of(" \t"), b = v.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : v.substr(a, b - a + 1);
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "", "cannot open scene file");
  std::ostringstream buf;
  buf << in.rdbuf();
  return parse_scene(buf.str(), path);
}

}  // namespace jamkit::core
