// jamkit::core run store — one HDF5 file per run (schema: docs/run-file.md).
//
// Hides HDF5 entirely: no HDF5 type appears here. The required names of docs/run-file.md are the
// only ones a reader requires, so a file written by a user's own h5py script can be analysed:
//   /            attribute `scene` (the scene text)
//   /states/<k>  datasets x, y, radius, angle, contacts/{i,j,fn,ft,overlap}
//                attributes Lx, Ly, mean_overlap, packing_fraction, max_residual, tol
// Everything else (provenance, velocities, springs, steps, wall time, ...) is optional.
//
// Writing is crash-safe: append_state() writes a complete copy next to the file and renames it
// over the original, so a kill at any moment leaves every completed state readable.
//
//   core::RunWriter w = core::RunWriter::create("run.h5", scene.text, core::Provenance::current(seed));
//   w.append_state(packing, info);
//   core::RunReader r("run.h5");
//   core::StoredState s = r.read_state(r.n_states() - 1);
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "jamkit/core/packing.hpp"

namespace jamkit::core {

struct Provenance {
  std::string version;   // jamkit version
  std::string git_hash;  // of the build
  std::uint64_t seed = 0;
  std::string units = "rbar=1, force=kn*rbar, mass=r^2 (areal density 1/pi), time=sqrt(mbar/kn)";
  static Provenance current(std::uint64_t seed);
};

// Attributes of one stored state. Sentinels (NaN / -1) mean "not recorded".
struct StateInfo {
  double mean_overlap = kNaN;       // <xi_n> over contacts                  [rbar]
  double packing_fraction = kNaN;
  double max_residual = kNaN;       // max_i |F_i| / <fn>  (and torque residual below)
  double max_torque_residual = kNaN;  // max_i |tau_i| / (r_i <fn>)
  double tol = kNaN;                // relaxation tolerance asked for
  double mean_fn = kNaN;            // <fn>                                  [kn rbar]
  std::int64_t steps = -1;          // MD steps of this state's relaxation
  std::int64_t total_steps = -1;    // MD steps of the run so far
  double wall_s = kNaN;             // wall time of this state's relaxation  [s]
  double total_wall_s = kNaN;       // wall time of the run so far            [s]
  std::string termination;          // "converged", "max_steps", ... ("" if unknown)
  std::map<std::string, double> extra;  // further numeric attributes, written as they are
};

struct StoredState {
  Packing packing;
  StateInfo info;
};

class RunWriter {
 public:
  // Creates (or truncates) `path` with the scene text and provenance, and no state.
  static RunWriter create(const std::string& path, const std::string& scene_text,
                          const Provenance& provenance);
  // Opens an existing run to append states after its last one (for --resume).
  static RunWriter open_existing(const std::string& path);

  // Appends /states/<n_states()>. All or nothing: on any failure the file is unchanged.
  void append_state(const Packing& p, const StateInfo& info);
  std::size_t n_states() const { return n_states_; }
  const std::string& path() const { return path_; }
  double write_seconds() const { return write_s_; }  // total time spent writing

 private:
  RunWriter(std::string path, std::size_t n) : path_(std::move(path)), n_states_(n) {}
  std::string path_;
  std::size_t n_states_ = 0;
  double write_s_ = 0.0;
};

class RunReader {
 public:
  // Opens and checks the file; throws InputError (file, field, value) if it is not a run file.
  explicit RunReader(std::string path);

  std::size_t n_states() const { return n_states_; }
  const std::string& path() const { return path_; }
  std::string scene_text() const;                // "" when absent
  std::optional<Provenance> provenance() const;  // when recorded
  // Reads state k (0-based). Throws InputError for a missing state or malformed datasets.
  StoredState read_state(std::size_t k) const;

 private:
  std::string path_;
  std::size_t n_states_ = 0;
};

// A flat table of named numeric columns (histograms, analysis tables) written to an HDF5 group
// of a run file or a separate file. Creates the file if missing; replaces the group if present.
struct NamedArrays {
  std::map<std::string, std::vector<double>> columns;
  std::map<std::string, double> attributes;
  std::map<std::string, std::string> text_attributes;
};
void write_named_arrays(const std::string& path, const std::string& group, const NamedArrays& a);
// Several groups (group path -> arrays) in one crash-safe update: one file copy, not one per group.
void write_named_arrays(const std::string& path, const std::map<std::string, NamedArrays>& groups);
NamedArrays read_named_arrays(const std::string& path, const std::string& group);

}  // namespace jamkit::core
