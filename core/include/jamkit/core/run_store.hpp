// jamkit::core run store — one HDF5 file per run (schema: docs/run-file.md).
//
// Hides HDF5 entirely: no HDF5 type appears here. The required names of docs/run-file.md are the
// only ones a reader requires, so a file written by a user's own h5py script can be analysed:
//   /            attribute `scene` (the scene text)
//   /states/<k>  datasets x, y, radius, angle, contacts/{i,j,fn,ft,overlap}
//                attributes Lx, Ly, mean_overlap, packing_fraction, max_residual, tol
// Everything else (provenance, velocities, springs, steps, wall time, ...) is optional.
//
// Writing is crash-safe: append_state() writes a complete copy next to the file (a temporary
// name unique to the writer) and renames it over the original, so a kill at any moment leaves
// every completed state readable. A run file has one writer: RunWriter (and write_named_arrays
// while it updates a file) holds an exclusive lock on the sibling `<file>.lock` for its whole
// life; a second writer in another process gets an InputError naming the holder (pid, host,
// command). Datasets carry Fletcher-32 checksums; a state whose data fails them is refused
// with an InputError naming the dataset. Only regular files are ever replaced. Environment
// failures (disk full, read-only or missing directory) are InputErrors naming the file; the
// file is then unchanged and no temporary is left behind. Details: docs/run-file.md.
//
//   core::RunWriter w = core::RunWriter::create("run.h5", scene.text, core::Provenance::current(seed));
//   w.append_state(packing, info);
//   core::RunReader r("run.h5");
//   core::StoredState s = r.read_state(r.n_states() - 1);
#pragma once

#include <cstdint>
#include <map>
#include <memory>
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
  // Read back only: scene_digest(scene text) of the run when the state was written ("" when
  // not recorded, as in files written before jamkit recorded it). Writers ignore this field.
  std::string scene_digest;
  std::map<std::string, double> extra;  // further numeric attributes, written as they are
};

struct StoredState {
  Packing packing;
  StateInfo info;
};

// FNV-1a 64-bit of the scene text as 16 hex digits: stored with every state so that a scene
// edited in the file after the states were written is recognised (docs/run-file.md).
std::string scene_digest(const std::string& scene_text);

// What RunWriter::create does with an existing file at its path.
enum class IfExists { replace, refuse };

class RunWriter {
 public:
  // Creates `path` with the scene text and provenance, and no state. An existing regular file
  // is replaced (IfExists::replace) or refused with an InputError (IfExists::refuse, checked
  // under the lock); anything else (a directory, a symlink, a device) is always refused.
  static RunWriter create(const std::string& path, const std::string& scene_text,
                          const Provenance& provenance, IfExists if_exists = IfExists::replace);
  // Opens an existing run to append states after its last one (for --resume). A symlink is
  // followed: its target is updated, the link stays.
  static RunWriter open_existing(const std::string& path);

  RunWriter(RunWriter&&) noexcept = default;
  RunWriter& operator=(RunWriter&&) noexcept = default;
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;
  ~RunWriter();

  // Appends /states/<n_states()>. All or nothing: on any failure the file is unchanged.
  void append_state(const Packing& p, const StateInfo& info);
  std::size_t n_states() const { return n_states_; }
  const std::string& path() const { return path_; }
  double write_seconds() const { return write_s_; }  // total time spent writing

 private:
  RunWriter(std::string path, std::size_t n, std::shared_ptr<void> lock, std::string digest)
      : path_(std::move(path)), n_states_(n), lock_(std::move(lock)), digest_(std::move(digest)) {}
  std::string path_;
  std::size_t n_states_ = 0;
  double write_s_ = 0.0;
  std::shared_ptr<void> lock_;  // the writer lock, released with the last RunWriter holding it
  std::string digest_;          // scene_digest of the run's scene, stored with every state
};

class RunReader {
 public:
  // Opens and checks the file; throws InputError (file, field, value) if it is not a run file.
  explicit RunReader(std::string path);

  std::size_t n_states() const { return n_states_; }
  const std::string& path() const { return path_; }
  std::string scene_text() const;                // "" when absent
  // The root attribute `scene`: nullopt when it is absent or not a string.
  std::optional<std::string> stored_scene() const;
  // The root attribute `seed`, read exactly: nullopt when absent or not an integer.
  std::optional<std::uint64_t> stored_seed() const;
  std::optional<Provenance> provenance() const;  // when recorded
  // Reads state k (0-based). Throws InputError for a missing state or malformed datasets.
  StoredState read_state(std::size_t k) const;
  // The attributes of state k only (no datasets read): for checks over every state.
  StateInfo read_state_info(std::size_t k) const;

 private:
  std::string path_;
  std::size_t n_states_ = 0;
};

// A flat table of named numeric columns (histograms, analysis tables) written to an HDF5 group
// of a run file or a separate file. Creates the file if missing; replaces the group if present.
// Takes the file's writer lock for the update (shared with a RunWriter of this process).
struct NamedArrays {
  std::map<std::string, std::vector<double>> columns;
  std::map<std::string, double> attributes;
  std::map<std::string, std::string> text_attributes;
};
void write_named_arrays(const std::string& path, const std::string& group, const NamedArrays& a);
// Several groups (group path -> arrays) in one crash-safe update: one file copy, not one per group.
// With `fresh_file`, the file is replaced by one holding only these groups.
void write_named_arrays(const std::string& path, const std::map<std::string, NamedArrays>& groups,
                        bool fresh_file = false);
NamedArrays read_named_arrays(const std::string& path, const std::string& group);
// Whether `path` is an HDF5 file holding `group` (false for a missing or unreadable file).
bool has_group(const std::string& path, const std::string& group);

}  // namespace jamkit::core
