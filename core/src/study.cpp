#include "jamkit/core/study.hpp"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "jamkit/core/error.hpp"
#include "toml_source.hpp"

namespace jamkit::core {

std::size_t Study::n_runs() const {
  std::size_t n = 0;
  for (const auto& s : scenes) n += s.runs.size();
  return n;
}

namespace {

using toml_source::line_of;
using toml_source::node_text;
using toml_source::Source;

[[noreturn]] void fail(const Source& src, const toml::node& n, const std::string& key, const std::string& rule) {
  throw InputError(src.name, line_of(n), key, node_text(n, src), rule);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "", "cannot open file");
  std::ostringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

// One overridden scene key: its dotted name, the study file's node (for messages), the value.
struct Override {
  std::string key;  // "system.n_particles"
  const toml::node* node;
};

// Flattens a `set` table into dotted keys (system.n_particles = 200 is a nested table in TOML).
void collect_overrides(const toml::table& t, const std::string& prefix, const Source& src,
                       const std::string& where, std::vector<Override>& out) {
  for (auto&& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = v.as_table()) {
      if (prefix.empty()) {
        collect_overrides(*sub, key, src, where, out);
        continue;
      }
      fail(src, v, where + "." + key, "a scene key's value, not a table, is expected here");
    }
    if (prefix.empty()) fail(src, v, where + "." + key, "expected TABLE.KEY = value (e.g. system.n_particles = 200)");
    if (key == "system.seed") fail(src, v, where + "." + key, "seeds are set by `seeds`, not overridden");
    out.push_back({key, &v});
  }
}

std::vector<std::uint64_t> read_seeds(const toml::node& n, const Source& src, const std::string& key) {
  const auto* arr = n.as_array();
  if (!arr || arr->empty()) fail(src, n, key, "expected a non-empty array of integer seeds, e.g. [1, 2, 3]");
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const auto& e : *arr) {
    const auto v = e.value_exact<std::int64_t>();
    if (!v || *v < 0) fail(src, e, key, "seeds are integers >= 0");
    if (!seen.insert(static_cast<std::uint64_t>(*v)).second) fail(src, e, key, "duplicate seed");
    seeds.push_back(static_cast<std::uint64_t>(*v));
  }
  return seeds;
}

std::string read_string(const toml::node& n, const Source& src, const std::string& key) {
  if (auto v = n.value_exact<std::string>()) return *v;
  fail(src, n, key, "expected a string");
}

bool valid_name(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

// The scene's table with the overrides applied (each must name a key the scene file format knows:
// parse_scene checks that below), and system.seed set.
std::string scene_text_with(const toml::table& scene, const std::vector<Override>& overrides, std::uint64_t seed,
                            const std::string& header) {
  toml::table t = scene;
  auto set = [&](const std::string& dotted, const toml::node& value) {
    const auto dot = dotted.find('.');
    const std::string table = dotted.substr(0, dot), key = dotted.substr(dot + 1);
    if (!t.contains(table)) t.insert(table, toml::table{});
    if (auto* sub = t[table].as_table()) {
      value.visit([&](const auto& v) { sub->insert_or_assign(key, v); });
    }
  };
  for (const auto& o : overrides) set(o.key, *o.node);
  set("system.seed", toml::value<std::int64_t>(static_cast<std::int64_t>(seed)));
  std::ostringstream out;
  out << header << t << "\n";
  return out.str();
}

}  // namespace

Study parse_study(std::string_view text, const std::string& source, const std::string& base_dir) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(source, static_cast<long>(e.source().begin.line), "", "", std::string(e.description()));
  }
  const Source src(source, std::string(text));
  Study st;
  st.source = source;

  std::vector<std::uint64_t> default_seeds;
  std::vector<Override> study_set;
  for (auto&& [k, v] : root) {
    const std::string key(k.str());
    if (key == "study") {
      const auto* t = v.as_table();
      if (!t) fail(src, v, key, "expected a table");
      for (auto&& [sk, sv] : *t) {
        const std::string name = "study." + std::string(sk.str());
        if (sk.str() == "name") st.name = read_string(sv, src, name);
        else if (sk.str() == "seeds") default_seeds = read_seeds(sv, src, name);
        else if (sk.str() == "set") {
          if (!sv.as_table()) fail(src, sv, name, "expected a table of scene keys");
          collect_overrides(*sv.as_table(), "", src, name, study_set);
        } else {
          fail(src, sv, name, "unknown key (known in [study]: name, seeds, set)");
        }
      }
    } else if (key == "scenes") {
      if (!v.as_array()) fail(src, v, key, "expected [[scenes]] tables");
    } else {
      fail(src, v, key, "unknown table (known: study, scenes)");
    }
  }
  if (st.name.empty()) st.name = std::filesystem::path(source).stem().string();

  const auto* scenes = root["scenes"].as_array();
  if (!scenes || scenes->empty()) throw InputError(source, 0, "scenes", "", "the study lists no [[scenes]]");
  std::set<std::string> names;
  for (std::size_t i = 0; i < scenes->size(); ++i) {
    const toml::node& node = (*scenes)[i];
    const std::string where = fmt::format("scenes[{}]", i);
    const auto* t = node.as_table();
    if (!t) fail(src, node, where, "expected a table");
    StudyScene sc;
    std::vector<Override> own = study_set;
    const toml::node* file_node = nullptr;
    for (auto&& [sk, sv] : *t) {
      const std::string k(sk.str()), name = where + "." + k;
      if (k == "name") sc.name = read_string(sv, src, name);
      else if (k == "label") sc.label = read_string(sv, src, name);
      else if (k == "file") sc.file = read_string(sv, src, name), file_node = &sv;
      else if (k == "seeds") sc.seeds = read_seeds(sv, src, name);
      else if (k == "set") {
        if (!sv.as_table()) fail(src, sv, name, "expected a table of scene keys");
        collect_overrides(*sv.as_table(), "", src, name, own);
      } else {
        fail(src, sv, name, "unknown key (known in [[scenes]]: name, label, file, seeds, set)");
      }
    }
    if (sc.name.empty()) throw InputError(source, line_of(node), where + ".name", "", "required");
    if (!valid_name(sc.name))
      fail(src, *t->get("name"), where + ".name", "letters, digits, '_', '-' and '.' only (it names a folder)");
    if (!names.insert(sc.name).second) fail(src, *t->get("name"), where + ".name", "duplicate scene name");
    if (!file_node) throw InputError(source, line_of(node), where + ".file", "", "required");
    if (sc.label.empty()) sc.label = sc.name;
    if (sc.seeds.empty()) sc.seeds = default_seeds;
    if (sc.seeds.empty())
      throw InputError(source, line_of(node), where + ".seeds", "", "no seeds: give study.seeds or scenes.seeds");

    const std::filesystem::path fp = std::filesystem::path(sc.file).is_absolute()
                                         ? std::filesystem::path(sc.file)
                                         : std::filesystem::path(base_dir) / sc.file;
    sc.file = fp.lexically_normal().string();
    if (!std::filesystem::is_regular_file(fp)) fail(src, *file_node, where + ".file", "no such scene file");
    const std::string scene_text = read_file(sc.file);
    parse_scene(scene_text, sc.file);  // the scene itself is valid (errors name its own lines)
    const toml::table scene_table = toml::parse(scene_text, sc.file);

    const std::string header = fmt::format("# Written by jamkit study ({}: scene \"{}\") from {}\n", source, sc.name, sc.file);
    for (std::uint64_t seed : sc.seeds) {
      StudyRun run;
      run.seed = seed;
      run.text = scene_text_with(scene_table, own, seed, header);
      try {
        run.scene = parse_scene(run.text, fmt::format("{} (scene \"{}\", seed {})", source, sc.name, seed));
      } catch (const InputError& e) {
        // An override the scene refuses: name it where the user wrote it.
        for (const auto& o : own)
          if (o.key == e.field() || o.key.rfind(e.field() + ".", 0) == 0)
            throw InputError(source, line_of(*o.node), o.key, node_text(*o.node, src), e.rule());
        throw InputError(source, line_of(node), where + " " + e.field(), e.value(), e.rule());
      }
      sc.runs.push_back(std::move(run));
    }
    st.scenes.push_back(std::move(sc));
  }
  return st;
}

Study load_study(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path, 0, "", "", "no such study file");
  const std::string text = read_file(path);
  return parse_study(text, path, std::filesystem::path(path).parent_path().string());
}

}  // namespace jamkit::core
