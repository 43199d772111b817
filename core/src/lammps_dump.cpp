#include "jamkit/core/lammps_dump.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"

namespace jamkit::core {

namespace {

// Unwrapped coordinates (xu, yu) are accepted up to this many box lengths from the box.
constexpr double kMaxImages = 1000.0;
// Dumps print positions with few digits (LAMMPS's default %g: 6 significant): distances and
// overlaps computed from them are trusted to this fraction of the box length.
constexpr double kDumpLengthTolerance = 3e-5;
// Relative tolerance of redundant force columns (fn against fnx, fny; ftmag against ftx, fty).
constexpr double kDumpForceTolerance = 1e-4;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// One snapshot of a LAMMPS text dump: its ITEM sections, with line numbers for messages.
struct Snapshot {
  std::string path;
  std::int64_t timestep = -1;
  std::int64_t count = -1;                 // NUMBER OF ATOMS / ENTRIES
  long count_line = 0;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool has_box = false;
  long box_line = 0;
  std::vector<std::string> columns;        // names after ITEM: ATOMS / ENTRIES
  long header_line = 0;
  std::vector<std::vector<std::string>> rows;
  std::vector<long> row_lines;
};

double parse_double(const std::string& tok, const std::string& path, long line,
                    const std::string& field) {
  double v = 0.0;
  const char* b = tok.data();
  const char* e = b + tok.size();
  if (!tok.empty() && *b == '+') ++b;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e) throw InputError(path, line, field, tok, "not a number");
  if (!std::isfinite(v)) throw InputError(path, line, field, tok, "must be finite");
  return v;
}

std::int64_t parse_int(const std::string& tok, const std::string& path, long line,
                       const std::string& field) {
  const double v = parse_double(tok, path, line, field);
  if (v != std::floor(v) || std::abs(v) > 9e15)
    throw InputError(path, line, field, tok, "must be an integer");
  return static_cast<std::int64_t>(v);
}

// Reads the first snapshot. `body` is "ATOMS" or "ENTRIES"; `count_item` the item that gives
// the number of rows ("NUMBER OF ATOMS" / "NUMBER OF ENTRIES").
Snapshot read_snapshot(const std::string& path, const std::string& body,
                       const std::string& count_item) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "", "", "cannot open (no such file or not readable)");
  std::error_code size_ec;
  const auto file_size = std::filesystem::file_size(path, size_ec);
  Snapshot s;
  s.path = path;
  std::string line;
  long ln = 0;
  auto next = [&](const std::string& what) {
    if (!std::getline(in, line))
      throw InputError(path, ln, what, "", "file ends here: truncated dump");
    ++ln;
    return line;
  };
  bool have_item = false;
  std::string item;
  while (true) {
    if (!have_item) {
      if (!std::getline(in, line)) break;
      ++ln;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    }
    have_item = false;
    if (line.rfind("ITEM:", 0) != 0)
      throw InputError(path, ln, "ITEM", line.substr(0, 60), "expected an `ITEM: ...` line of a LAMMPS dump");
    item = line.substr(5);
    const auto f = item.find_first_not_of(' ');
    item = f == std::string::npos ? "" : item.substr(f);
    while (!item.empty() && (item.back() == '\r' || item.back() == ' ')) item.pop_back();
    if (item == "TIMESTEP") {
      const std::string t = next("TIMESTEP");
      s.timestep = parse_int(split(t).empty() ? t : split(t)[0], path, ln, "TIMESTEP");
    } else if (item == count_item) {
      const std::string t = next(count_item);
      s.count = parse_int(split(t).empty() ? t : split(t)[0], path, ln, count_item);
      s.count_line = ln;
      if (s.count < 0) throw InputError(path, ln, count_item, t, "must be >= 0");
    } else if (item.rfind("BOX BOUNDS", 0) == 0) {
      const auto flags = split(item.substr(10));
      s.box_line = ln;
      if (std::find(flags.begin(), flags.end(), "xy") != flags.end())
        throw InputError(path, ln, "BOX BOUNDS", item, "a triclinic box is not supported");
      if (flags.size() >= 2 && (flags[0] != "pp" || flags[1] != "pp"))
        throw InputError(path, ln, "BOX BOUNDS", item,
                         "x and y must be periodic (pp): jamkit analyses periodic packings");
      for (int d = 0; d < 3; ++d) {
        const auto w = split(next("BOX BOUNDS"));
        if (w.size() < 2)
          throw InputError(path, ln, "BOX BOUNDS", line, "expected `lo hi` on each of 3 lines");
        s.lo[d] = parse_double(w[0], path, ln, "BOX BOUNDS lo");
        s.hi[d] = parse_double(w[1], path, ln, "BOX BOUNDS hi");
        if (d < 2 && !(s.hi[d] > s.lo[d]))
          throw InputError(path, ln, fmt::format("BOX BOUNDS {}lo {}hi", "xy"[d], "xy"[d]),
                           fmt::format("{} {}", w[0], w[1]), "lo must be < hi");
      }
      s.has_box = true;
    } else if (item.rfind(body, 0) == 0) {
      s.columns = split(item.substr(body.size()));
      s.header_line = ln;
      if (s.count < 0)
        throw InputError(path, ln, "ITEM: " + count_item, "", "missing before ITEM: " + body);
      // Bound the count by what the file can hold (a value and a separator per column) before
      // allocating anything for it.
      const auto pos = in.tellg();
      const std::uintmax_t rest = size_ec || pos < 0 ? 0 : file_size - static_cast<std::uintmax_t>(pos);
      const std::uintmax_t per_row = 2 * std::max<std::size_t>(s.columns.size(), 1);
      if (static_cast<std::uintmax_t>(s.count) > rest / per_row)
        throw InputError(path, s.count_line, count_item, std::to_string(s.count),
                         fmt::format("more rows than the rest of the file ({} bytes) can hold with {} "
                                     "columns: the header lies or the dump is truncated",
                                     rest, s.columns.size()));
      s.rows.reserve(static_cast<std::size_t>(s.count));
      s.row_lines.reserve(static_cast<std::size_t>(s.count));
      for (std::int64_t k = 0; k < s.count; ++k) {
        auto w = split(next(fmt::format("row {} of {} (NUMBER OF {} = {})", k + 1, body, body, s.count)));
        if (w.size() != s.columns.size())
          throw InputError(path, ln, fmt::format("row {} of ITEM: {}", k + 1, body),
                           fmt::format("{} values", w.size()),
                           fmt::format("expected {} (one per column of the header, line {})",
                                       s.columns.size(), s.header_line));
        s.rows.push_back(std::move(w));
        s.row_lines.push_back(ln);
      }
      // The count must not be smaller than the rows: after them comes the next snapshot or
      // the end of the file.
      while (std::getline(in, line)) {
        ++ln;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        if (line.rfind("ITEM:", 0) != 0)
          throw InputError(path, ln, fmt::format("row {} of ITEM: {}", s.count + 1, body), line.substr(0, 60),
                           fmt::format("more rows than {} = {} (line {})", count_item, s.count, s.count_line));
        break;
      }
      break;  // first snapshot only
    } else {
      // Sections jamkit does not need (UNITS, TIME, ...): skip to the next ITEM line.
      while (std::getline(in, line)) {
        ++ln;
        if (line.rfind("ITEM:", 0) == 0) {
          have_item = true;
          break;
        }
      }
      if (!have_item) break;
    }
  }
  if (s.header_line == 0)
    throw InputError(path, ln, "ITEM: " + body, "", "missing: not a LAMMPS " +
                     std::string(body == "ATOMS" ? "atom (dump custom)" : "local (dump local)") + " dump");
  if (!s.has_box) throw InputError(path, ln, "ITEM: BOX BOUNDS", "", "missing");
  return s;
}

int find_column(const std::vector<std::string>& cols, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (cols[k] == n) return static_cast<int>(k);
  return -1;
}

const std::vector<std::string>& known_roles() {
  static const std::vector<std::string> r = {"id1", "id2", "dist", "fn", "fnx", "fny",
                                             "ftx", "fty", "ftmag", "skip"};
  return r;
}

}  // namespace

LammpsContactColumns LammpsContactColumns::parse(const std::string& text, const std::string& flag) {
  std::string t = text;
  std::replace(t.begin(), t.end(), ',', ' ');
  LammpsContactColumns c;
  c.roles = split(t);
  for (const auto& r : c.roles)
    if (std::find(known_roles().begin(), known_roles().end(), r) == known_roles().end())
      throw InputError("", 0, flag, r,
                       "unknown column role (known: id1 id2 dist fn fnx fny ftx fty ftmag skip)");
  for (const auto& r : c.roles)
    if (r != "skip" && std::count(c.roles.begin(), c.roles.end(), r) > 1)
      throw InputError("", 0, flag, r, "role given twice");
  const auto has = [&](const char* r) {
    return std::find(c.roles.begin(), c.roles.end(), r) != c.roles.end();
  };
  if (!has("id1") || !has("id2")) throw InputError("", 0, flag, text, "needs id1 and id2");
  if (!has("fn") && !(has("fnx") && has("fny")))
    throw InputError("", 0, flag, text, "needs fn, or fnx and fny");
  if (has("ftx") != has("fty")) throw InputError("", 0, flag, text, "ftx and fty go together");
  return c;
}

std::string LammpsContactColumns::to_string() const {
  std::string s;
  for (const auto& r : roles) s += (s.empty() ? "" : ",") + r;
  return s;
}

LammpsImport read_lammps_dumps(const std::string& atoms_path, const std::string& contacts_path,
                               const LammpsContactColumns& columns) {
  LammpsImport out;
  const Snapshot a = read_snapshot(atoms_path, "ATOMS", "NUMBER OF ATOMS");
  const Snapshot c = read_snapshot(contacts_path, "ENTRIES", "NUMBER OF ENTRIES");
  out.timestep = a.timestep;
  if (a.timestep >= 0 && c.timestep >= 0 && a.timestep != c.timestep)
    throw InputError(contacts_path, 2, "TIMESTEP", std::to_string(c.timestep),
                     fmt::format("differs from {} in {}: the dumps are of different snapshots",
                                 a.timestep, atoms_path));
  const double lx = a.hi[0] - a.lo[0], ly = a.hi[1] - a.lo[1];
  for (int d = 0; d < 2; ++d)
    if (std::abs(a.lo[d] - c.lo[d]) > 1e-9 * (lx + ly) || std::abs(a.hi[d] - c.hi[d]) > 1e-9 * (lx + ly))
      throw InputError(contacts_path, c.box_line, "BOX BOUNDS", fmt::format("{} {}", c.lo[d], c.hi[d]),
                       fmt::format("differs from the box of {} ({} {})", atoms_path, a.lo[d], a.hi[d]));

  // ---- atoms ----
  const int cid = find_column(a.columns, {"id"});
  const int cx = find_column(a.columns, {"x", "xu", "xs"});
  const int cy = find_column(a.columns, {"y", "yu", "ys"});
  const int cr = find_column(a.columns, {"radius"});
  const int cd = find_column(a.columns, {"diameter"});
  std::string header = "ITEM: ATOMS";
  for (const auto& col : a.columns) header += " " + col;
  for (auto [idx, name] : {std::pair{cid, "id"}, std::pair{cx, "x"}, std::pair{cy, "y"}})
    if (idx < 0)
      throw InputError(atoms_path, a.header_line, header, "",
                       fmt::format("missing column `{}` (needs id, x, y and radius or diameter)", name));
  if (cr < 0 && cd < 0)
    throw InputError(atoms_path, a.header_line, header, "",
                     "missing column `radius` (or `diameter`): needs id, x, y and radius");
  const bool scaled_x = a.columns[static_cast<std::size_t>(cx)] == "xs";
  const bool scaled_y = a.columns[static_cast<std::size_t>(cy)] == "ys";
  const std::size_t n = a.rows.size();
  struct Atom {
    std::int64_t id;
    double x, y, r;
  };
  std::vector<Atom> atoms(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& w = a.rows[k];
    const long ln = a.row_lines[k];
    Atom& at = atoms[k];
    at.id = parse_int(w[static_cast<std::size_t>(cid)], atoms_path, ln, "id");
    const auto field = [&](const char* f) { return fmt::format("{} of atom {}", f, at.id); };
    at.x = parse_double(w[static_cast<std::size_t>(cx)], atoms_path, ln, field("x"));
    at.y = parse_double(w[static_cast<std::size_t>(cy)], atoms_path, ln, field("y"));
    if (scaled_x) at.x *= lx;
    else at.x -= a.lo[0];
    if (scaled_y) at.y *= ly;
    else at.y -= a.lo[1];
    // Before wrapping (docs/lammps.md): wrapped coordinates (x, xs) within half a box length
    // of the box (LAMMPS re-wraps atoms only when it rebuilds its neighbour lists), unwrapped
    // ones (xu) within kMaxImages box lengths, where wrapping keeps ~1e-13 of L.
    for (int d = 0; d < 2; ++d) {
      const double v = d == 0 ? at.x : at.y, l = d == 0 ? lx : ly;
      const auto col = static_cast<std::size_t>(d == 0 ? cx : cy);
      const std::string& name = a.columns[col];
      const bool unwrapped = name.size() == 2 && name[1] == 'u';
      const double reach = unwrapped ? kMaxImages * l : 0.5 * l;
      if (!(v >= -reach && v <= l + reach))
        throw InputError(atoms_path, ln, field(name.c_str()), w[col],
                         fmt::format("far outside the box [{}, {}]: more than {}", a.lo[d], a.hi[d],
                                     unwrapped ? fmt::format("{} box lengths (unwrapped)", kMaxImages)
                                               : std::string("half a box length")));
    }
    at.r = cr >= 0 ? parse_double(w[static_cast<std::size_t>(cr)], atoms_path, ln, field("radius"))
                   : 0.5 * parse_double(w[static_cast<std::size_t>(cd)], atoms_path, ln, field("diameter"));
    if (!(at.r > 0.0))
      throw InputError(atoms_path, ln, field(cr >= 0 ? "radius" : "diameter"), format_value(at.r), "must be > 0");
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return atoms[p].id < atoms[q].id; });
  std::unordered_map<std::int64_t, std::int32_t> index;
  index.reserve(n);
  Packing& p = out.packing;
  p.box = {lx, ly};
  p.x.resize(n), p.y.resize(n), p.radius.resize(n), p.angle.assign(n, 0.0);
  out.ids.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Atom& at = atoms[order[k]];
    if (k > 0 && at.id == out.ids[k - 1])
      throw InputError(atoms_path, a.row_lines[order[k]], "id", std::to_string(at.id), "atom id appears twice");
    out.ids[k] = at.id;
    index[at.id] = static_cast<std::int32_t>(k);
    p.x[k] = Box::wrap(at.x, lx);
    p.y[k] = Box::wrap(at.y, ly);
    p.radius[k] = at.r;
  }

  // ---- contacts ----
  const auto& roles = columns.roles;
  std::string cheader = "ITEM: ENTRIES";
  for (const auto& col : c.columns) cheader += " " + col;
  if (c.columns.size() != roles.size())
    throw InputError(contacts_path, c.header_line, cheader, fmt::format("{} columns", c.columns.size()),
                     fmt::format("the contact layout (--contact-columns {}) names {}: give the role "
                                 "of each column of this local dump",
                                 columns.to_string(), roles.size()));
  const auto role = [&](const char* r) {
    const auto it = std::find(roles.begin(), roles.end(), r);
    return it == roles.end() ? -1 : static_cast<int>(it - roles.begin());
  };
  const int r_id1 = role("id1"), r_id2 = role("id2"), r_dist = role("dist"), r_fn = role("fn"),
            r_fnx = role("fnx"), r_fny = role("fny"), r_ftx = role("ftx"), r_fty = role("fty"),
            r_ftm = role("ftmag");
  out.tangential = r_ftx >= 0 && r_fty >= 0;
  out.n_contact_rows = static_cast<std::int64_t>(c.rows.size());
  struct Row {
    Contact ct;
    long line;
  };
  std::vector<Row> rows;
  rows.reserve(c.rows.size());
  double dist_mis = 0.0, ftm_mis = 0.0, fn_sum = 0.0;
  const double len_tol = kDumpLengthTolerance * std::max(lx, ly);
  for (std::size_t k = 0; k < c.rows.size(); ++k) {
    const auto& w = c.rows[k];
    const long ln = c.row_lines[k];
    const auto col = [&](int r, const char* name) {
      return parse_double(w[static_cast<std::size_t>(r)], contacts_path, ln,
                          fmt::format("{} (column {}, {})", name, r + 1, c.columns[static_cast<std::size_t>(r)]));
    };
    std::int32_t ia = -1, ib = -1;
    for (auto [r, dst] : {std::pair{r_id1, &ia}, std::pair{r_id2, &ib}}) {
      const std::int64_t id = parse_int(w[static_cast<std::size_t>(r)], contacts_path, ln,
                                        r == r_id1 ? "id1" : "id2");
      const auto it = index.find(id);
      if (it == index.end())
        throw InputError(contacts_path, ln, r == r_id1 ? "id1" : "id2", std::to_string(id),
                         fmt::format("no atom with this id in {}: the dumps do not match", atoms_path));
      *dst = it->second;
    }
    if (ia == ib) throw InputError(contacts_path, ln, "id2", w[static_cast<std::size_t>(r_id2)], "a pair of one atom with itself");
    const auto ua = static_cast<std::size_t>(ia), ub = static_cast<std::size_t>(ib);
    const Vec2 d = p.box.minimum_image(p.x[ub] - p.x[ua], p.y[ub] - p.y[ua]);  // from id1 to id2
    const double len = std::hypot(d.x, d.y);
    if (!(len > 0.0)) throw InputError(contacts_path, ln, "id1 id2", fmt::format("{} {}", w[0], w[1]), "the two atoms sit at the same point");
    const double nx = d.x / len, ny = d.y / len, tx = -ny, ty = nx;  // t = z x n
    const auto ids = [&] { return fmt::format("{} {}", w[static_cast<std::size_t>(r_id1)], w[static_cast<std::size_t>(r_id2)]); };
    const double rsum = p.radius[ua] + p.radius[ub];
    if (!(rsum - len >= -len_tol))
      throw InputError(contacts_path, ln, "id1 id2", ids(),
                       fmt::format("the listed pair does not overlap in {}: distance {:.9g} > r1 + r2 = {:.9g} "
                                   "(the dumps are of different snapshots, or the columns are not {})",
                                   atoms_path, len, rsum, columns.to_string()));
    if (r_dist >= 0) {
      const double dist = col(r_dist, "dist");
      dist_mis = std::max(dist_mis, std::abs(dist - len));
      if (!(std::abs(dist - len) <= len_tol))
        throw InputError(contacts_path, ln, fmt::format("dist (column {})", r_dist + 1), w[static_cast<std::size_t>(r_dist)],
                         fmt::format("differs from the distance {:.9g} of atoms {} in {} by more than {:.3g} "
                                     "(wrong column roles? --contact-columns {})",
                                     len, ids(), atoms_path, len_tol, columns.to_string()));
    }
    const auto agree = [](double u, double v) {
      return std::abs(u - v) <= kDumpForceTolerance * std::max(std::abs(u), std::abs(v)) + 1e-300;
    };
    // F_n on id1 is -fn n (repulsive fn > 0 pushes id1 away from id2).
    const double fn_vec = r_fnx >= 0 ? -(col(r_fnx, "fnx") * nx + col(r_fny, "fny") * ny) : kNaN;
    const double fn = r_fn >= 0 ? col(r_fn, "fn") : fn_vec;
    if (r_fn >= 0 && r_fnx >= 0 && !agree(fn, fn_vec))
      throw InputError(contacts_path, ln, fmt::format("fn (column {})", r_fn + 1), w[static_cast<std::size_t>(r_fn)],
                       fmt::format("disagrees with -(fnx, fny).n = {:.9g} (relative tolerance {:g}): "
                                   "wrong column roles, or id1 and id2 swapped? (--contact-columns {})",
                                   fn_vec, kDumpForceTolerance, columns.to_string()));
    double ft = 0.0;
    if (out.tangential) {
      const double fx = col(r_ftx, "ftx"), fy = col(r_fty, "fty");
      ft = fx * tx + fy * ty;  // the tangential force on id1 along t(id1 -> id2)
      if (r_ftm >= 0) {
        const double ftm = col(r_ftm, "ftmag");
        ftm_mis = std::max(ftm_mis, std::abs(std::hypot(fx, fy) - ftm));
        if (!agree(ftm, std::hypot(fx, fy)))
          throw InputError(contacts_path, ln, fmt::format("ftmag (column {})", r_ftm + 1), w[static_cast<std::size_t>(r_ftm)],
                           fmt::format("disagrees with |(ftx, fty)| = {:.9g} (relative tolerance {:g}): "
                                       "wrong column roles? (--contact-columns {})",
                                       std::hypot(fx, fy), kDumpForceTolerance, columns.to_string()));
      }
    }
    fn_sum += std::abs(fn);
    Contact ct;
    ct.i = std::min(ia, ib);
    ct.j = std::max(ia, ib);
    ct.fn = fn;
    ct.ft = ft;  // invariant under the swap id1 <-> id2 (n and t flip, so does the force)
    ct.overlap = p.radius[ua] + p.radius[ub] - len;
    const double sgn = ia < ib ? 1.0 : -1.0;
    ct.branch_x = sgn * d.x;
    ct.branch_y = sgn * d.y;
    rows.push_back({ct, ln});
  }
  std::sort(rows.begin(), rows.end(), [](const Row& u, const Row& v) {
    return u.ct.i != v.ct.i ? u.ct.i < v.ct.i : u.ct.j < v.ct.j;
  });
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (rows[k].ct.i == rows[k - 1].ct.i && rows[k].ct.j == rows[k - 1].ct.j)
      throw InputError(contacts_path, rows[k].line, "id1 id2",
                       fmt::format("{} {}", out.ids[static_cast<std::size_t>(rows[k].ct.i)],
                                   out.ids[static_cast<std::size_t>(rows[k].ct.j)]),
                       fmt::format("pair listed twice (also line {}): dump with `newton on`", rows[k - 1].line));
  p.contacts.reserve(rows.size());
  for (const auto& r : rows) p.contacts.push_back(r.ct);
  if (r_dist >= 0 && !rows.empty()) out.max_dist_mismatch = dist_mis;
  if (out.tangential && r_ftm >= 0 && fn_sum > 0.0)
    out.max_ftmag_mismatch = ftm_mis / (fn_sum / static_cast<double>(rows.size()));
  validate_packing(p, contacts_path, {.length_tolerance = len_tol});
  return out;
}

}  // namespace jamkit::core
