// jamkit::apps VTK export (the CLI's `report --vtk`) — ParaView files of packings: VTK XML PolyData (.vtp) per state and a
// .pvd collection over <xi_n>.
//
// Hides the file format: callers hand over Packings; nothing VTK-specific leaks out (no VTK
// library is used, the XML is written directly, ascii, so that files are readable and diffable).
// Per state k two files are written (format: docs/report.md, "ParaView"):
//   state_<k>_disks.vtp     one point (vertex cell) per disk at (x, y, 0), point data radius,
//                           angle, velocity, net_force (vectors), torque, coordination
//   state_<k>_contacts.vtp  one line cell per contact from the centre of i to centre_i + d_ij
//                           (minimum image: a contact crossing the boundary sticks out of the
//                           box on i's side), cell data i, j, fn, ft, overlap and eta when mu > 0
// and states.pvd lists them with timestep = <xi_n> (the state index if <xi_n> does not increase).
// With rigid-cluster labels (jamkit report --vtk --clusters) the disks also carry point data
// cluster (the largest rigid cluster holding the disk, -1 none) and in_largest (1 when that is
// the state's largest cluster), the contacts cell data cluster (-1 outside the network).
//
//   apps::VtkSeriesWriter vtk("out/vtk", {});
//   for (k...) vtk.add(k, packing, info.mean_overlap);
//   apps::VtkReport rep = vtk.finish();  // writes out/vtk/states.pvd
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::apps {

using core::Packing;
using core::kNaN;

struct VtkOptions {
  // Coulomb mu for eta = |ft| / (mu fn). NaN: take packing.friction. 0 or unknown after that:
  // no eta array is written (frictionless scenes have no mobilization).
  double friction = kNaN;
  void validate() const;  // friction NaN or finite >= 0
};

// Rigid-cluster labels of one state (network::ClusterReport: particle_cluster, contact_cluster
// and the id of the largest cluster), written as the arrays above when given.
struct VtkClusterLabels {
  std::vector<std::int64_t> particle_cluster;  // per disk (-1: in no cluster)
  std::vector<std::int64_t> contact_cluster;   // per stored contact (-1: outside the network)
  std::int64_t largest = -1;                   // id of the largest cluster (-1: none)
};

struct VtkStateFiles {
  std::string disks;            // path of state_<k>_disks.vtp
  std::string contacts;         // path of state_<k>_contacts.vtp
  std::size_t n_disks = 0;
  std::size_t n_contacts = 0;
  bool has_eta = false;
};

struct VtkReport {
  std::string pvd;                   // "" until finish()
  std::size_t n_states = 0;
  bool time_is_mean_overlap = false; // false: timestep = state index (<xi_n> not increasing)
  std::size_t bytes_written = 0;
  double seconds = kNaN;             // total time spent writing
};

// Writes the states of one series into a directory (created if missing). Failure to create or
// write a file raises InputError naming the file.
class VtkSeriesWriter {
 public:
  VtkSeriesWriter(std::string dir, VtkOptions options);
  // Writes the two files of state k; mean_overlap is its <xi_n> (the .pvd time).
  // labels: optional rigid-cluster labels (sizes p.size() and p.contacts.size(), else InputError).
  VtkStateFiles add(std::size_t k, const Packing& p, double mean_overlap, const VtkClusterLabels* labels = nullptr);
  // Writes states.pvd listing every state added so far; returns what was written.
  VtkReport finish();

 private:
  struct Entry {
    std::size_t k;
    double mean_overlap;
    std::string disks, contacts;  // file names relative to dir_
  };
  std::string dir_;
  VtkOptions options_;
  std::vector<Entry> entries_;
  VtkReport report_;
};

}  // namespace jamkit::apps
