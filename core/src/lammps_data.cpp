#include "jamkit/core/lammps_data.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <array>
#include <map>
#include <tuple>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"

namespace jamkit::core {

namespace {

// Positions (with image flags) are accepted up to this many box lengths from the box.
constexpr double kMaxImages = 1000.0;

std::string strip_comment(const std::string& s) {
  const auto h = s.find('#');
  return h == std::string::npos ? s : s.substr(0, h);
}

std::vector<std::string> split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  return w;
}

double to_double(const std::string& s, const std::string& path, long line, const std::string& field) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    throw InputError(path, line, field, s, "not a number");
  }
  if (used != s.size()) throw InputError(path, line, field, s, "not a number");
  if (!std::isfinite(v)) throw InputError(path, line, field, s, "must be finite");
  return v;
}

long to_long(const std::string& s, const std::string& path, long line, const std::string& field) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(s, &used);
  } catch (const std::exception&) {
    throw InputError(path, line, field, s, "not an integer");
  }
  if (used != s.size()) throw InputError(path, line, field, s, "not an integer");
  return v;
}

}  // namespace

Packing read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "file", path, "cannot be opened");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);

  long n_atoms = -1, n_atoms_line = 0, box_line = 0;
  double xlo = kNaN, xhi = kNaN, ylo = kNaN, yhi = kNaN;
  struct Atom {
    double d, x, y;
    long line;
  };
  std::map<long, Atom> atoms;
  std::map<long, std::array<double, 3>> vel;
  // The first line is a title; header keywords until the first section.
  std::size_t k = 1;
  const std::vector<std::string> sections = {"Atoms", "Velocities", "Masses", "Bonds", "Angles",
                                             "Dihedrals", "Impropers", "Pair Coeffs"};
  auto is_section = [&](const std::string& s) {
    const auto w = split(strip_comment(s));
    return !w.empty() && std::find(sections.begin(), sections.end(), w[0]) != sections.end();
  };
  for (; k < lines.size() && !is_section(lines[k]); ++k) {
    const auto w = split(strip_comment(lines[k]));
    const long ln = static_cast<long>(k) + 1;
    if (w.size() == 2 && w[1] == "atoms") n_atoms = to_long(w[0], path, ln, "atoms"), n_atoms_line = ln;
    if (w.size() == 4 && w[2] == "xlo" && w[3] == "xhi") {
      xlo = to_double(w[0], path, ln, "xlo"), xhi = to_double(w[1], path, ln, "xhi");
      if (!(xhi > xlo)) throw InputError(path, ln, "xlo xhi", w[0] + " " + w[1], "xlo must be < xhi");
      box_line = ln;
    }
    if (w.size() == 4 && w[2] == "ylo" && w[3] == "yhi") {
      ylo = to_double(w[0], path, ln, "ylo"), yhi = to_double(w[1], path, ln, "yhi");
      if (!(yhi > ylo)) throw InputError(path, ln, "ylo yhi", w[0] + " " + w[1], "ylo must be < yhi");
      box_line = ln;
    }
    if (w.size() >= 6 && w[3] == "xy") {
      for (int q = 0; q < 3; ++q)
        if (to_double(w[static_cast<std::size_t>(q)], path, ln, "tilt") != 0.0)
          throw InputError(path, ln, "xy xz yz", lines[k], "triclinic boxes are not supported");
    }
  }
  if (n_atoms_line == 0) {
    // start.from = "scene.toml" (or any other text) lands here: say what the file looks like.
    const bool toml = path.ends_with(".toml") ||
                      std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
                        const auto w = split(l);
                        return !w.empty() && w[0].size() > 2 && w[0].front() == '[' && w[0].back() == ']';
                      });
    throw InputError(path, 0, "", "",
                     toml ? "a TOML scene, not a LAMMPS data file (start.from takes a run file RUN.h5 "
                            "or a LAMMPS data file with an \"N atoms\" header line)"
                          : "not a LAMMPS data file: no \"N atoms\" header line");
  }
  if (n_atoms < 1) throw InputError(path, n_atoms_line, "atoms", std::to_string(n_atoms), "must be >= 1");
  // Each atom needs a line of its own: bound the count by the file before trusting it.
  if (static_cast<std::size_t>(n_atoms) > lines.size())
    throw InputError(path, n_atoms_line, "atoms", std::to_string(n_atoms),
                     fmt::format("the file has only {} lines", lines.size()));
  if (box_line == 0 || !(xhi > xlo) || !(yhi > ylo))
    throw InputError(path, 0, "xlo xhi / ylo yhi", fmt::format("{} {} / {} {}", xlo, xhi, ylo, yhi),
                     "header needs a box with xhi > xlo and yhi > ylo");
  const double lx = xhi - xlo, ly = yhi - ylo;
  while (k < lines.size()) {
    const std::string head = strip_comment(lines[k]);
    const auto hw = split(head);
    const long hl = static_cast<long>(k) + 1;
    ++k;
    if (hw.empty()) continue;
    const bool atoms_sec = hw[0] == "Atoms", vel_sec = hw[0] == "Velocities";
    if (atoms_sec && lines[k - 1].find('#') != std::string::npos) {
      const auto style = split(lines[k - 1].substr(lines[k - 1].find('#') + 1));
      if (!style.empty() && style[0] != "sphere")
        throw InputError(path, hl, "Atoms", style[0], "atom_style must be sphere");
    }
    // Section body: skip the blank line after the header, then read until a blank line
    // followed by another section or the end.
    while (k < lines.size() && split(strip_comment(lines[k])).empty()) ++k;
    for (; k < lines.size(); ++k) {
      const auto w = split(strip_comment(lines[k]));
      if (w.empty()) break;
      const long ln = static_cast<long>(k) + 1;
      if (atoms_sec) {
        if (w.size() != 7 && w.size() != 10)
          throw InputError(path, ln, "Atoms", lines[k], "expected id type diameter density x y z [ix iy iz]");
        const long id = to_long(w[0], path, ln, "atom id");
        Atom a{to_double(w[2], path, ln, "diameter"), to_double(w[4], path, ln, "x"),
               to_double(w[5], path, ln, "y"), ln};
        if (!(a.d > 0.0)) throw InputError(path, ln, "diameter", w[2], "must be > 0");
        if (w.size() == 10) {
          a.x += static_cast<double>(to_long(w[7], path, ln, "ix")) * lx;
          a.y += static_cast<double>(to_long(w[8], path, ln, "iy")) * ly;
        }
        // Before wrapping: within kMaxImages box lengths of the box (image flags included),
        // where wrapping keeps ~1e-13 of L (docs/lammps.md).
        for (auto [name, v, lo, l] : {std::tuple{"x", a.x, xlo, lx}, std::tuple{"y", a.y, ylo, ly}})
          if (!(std::abs(v - lo - 0.5 * l) <= (kMaxImages + 0.5) * l))
            throw InputError(path, ln, name, w.size() == 10 ? fmt::format("{} (with image flags)", format_value(v))
                                                            : format_value(v),
                             fmt::format("more than {} box lengths from the box", kMaxImages));
        if (!atoms.emplace(id, a).second) throw InputError(path, ln, "atom id", w[0], "duplicate");
      } else if (vel_sec) {
        if (w.size() != 7) throw InputError(path, ln, "Velocities", lines[k], "expected id vx vy vz wx wy wz");
        const long id = to_long(w[0], path, ln, "atom id");
        if (!vel.emplace(id, std::array<double, 3>{to_double(w[1], path, ln, "vx"), to_double(w[2], path, ln, "vy"),
                                                   to_double(w[6], path, ln, "wz")})
                 .second)
          throw InputError(path, ln, "Velocities: atom id", w[0], "duplicate");
      }
    }
  }
  if (static_cast<long>(atoms.size()) != n_atoms)
    throw InputError(path, 0, "Atoms", fmt::format("{} entries", atoms.size()),
                     fmt::format("the header declares {} atoms", n_atoms));
  Packing p;
  p.box = {lx, ly};
  for (const auto& [id, a] : atoms) {
    p.x.push_back(Box::wrap(a.x - xlo, p.box.lx));
    p.y.push_back(Box::wrap(a.y - ylo, p.box.ly));
    p.radius.push_back(0.5 * a.d);
    p.angle.push_back(0.0);
  }
  for (const auto& [id, v] : vel)
    if (!atoms.count(id))
      throw InputError(path, 0, "Velocities: atom id", std::to_string(id), "no atom with this id in Atoms");
  if (!vel.empty()) {
    for (const auto& [id, a] : atoms) {
      auto it = vel.find(id);
      if (it == vel.end()) throw InputError(path, a.line, "Velocities", std::to_string(id), "atom has no velocity");
      p.vx.push_back(it->second[0]);
      p.vy.push_back(it->second[1]);
      p.omega.push_back(it->second[2]);
    }
  }
  validate_packing(p, path);
  return p;
}

}  // namespace jamkit::core
