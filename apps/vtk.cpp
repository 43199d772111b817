#include "vtk.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <utility>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/core/net_loads.hpp"

namespace jamkit::apps {

using core::InputError;
using core::Packing;
using core::Contact;
using core::Vec2;
using core::kNaN;
using core::format_value;

namespace {

// Shortest round-trip representation: the file holds exactly the doubles of the packing.
template <class T, class F>
void data_array(std::string& out, const char* type, const char* name, int components,
                const std::vector<T>& values, F&& format_one) {
  out += fmt::format("        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" "
                     "format=\"ascii\">\n         ",
                     type, name, components);
  for (std::size_t q = 0; q < values.size(); ++q) {
    out += ' ';
    format_one(out, values[q]);
    if (q % 8 == 7 && q + 1 < values.size()) out += "\n         ";
  }
  out += "\n        </DataArray>\n";
}

void doubles(std::string& out, const char* name, const std::vector<double>& v) {
  data_array(out, "Float64", name, 1, v, [](std::string& o, double d) { o += fmt::format("{}", d); });
}

void vectors(std::string& out, const char* name, const std::vector<Vec2>& v) {
  data_array(out, "Float64", name, 3, v,
             [](std::string& o, const Vec2& d) { o += fmt::format("{} {} 0", d.x, d.y); });
}

template <class I>
void integers(std::string& out, const char* type, const char* name, const std::vector<I>& v) {
  data_array(out, type, name, 1, v, [](std::string& o, I d) { o += fmt::format("{}", d); });
}

std::size_t write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(path, 0, "", "", "cannot write the VTK file");
  return text.size();
}

std::string header() {
  return "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n  <PolyData>\n";
}

// Box and <xi_n> as field data, so that a ParaView user sees what state a file is.
std::string field_data(const Packing& p, double mean_overlap) {
  std::string out = "    <FieldData>\n";
  out += fmt::format("      <DataArray type=\"Float64\" Name=\"box\" NumberOfTuples=\"1\" "
                     "NumberOfComponents=\"2\" format=\"ascii\"> {} {} </DataArray>\n",
                     p.box.lx, p.box.ly);
  out += fmt::format("      <DataArray type=\"Float64\" Name=\"mean_overlap\" NumberOfTuples=\"1\" "
                     "format=\"ascii\"> {} </DataArray>\n",
                     mean_overlap);
  return out + "    </FieldData>\n";
}

}  // namespace

void VtkOptions::validate() const {
  if (!std::isnan(friction) && !(std::isfinite(friction) && friction >= 0.0))
    throw InputError("", 0, "VtkOptions.friction", format_value(friction), "must be NaN or >= 0");
}

VtkSeriesWriter::VtkSeriesWriter(std::string dir, VtkOptions options)
    : dir_(std::move(dir)), options_(options) {
  options_.validate();
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw InputError(dir_, 0, "", "", "cannot create the VTK output directory: " + ec.message());
  report_.seconds = 0.0;
  report_.bytes_written = 0;
}

VtkStateFiles VtkSeriesWriter::add(std::size_t k, const Packing& p, double mean_overlap,
                                   const VtkClusterLabels* labels) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = p.size(), nc = p.contacts.size();
  if (labels && (labels->particle_cluster.size() != n || labels->contact_cluster.size() != nc))
    throw InputError(dir_, 0, "cluster labels", fmt::format("{} disks, {} contacts", labels->particle_cluster.size(),
                                                            labels->contact_cluster.size()),
                     fmt::format("must match the state's {} disks and {} contacts", n, nc));
  const double mu = std::isnan(options_.friction) ? p.friction : options_.friction;
  VtkStateFiles files;
  files.n_disks = n;
  files.n_contacts = nc;
  files.has_eta = std::isfinite(mu) && mu > 0.0;
  const std::string disks = fmt::format("state_{}_disks.vtp", k);
  const std::string contacts = fmt::format("state_{}_contacts.vtp", k);
  files.disks = (std::filesystem::path(dir_) / disks).string();
  files.contacts = (std::filesystem::path(dir_) / contacts).string();

  // Disks: points with vertex cells so that ParaView renders them; glyph by `radius`.
  const core::NetLoads loads = core::net_contact_loads(p);
  std::string out = header() + field_data(p, mean_overlap);
  out += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" "
                     "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                     n, n);
  out += "      <PointData Scalars=\"radius\" Vectors=\"net_force\">\n";
  doubles(out, "radius", p.radius);
  std::vector<double> angle = p.angle;
  if (angle.size() != n) angle.assign(n, 0.0);  // not stored: no rotation integrated
  doubles(out, "angle", angle);
  std::vector<Vec2> velocity(n);
  if (p.vx.size() == n && p.vy.size() == n)
    for (std::size_t q = 0; q < n; ++q) velocity[q] = {p.vx[q], p.vy[q]};
  vectors(out, "velocity", velocity);  // zero when the run stored no velocities
  vectors(out, "net_force", loads.force);
  doubles(out, "torque", loads.torque);
  integers(out, "Int32", "coordination", loads.coordination);
  if (labels) {
    std::vector<std::int32_t> in_largest(n);
    for (std::size_t q = 0; q < n; ++q)
      in_largest[q] = labels->largest >= 0 && labels->particle_cluster[q] == labels->largest ? 1 : 0;
    integers(out, "Int64", "cluster", labels->particle_cluster);
    integers(out, "Int32", "in_largest", in_largest);
  }
  out += "      </PointData>\n      <Points>\n";
  std::vector<Vec2> centres(n);
  for (std::size_t q = 0; q < n; ++q) centres[q] = {p.x[q], p.y[q]};
  vectors(out, "Points", centres);
  out += "      </Points>\n      <Verts>\n";
  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t q = 0; q < n; ++q) conn[q] = static_cast<std::int64_t>(q), offs[q] = static_cast<std::int64_t>(q + 1);
  integers(out, "Int64", "connectivity", conn);
  integers(out, "Int64", "offsets", offs);
  out += "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  report_.bytes_written += write_file(files.disks, out);

  // Contacts: two points per contact (centre of i, centre of i + d_ij), one line cell each.
  out = header() + field_data(p, mean_overlap);
  out += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" "
                     "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                     2 * nc, nc);
  out += "      <CellData Scalars=\"fn\">\n";
  std::vector<std::int32_t> ci(nc), cj(nc);
  std::vector<double> fn(nc), ft(nc), ov(nc), eta(nc);
  std::vector<Vec2> ends(2 * nc);
  for (std::size_t c = 0; c < nc; ++c) {
    const Contact& q = p.contacts[c];
    ci[c] = q.i, cj[c] = q.j, fn[c] = q.fn, ft[c] = q.ft, ov[c] = q.overlap;
    // eta = |ft| / (mu fn) (docs/analysis.md); 0 for a contact without normal force.
    eta[c] = q.fn > 0.0 ? std::abs(q.ft) / (mu * q.fn) : 0.0;
    const Vec2 d = core::contact_branch(p, q);
    ends[2 * c] = {p.x[q.i], p.y[q.i]};
    ends[2 * c + 1] = {p.x[q.i] + d.x, p.y[q.i] + d.y};
  }
  integers(out, "Int32", "i", ci);
  integers(out, "Int32", "j", cj);
  doubles(out, "fn", fn);
  doubles(out, "ft", ft);
  doubles(out, "overlap", ov);
  if (files.has_eta) doubles(out, "eta", eta);
  if (labels) integers(out, "Int64", "cluster", labels->contact_cluster);
  out += "      </CellData>\n      <Points>\n";
  vectors(out, "Points", ends);
  out += "      </Points>\n      <Lines>\n";
  std::vector<std::int64_t> lconn(2 * nc), loffs(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    lconn[2 * c] = static_cast<std::int64_t>(2 * c);
    lconn[2 * c + 1] = static_cast<std::int64_t>(2 * c + 1);
    loffs[c] = static_cast<std::int64_t>(2 * c + 2);
  }
  integers(out, "Int64", "connectivity", lconn);
  integers(out, "Int64", "offsets", loffs);
  out += "      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  report_.bytes_written += write_file(files.contacts, out);

  entries_.push_back({k, mean_overlap, disks, contacts});
  report_.n_states = entries_.size();
  report_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return files;
}

VtkReport VtkSeriesWriter::finish() {
  const auto t0 = std::chrono::steady_clock::now();
  // ParaView needs distinct, increasing times: <xi_n> when it increases strictly (a compression
  // run), else the state index (e.g. several unjammed states with <xi_n> = 0).
  bool increasing = !entries_.empty();
  for (std::size_t q = 0; q < entries_.size(); ++q) {
    const double xi = entries_[q].mean_overlap;
    if (!(std::isfinite(xi) && xi > 0.0) || (q > 0 && !(xi > entries_[q - 1].mean_overlap)))
      increasing = false;
  }
  report_.time_is_mean_overlap = increasing;
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n";
  out += fmt::format("  <!-- timestep = {}; part 0 = disks, part 1 = contacts -->\n",
                     increasing ? "mean overlap <xi_n> [rbar]" : "state index");
  out += "  <Collection>\n";
  for (const auto& e : entries_) {
    const std::string t =
        increasing ? fmt::format("{}", e.mean_overlap) : fmt::format("{}", e.k);
    out += fmt::format("    <DataSet timestep=\"{}\" part=\"0\" file=\"{}\"/>\n", t, e.disks);
    out += fmt::format("    <DataSet timestep=\"{}\" part=\"1\" file=\"{}\"/>\n", t, e.contacts);
  }
  out += "  </Collection>\n</VTKFile>\n";
  report_.pvd = (std::filesystem::path(dir_) / "states.pvd").string();
  report_.bytes_written += write_file(report_.pvd, out);
  report_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report_;
}

}  // namespace jamkit::apps
