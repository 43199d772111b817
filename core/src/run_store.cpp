// HDF5 backend of the run store. The only file of jamkit::core that includes hdf5.h.
#include "jamkit/core/run_store.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"
#include "jamkit/version.hpp"

namespace jamkit::core {

namespace fs = std::filesystem;

namespace {

// 2: strings fixed-length in the object headers, the HDF5 1.10 format (chunk indexes with
// checksums), every attribute in its object header; 1: variable-length strings in the global
// heap, which carries no checksum (docs/run-file.md, Checksums).
constexpr int kFormatVersion = 2;
// Files of this format_version or later hold no variable-length string a reader must read.
constexpr int kFirstChecksummedFormat = 2;
// The longest text stored as one attribute: an attribute's message lives in its object header
// (checksummed) only below 64 KiB; a larger one would go into dense storage as an unchecked
// "huge" object.
constexpr std::size_t kMaxTextBytes = 60000;
// Attributes per object kept in the object header (HDF5 moves them to a fractal heap past 8 by
// default, where a text over 4 KiB would be a "huge" object without checksum).
constexpr unsigned kMaxCompactAttributes = 65535;

// RAII for an hid_t with its close function.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = H5I_INVALID_HID;
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  // Closes now and returns the close function's status (reset() ignores it).
  herr_t close_now() {
    herr_t status = 0;
    if (id_ >= 0 && close_) status = close_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

void silence_hdf5() {
  static const bool once = [] {
    // A file whose write failed (a full disk) cannot be closed by HDF5 and made its exit-time
    // cleanup crash; every file jamkit completes is closed explicitly, so none is needed.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

// Errors of the system rather than of jamkit: reported as InputError (exit code 2) naming the
// file, not as internal errors.
bool environment_errno(int e) {
  switch (e) {
    case ENOSPC: case EDQUOT: case EFBIG: case EROFS: case EACCES: case EPERM: case ENOENT:
    case ENOTDIR: case EISDIR: case EIO: case ENAMETOOLONG: case ELOOP: case EMFILE: case ENFILE:
      return true;
    default:
      return false;
  }
}

std::string errno_text(int e) {
  if (e == EFBIG) return std::string(std::strerror(e)) + " (the file size limit, ulimit -f)";
  return std::strerror(e);
}

// The errno an HDF5 failure reports in its error stack ("errno = 28, ..."), else 0.
int hdf5_errno() {
  std::string text;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD,
           [](unsigned, const H5E_error2_t* err, void* data) -> herr_t {
             if (err->desc) *static_cast<std::string*>(data) += std::string(err->desc) + "\n";
             return 0;
           },
           &text);
  H5Eclear2(H5E_DEFAULT);
  // HDF5 writes "... errno = 28, error message = ..." (std::regex cost 10 CPU s to compile here).
  const std::string key = "errno = ";
  for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    int e = 0;
    const char* first = text.data() + at + key.size();
    const auto [end, ec] = std::from_chars(first, text.data() + text.size(), e);
    if (ec == std::errc() && end != first) return e;
  }
  return 0;
}

// A failure while writing `path`: what failed, and the errno behind it when there is one.
struct WriteFailure : std::runtime_error {
  WriteFailure(const std::string& what, int e) : std::runtime_error(what), err(e) {}
  int err;
};

[[noreturn]] void write_failure(const std::string& path, const std::string& what) {
  const int saved = errno;
  int e = hdf5_errno();
  if (e == 0) e = saved;
  throw WriteFailure(fmt::format("{}: HDF5 write failed: {}", path, what), e);
}

void check(herr_t status, const std::string& path, const std::string& what) {
  if (status < 0) write_failure(path, what);
}

// Group (and file) creation: every attribute stays in the object header (kMaxCompactAttributes).
Handle group_creation() {
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  H5Pset_attr_phase_change(gcpl.get(), kMaxCompactAttributes, kMaxCompactAttributes);
  return gcpl;
}

Handle create_group(hid_t parent, const std::string& name, const std::string& path) {
  Handle gcpl = group_creation();
  hid_t g = H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT);
  if (g < 0) write_failure(path, "create group " + name);
  return {g, H5Gclose};
}

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <>
hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }

// Elements per chunk of a stored dataset (512 KiB of float64): one chunk for all but the
// largest packings, each chunk checked on its own.
constexpr hsize_t kChunkElements = 65536;

// Every non-empty dataset is chunked with the Fletcher-32 filter, so a reader detects a
// corrupted chunk (docs/run-file.md, Checksums). An empty dataset holds no data to check.
template <class T>
void write_dataset(hid_t parent, const std::string& name, const std::vector<T>& v,
                   const std::string& path) {
  hsize_t dims[1] = {static_cast<hsize_t>(v.size())};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!v.empty()) {
    const hsize_t chunk[1] = {std::min<hsize_t>(dims[0], kChunkElements)};
    check(H5Pset_chunk(dcpl.get(), 1, chunk), path, "chunk layout of " + name);
    check(H5Pset_fletcher32(dcpl.get()), path, "Fletcher-32 filter of " + name);
  }
  Handle ds(H5Dcreate2(parent, name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT,
                       dcpl.get(), H5P_DEFAULT),
            H5Dclose);
  if (!ds.valid()) write_failure(path, "create dataset " + name);
  if (!v.empty())
    check(H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), path,
          "write dataset " + name);
}

template <class T>
void write_attr(hid_t obj, const std::string& name, T value, const std::string& path) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle a(H5Acreate2(obj, name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) write_failure(path, "create attribute " + name);
  check(H5Awrite(a.get(), native_type<T>(), &value), path, "write attribute " + name);
}

// A string attribute, fixed-length (null-terminated, UTF-8): its bytes live in the object
// header and are covered by its checksum, never in the global heap of a variable-length string
// (docs/run-file.md, Checksums). h5py reads it as bytes (numpy.bytes_).
void write_string_attr(hid_t obj, const std::string& name, const std::string& value,
                       const std::string& path) {
  if (value.size() > kMaxTextBytes)
    throw InputError(path, 0, name, fmt::format("{} bytes", value.size()),
                     fmt::format("a run file stores texts of at most {} bytes", kMaxTextBytes));
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), value.size() + 1);
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle a(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) write_failure(path, "create attribute " + name);
  check(H5Awrite(a.get(), type.get(), value.c_str()), path, "write attribute " + name);
}

int fsync_path(const fs::path& p) {
  int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int rc = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return rc;
}

// The file a path names once symlinks of its directories are resolved (the file itself may not
// exist yet): the key of its writer lock.
fs::path resolved(const std::string& path) {
  std::error_code ec;
  fs::path abs = fs::absolute(path, ec);
  if (ec) abs = path;
  fs::path parent = abs.parent_path();
  fs::path canon_parent = fs::weakly_canonical(parent, ec);
  if (ec) canon_parent = parent;
  return canon_parent / abs.filename();
}

// "pid 123 on host h since 2026-01-01T10:00:00Z: jamkit generate ..." for the lock file.
std::string holder_text() {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  std::string cmd;
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (char c : raw) cmd += c == '\0' ? ' ' : c;
  while (!cmd.empty() && cmd.back() == ' ') cmd.pop_back();
  if (cmd.size() > 300) cmd = cmd.substr(0, 300) + "...";
  const std::time_t now = std::time(nullptr);
  char when[32] = {0};
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return fmt::format("pid {} on host {} since {}: {}", ::getpid(), host, when, cmd.empty() ? "?" : cmd);
}

// The exclusive writer lock of one run file: flock on the sibling `<file>.lock`, which holds the
// holder's pid, host and command. The lock file is removed when the lock is released; a lock
// file left by a killed writer is not locked and is taken over. Within one process the lock is
// shared (a RunWriter and write_named_arrays on the same file): one writer per process is the
// program's own business, one writer per file across processes is the guarantee.
class RunLock {
 public:
  static std::shared_ptr<RunLock> acquire(const std::string& path) {
    const fs::path file = resolved(path);
    const std::string key = file.string();
    static std::mutex m;
    static std::map<std::string, std::weak_ptr<RunLock>> held;
    std::lock_guard<std::mutex> guard(m);
    if (auto existing = held[key].lock()) return existing;
    const std::string lock_path = key + ".lock";
    for (int attempt = 0; attempt < 100; ++attempt) {
      const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
      if (fd < 0) {
        const int e = errno;
        throw InputError(path, 0, "lock file", lock_path,
                         fmt::format("cannot be created ({}): the run file cannot be written here",
                                     errno_text(e)));
      }
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int e = errno;
        std::string holder(512, '\0');
        const ssize_t n = ::pread(fd, holder.data(), holder.size(), 0);
        holder.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
        while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\0')) holder.pop_back();
        ::close(fd);
        if (e == EWOULDBLOCK)
          throw InputError(path, 0, "lock", lock_path,
                           fmt::format("another writer holds this run file ({}); a run file has one "
                                       "writer: wait for it to finish or stop it",
                                       holder.empty() ? "holder not recorded yet" : holder));
        throw InputError(path, 0, "lock file", lock_path,
                         fmt::format("cannot be locked ({})", errno_text(e)));
      }
      // The file locked must still be the one at lock_path (a releasing writer unlinks it).
      struct stat a {}, b {};
      if (::fstat(fd, &a) != 0 || ::stat(lock_path.c_str(), &b) != 0 || a.st_ino != b.st_ino ||
          a.st_dev != b.st_dev) {
        ::close(fd);
        continue;
      }
      const std::string text = holder_text() + "\n";
      if (::ftruncate(fd, 0) == 0) {
        const ssize_t w = ::pwrite(fd, text.data(), text.size(), 0);
        (void)w;  // the holder's description is informative only (a full disk may refuse it)
      }
      auto lock = std::shared_ptr<RunLock>(new RunLock(file, lock_path, fd));
      lock->remove_stale_temporaries();
      held[key] = lock;
      return lock;
    }
    throw InputError(path, 0, "lock file", lock_path, "keeps being replaced by other writers");
  }

  ~RunLock() {
    ::unlink(lock_path_.c_str());  // still locked: a waiting writer re-checks the inode
    ::close(fd_);
  }

  // A fresh temporary name next to the file, unique to this writer and this write.
  fs::path temporary() {
    static std::atomic<unsigned> counter{0};
    static const unsigned salt = std::random_device{}();
    return fs::path(file_.string() + fmt::format(".partial-{}-{:08x}-{}", ::getpid(), salt, counter++));
  }

 private:
  RunLock(fs::path file, std::string lock_path, int fd)
      : file_(std::move(file)), lock_path_(std::move(lock_path)), fd_(fd) {}

  // Temporaries of this file can only be left by a writer that died while holding the lock
  // (every write happens under it): removed once the lock is ours. `.partial` alone is the
  // fixed name of jamkit before unique names.
  void remove_stale_temporaries() {
    const std::string prefix = file_.filename().string() + ".partial";
    std::error_code ec;
    for (fs::directory_iterator it(file_.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.rfind(prefix, 0) == 0 && (name.size() == prefix.size() || name[prefix.size()] == '-')) {
        std::error_code rm;
        fs::remove(it->path(), rm);
      }
    }
  }

  fs::path file_;
  std::string lock_path_;
  int fd_ = -1;
};

// File access: the 1.10 file format or later, whose metadata carries checksums of its own:
// superblock, object headers with their attributes, and the chunk indexes (single-chunk and
// fixed-array; the 1.8 format indexes chunks with version-1 B-trees, which have none).
// docs/run-file.md, Checksums.
Handle file_access() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_LATEST);
  return fapl;
}

// File creation: the root group keeps its attributes in its object header, as every group.
Handle file_creation() {
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_attr_phase_change(fcpl.get(), kMaxCompactAttributes, kMaxCompactAttributes);
  return fcpl;
}

// Refuses to replace anything but a regular file (a symlink, directory, device, FIFO).
void check_replaceable(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // absent: created
  if (S_ISREG(st.st_mode)) return;
  const char* what = S_ISDIR(st.st_mode)   ? "is a directory"
                     : S_ISLNK(st.st_mode) ? "is a symbolic link (its target is not replaced: name the target itself)"
                     : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "is a device"
                                                                  : "is not a regular file";
  throw InputError(path, 0, "output", path, std::string(what) + ": only regular files are replaced");
}

// An environment failure of a write as InputError (exit code 2) naming the file; anything else
// stays an internal error.
[[noreturn]] void rethrow_write_failure(const std::string& path, const std::string& field, int err,
                                        const std::string& what, const std::string& consequence) {
  if (environment_errno(err))
    throw InputError(path, 0, field, errno_text(err), "cannot be written: " + consequence);
  throw std::runtime_error(fmt::format("{} ({}): {}", what, err ? errno_text(err) : "no errno", consequence));
}

// Applies `modify` to a copy of `path` (or a new file when `fresh`), then renames the copy over
// the original: a crash at any moment leaves either the old or the new complete file. Runs under
// the file's writer lock; on any failure the temporary is removed and `path` is unchanged.
// `field` and `consequence` name what was being written in an error message.
void atomic_update(const std::string& path, bool fresh, const std::function<void(hid_t)>& modify,
                   const std::string& field = "file",
                   const std::string& consequence = "the file is unchanged",
                   IfExists if_exists = IfExists::replace) {
  silence_hdf5();
  const auto lock = RunLock::acquire(path);
  check_replaceable(path);
  const fs::path target(path);
  std::error_code ec;
  if (if_exists == IfExists::refuse && fs::exists(fs::symlink_status(target, ec)))
    throw InputError(path, 0, "output", path, "exists: give --force to replace it");
  const fs::path tmp = lock->temporary();
  auto cleanup = [&] {
    std::error_code rm;
    fs::remove(tmp, rm);
  };
  try {
    Handle fapl = file_access();
    hid_t f;
    if (fresh || !fs::exists(target)) {
      f = H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, file_creation().get(), fapl.get());
    } else {
      fs::copy_file(target, tmp, fs::copy_options::none, ec);
      if (ec) throw WriteFailure(fmt::format("{}: copy to {} failed", path, tmp.string()), ec.value());
      f = H5Fopen(tmp.c_str(), H5F_ACC_RDWR, fapl.get());
    }
    if (f < 0) write_failure(path, "cannot open " + tmp.string() + " for writing");
    Handle file(f, H5Fclose);
    modify(file.get());
    check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), path, "flush");
    if (file.close_now() < 0) write_failure(path, "close");  // its errors are write errors too
    if (const int e = fsync_path(tmp); e != 0) throw WriteFailure(path + ": fsync failed", e);
    if (::rename(tmp.c_str(), target.c_str()) != 0) throw WriteFailure(path + ": rename failed", errno);
  } catch (const WriteFailure& w) {
    cleanup();
    rethrow_write_failure(path, field, w.err, w.what(), consequence);
  } catch (...) {
    cleanup();
    throw;
  }
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fsync_path(dir);
}

// ---- reading ----

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {
    silence_hdf5();
    if (!fs::exists(path_)) throw InputError(path_, 0, "", "", "no such file");
    if (H5Fis_hdf5(path_.c_str()) <= 0)
      throw InputError(path_, 0, "", "", "not an HDF5 file, or truncated");
    hid_t f = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) throw InputError(path_, 0, "", "", "cannot open as HDF5 (corrupt or truncated)");
    file_ = Handle(f, H5Fclose);
    const auto version = attr_int64(file_.get(), "format_version");
    checksummed_format_ = version && *version >= kFirstChecksummedFormat;
  }
  hid_t file() const { return file_.get(); }
  const std::string& path() const { return path_; }

  bool has_link(hid_t parent, const std::string& name) const {
    const htri_t e = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
    if (e < 0) corrupt(child_name(parent, name));
    return e > 0;
  }

  // An object header that cannot be read (it fails its checksum, or a truncated or corrupt
  // file): refused, never taken for "absent" (a run of no states, a missing attribute).
  [[noreturn]] void corrupt(const std::string& field) const {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(path_, 0, field, "", "cannot be read: corrupt file (its metadata fails its checksum?)");
  }

  static std::string child_name(hid_t parent, const std::string& name) {
    const std::string p = object_name(parent);
    return (p.empty() || p.back() != '/' ? p + "/" : p) + name;
  }

  bool has_attr(hid_t obj, const std::string& name) const {
    const htri_t e = H5Aexists(obj, name.c_str());
    if (e < 0) corrupt(object_name(obj) + "@" + name);
    return e > 0;
  }

  Handle open_group(hid_t parent, const std::string& name, const std::string& field) const {
    if (!has_link(parent, name)) throw InputError(path_, 0, field, "", "missing group");
    hid_t g = H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
    if (g < 0) throw InputError(path_, 0, field, "", "not a readable group");
    return {g, H5Gclose};
  }

  template <class T>
  std::vector<T> dataset(hid_t parent, const std::string& name, const std::string& field) const {
    if (!has_link(parent, name)) throw InputError(path_, 0, field, "", "missing dataset");
    Handle ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.valid()) throw InputError(path_, 0, field, "", "not a readable dataset");
    Handle space(H5Dget_space(ds.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank != 1)
      throw InputError(path_, 0, field, fmt::format("rank {}", rank), "expected a 1-D dataset");
    hsize_t n = 0;
    H5Sget_simple_extent_dims(space.get(), &n, nullptr);
    Handle type(H5Dget_type(ds.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT)
      throw InputError(path_, 0, field, "", "expected a numeric dataset");
    if (std::is_integral_v<T> && cls != H5T_INTEGER)
      throw InputError(path_, 0, field, "floating point", "expected an integer dataset (particle indices)");
    std::vector<T> v(n);
    if (n > 0 && H5Dread(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) {
      if (has_fletcher32(ds.get()))
        throw InputError(path_, 0, field, "", "fails its Fletcher-32 checksum: the stored data is corrupt");
      throw InputError(path_, 0, field, "", "dataset cannot be read (truncated or corrupt file?)");
    }
    return v;
  }

  static bool has_fletcher32(hid_t ds) {
    Handle dcpl(H5Dget_create_plist(ds), H5Pclose);
    if (!dcpl.valid()) return false;
    const int n = H5Pget_nfilters(dcpl.get());
    for (int k = 0; k < n; ++k) {
      unsigned flags = 0;
      std::size_t nelmts = 0;
      if (H5Pget_filter2(dcpl.get(), static_cast<unsigned>(k), &flags, &nelmts, nullptr, 0, nullptr, nullptr) ==
          H5Z_FILTER_FLETCHER32)
        return true;
    }
    return false;
  }

  std::optional<double> attr_double(hid_t obj, const std::string& name) const {
    if (!has_attr(obj, name)) return std::nullopt;
    Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.valid()) corrupt(object_name(obj) + "@" + name);
    Handle space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
    Handle type(H5Aget_type(a.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) return std::nullopt;
    double v = 0.0;
    if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) corrupt(object_name(obj) + "@" + name);
    return v;
  }

  std::optional<std::int64_t> attr_int64(hid_t obj, const std::string& name) const {
    if (!has_attr(obj, name)) return std::nullopt;
    Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.valid()) corrupt(object_name(obj) + "@" + name);
    Handle space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
    Handle type(H5Aget_type(a.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_INTEGER) return std::nullopt;
    std::int64_t v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) corrupt(object_name(obj) + "@" + name);
    return v;
  }

  double required_attr(hid_t obj, const std::string& name, const std::string& field) const {
    if (!has_attr(obj, name)) throw InputError(path_, 0, field, "", "missing attribute");
    auto v = attr_double(obj, name);
    if (!v) throw InputError(path_, 0, field, "", "expected a numeric scalar attribute");
    return *v;
  }

  std::optional<std::string> attr_string(hid_t obj, const std::string& name) const {
    if (!has_attr(obj, name)) return std::nullopt;
    Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.valid()) corrupt(object_name(obj) + "@" + name);
    Handle type(H5Aget_type(a.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING) return std::nullopt;
    Handle space(H5Aget_space(a.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
    if (H5Tis_variable_str(type.get()) > 0) {
      // Its bytes are in the global heap, which has no checksum: libhdf5 follows a corrupted
      // descriptor out of the heap (docs/run-file.md, Checksums). A file of the checksummed
      // format holds none (another tool wrote this one into it): refused, never followed.
      if (checksummed_format_)
        throw InputError(path_, 0, object_name(obj) + "@" + name, "variable-length string",
                         fmt::format("a format_version {} run file stores strings fixed-length (checksummed); "
                                     "rewrite it as one (h5py: numpy.bytes_)",
                                     kFirstChecksummedFormat));
      Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), H5T_VARIABLE);
      H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
      char* p = nullptr;
      if (H5Aread(a.get(), mem.get(), &p) < 0) corrupt(object_name(obj) + "@" + name);
      std::string s = p ? p : "";
      H5free_memory(p);
      return s;
    }
    // Fixed-length: the stored bytes as they are (any padding), up to the first null.
    const std::size_t n = H5Tget_size(type.get());
    if (n > H5Aget_storage_size(a.get()))  // a corrupted size: never allocated
      throw InputError(path_, 0, object_name(obj) + "@" + name, fmt::format("a string of {} bytes", n),
                       fmt::format("the attribute stores {} bytes (corrupt file?)", H5Aget_storage_size(a.get())));
    std::string s(n, '\0');
    if (n > 0 && H5Aread(a.get(), type.get(), s.data()) < 0) corrupt(object_name(obj) + "@" + name);
    s.resize(std::strlen(s.c_str()));
    return s;
  }

  // The HDF5 path of an open object ("/", "/states/3"), for messages.
  static std::string object_name(hid_t obj) {
    char buf[256] = {0};
    if (H5Iget_name(obj, buf, sizeof buf) <= 0) return "";
    return buf;
  }

  std::vector<std::string> child_names(hid_t group) const {
    std::vector<std::string> names;
    if (H5Literate(
            group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
            [](hid_t, const char* name, const H5L_info_t*, void* op) -> herr_t {
              static_cast<std::vector<std::string>*>(op)->emplace_back(name);
              return 0;
            },
            &names) < 0)
      corrupt(object_name(group));
    return names;
  }

 private:
  std::string path_;
  Handle file_;
  bool checksummed_format_ = false;  // format_version >= kFirstChecksummedFormat
};

std::size_t count_states(const Reader& r) {
  if (!r.has_link(r.file(), "states")) return 0;
  Handle states = r.open_group(r.file(), "states", "/states");
  const auto names = r.child_names(states.get());
  // Names are unique, so all of them in [0, n) means exactly 0..n-1.
  for (const auto& n : names) {
    std::size_t k = 0;
    auto [p, ec] = std::from_chars(n.data(), n.data() + n.size(), k);
    if (ec != std::errc() || p != n.data() + n.size() || k >= names.size())
      throw InputError(r.path(), 0, "/states/" + n, "",
                       "state groups must be named 0, 1, ..., n-1 in order of compression");
  }
  return names.size();
}

}  // namespace

Provenance Provenance::current(std::uint64_t seed) {
  Provenance p;
  p.version = kVersion;
  p.git_hash = kGitHash;
  p.seed = seed;
  return p;
}

std::string scene_digest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return fmt::format("{:016x}", h);
}

RunWriter RunWriter::create(const std::string& path, const std::string& scene_text,
                            const Provenance& prov, IfExists if_exists) {
  auto lock = RunLock::acquire(path);
  atomic_update(
      path, true,
      [&](hid_t f) {
        write_string_attr(f, "scene", scene_text, path);
        write_string_attr(f, "format", "jamkit-run", path);
        write_attr<std::int64_t>(f, "format_version", kFormatVersion, path);
        write_string_attr(f, "jamkit_version", prov.version, path);
        write_string_attr(f, "git_hash", prov.git_hash, path);
        write_attr<std::int64_t>(f, "seed", static_cast<std::int64_t>(prov.seed), path);
        write_string_attr(f, "units", prov.units, path);
        create_group(f, "states", path);
      },
      "file", "no run file was created", if_exists);
  return RunWriter(path, 0, std::move(lock), scene_digest(scene_text));
}

RunWriter RunWriter::open_existing(const std::string& path) {
  std::error_code ec;
  std::string target = path;
  if (fs::is_symlink(fs::symlink_status(path, ec))) target = fs::canonical(path, ec).string();
  if (ec) target = path;
  auto lock = RunLock::acquire(target);  // before reading: nobody appends behind our back
  Reader r(target);
  const auto scene = r.attr_string(r.file(), "scene");
  return RunWriter(target, count_states(r), std::move(lock), scene ? scene_digest(*scene) : std::string());
}

RunWriter::~RunWriter() = default;

void RunWriter::append_state(const Packing& p, const StateInfo& info) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string name = std::to_string(n_states_);
  const std::string kept = n_states_ == 0 ? std::string("the run file is unchanged (no state stored yet)")
                                          : fmt::format("the run file is unchanged, holding states 0..{}; "
                                                        "continue with: jamkit generate --resume {}",
                                                        n_states_ - 1, path_);
  atomic_update(path_, false, [&](hid_t f) {
    Handle states = H5Lexists(f, "states", H5P_DEFAULT) > 0
                        ? Handle(H5Gopen2(f, "states", H5P_DEFAULT), H5Gclose)
                        : create_group(f, "states", path_);
    Handle g = create_group(states.get(), name, path_);
    const hid_t gid = g.get();
    write_dataset(gid, "x", p.x, path_);
    write_dataset(gid, "y", p.y, path_);
    write_dataset(gid, "radius", p.radius, path_);
    write_dataset(gid, "angle", p.angle.empty() ? std::vector<double>(p.size(), 0.0) : p.angle, path_);
    if (!p.vx.empty()) write_dataset(gid, "vx", p.vx, path_);
    if (!p.vy.empty()) write_dataset(gid, "vy", p.vy, path_);
    if (!p.omega.empty()) write_dataset(gid, "omega", p.omega, path_);
    Handle c = create_group(gid, "contacts", path_);
    const std::size_t nc = p.contacts.size();
    std::vector<std::int32_t> ci(nc), cj(nc);
    std::vector<double> fn(nc), ft(nc), ov(nc), bx(nc), by(nc), sp(nc);
    for (std::size_t k = 0; k < nc; ++k) {
      const Contact& q = p.contacts[k];
      ci[k] = q.i, cj[k] = q.j, fn[k] = q.fn, ft[k] = q.ft, ov[k] = q.overlap;
      bx[k] = q.branch_x, by[k] = q.branch_y, sp[k] = q.spring;
    }
    write_dataset(c.get(), "i", ci, path_);
    write_dataset(c.get(), "j", cj, path_);
    write_dataset(c.get(), "fn", fn, path_);
    write_dataset(c.get(), "ft", ft, path_);
    write_dataset(c.get(), "overlap", ov, path_);
    write_dataset(c.get(), "branch_x", bx, path_);
    write_dataset(c.get(), "branch_y", by, path_);
    write_dataset(c.get(), "spring", sp, path_);
    write_attr(gid, "Lx", p.box.lx, path_);
    write_attr(gid, "Ly", p.box.ly, path_);
    write_attr(gid, "mean_overlap", info.mean_overlap, path_);
    write_attr(gid, "packing_fraction", info.packing_fraction, path_);
    write_attr(gid, "max_residual", info.max_residual, path_);
    write_attr(gid, "max_torque_residual", info.max_torque_residual, path_);
    write_attr(gid, "tol", info.tol, path_);
    write_attr(gid, "mean_fn", info.mean_fn, path_);
    write_attr(gid, "friction", p.friction, path_);
    write_attr<std::int64_t>(gid, "steps", info.steps, path_);
    write_attr<std::int64_t>(gid, "total_steps", info.total_steps, path_);
    write_attr(gid, "wall_s", info.wall_s, path_);
    write_attr(gid, "total_wall_s", info.total_wall_s, path_);
    write_attr<std::int64_t>(gid, "n_particles", static_cast<std::int64_t>(p.size()), path_);
    write_attr<std::int64_t>(gid, "n_contacts", static_cast<std::int64_t>(nc), path_);
    write_string_attr(gid, "termination", info.termination, path_);
    if (!digest_.empty()) write_string_attr(gid, "scene_digest", digest_, path_);
    for (const auto& [k, v] : info.extra) write_attr(gid, k, v, path_);
  }, "/states/" + name, kept);
  ++n_states_;
  write_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

RunReader::RunReader(std::string path) : path_(std::move(path)) {
  Reader r(path_);
  n_states_ = count_states(r);
}

std::string RunReader::scene_text() const { return stored_scene().value_or(""); }

std::optional<std::uint64_t> RunReader::stored_seed() const {
  Reader r(path_);
  const auto v = r.attr_int64(r.file(), "seed");
  if (!v) return std::nullopt;
  return static_cast<std::uint64_t>(*v);  // written as the int64 of the uint64 seed
}

std::optional<std::string> RunReader::stored_scene() const {
  Reader r(path_);
  return r.attr_string(r.file(), "scene");
}

std::optional<Provenance> RunReader::provenance() const {
  Reader r(path_);
  auto v = r.attr_string(r.file(), "jamkit_version");
  if (!v) return std::nullopt;
  Provenance p;
  p.version = *v;
  p.git_hash = r.attr_string(r.file(), "git_hash").value_or("");
  p.seed = static_cast<std::uint64_t>(r.attr_int64(r.file(), "seed").value_or(0));
  p.units = r.attr_string(r.file(), "units").value_or("");
  return p;
}

namespace {
// The attributes of the state group `gid` (named `base` in messages).
StateInfo read_info(const Reader& r, hid_t gid, const std::string& base) {
  StateInfo in;
  in.mean_overlap = r.required_attr(gid, "mean_overlap", base + "@mean_overlap");
  in.packing_fraction = r.required_attr(gid, "packing_fraction", base + "@packing_fraction");
  in.max_residual = r.required_attr(gid, "max_residual", base + "@max_residual");
  in.tol = r.required_attr(gid, "tol", base + "@tol");
  in.max_torque_residual = r.attr_double(gid, "max_torque_residual").value_or(kNaN);
  in.mean_fn = r.attr_double(gid, "mean_fn").value_or(kNaN);
  in.steps = static_cast<std::int64_t>(r.attr_double(gid, "steps").value_or(-1.0));
  in.total_steps = static_cast<std::int64_t>(r.attr_double(gid, "total_steps").value_or(-1.0));
  in.wall_s = r.attr_double(gid, "wall_s").value_or(kNaN);
  in.total_wall_s = r.attr_double(gid, "total_wall_s").value_or(kNaN);
  in.termination = r.attr_string(gid, "termination").value_or("");
  in.scene_digest = r.attr_string(gid, "scene_digest").value_or("");
  // Every other numeric scalar attribute goes back into `extra` (the engine keeps what a resumed
  // run needs there), so append_state(read_state(k)) round-trips.
  static const std::set<std::string> known = {
      "Lx", "Ly", "mean_overlap", "packing_fraction", "max_residual", "max_torque_residual", "tol",
      "mean_fn", "friction", "steps", "total_steps", "wall_s", "total_wall_s", "n_particles",
      "n_contacts", "termination", "scene_digest"};
  std::vector<std::string> names;
  if (H5Aiterate2(gid, H5_INDEX_NAME, H5_ITER_INC, nullptr,
                  [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
                    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
                    return 0;
                  },
                  &names) < 0)
    r.corrupt(base);
  for (const auto& name : names)
    if (!known.count(name))
      if (auto v = r.attr_double(gid, name)) in.extra[name] = *v;
  return in;
}
}  // namespace

// Names the valid range when k is outside it (one message for read_state and read_state_info).
static void check_state_index(const std::string& path, std::size_t k, std::size_t n_states) {
  if (k >= n_states)
    throw InputError(path, 0, "state", std::to_string(k),
                     n_states == 0 ? std::string("the run holds no state")
                                   : fmt::format("the run holds states 0..{}", n_states - 1));
}

StoredState RunReader::read_state(std::size_t k) const {
  check_state_index(path_, k, n_states_);
  Reader r(path_);
  const std::string base = fmt::format("/states/{}", k);
  Handle states = r.open_group(r.file(), "states", "/states");
  Handle g = r.open_group(states.get(), std::to_string(k), base);
  const hid_t gid = g.get();
  StoredState s;
  Packing& p = s.packing;
  p.box.lx = r.required_attr(gid, "Lx", base + "@Lx");
  p.box.ly = r.required_attr(gid, "Ly", base + "@Ly");
  p.x = r.dataset<double>(gid, "x", base + "/x");
  p.y = r.dataset<double>(gid, "y", base + "/y");
  p.radius = r.dataset<double>(gid, "radius", base + "/radius");
  p.angle = r.dataset<double>(gid, "angle", base + "/angle");
  for (auto [name, vec] : {std::pair{"vx", &p.vx}, std::pair{"vy", &p.vy}, std::pair{"omega", &p.omega}})
    if (r.has_link(gid, name)) *vec = r.dataset<double>(gid, name, base + "/" + name);
  Handle c = r.open_group(gid, "contacts", base + "/contacts");
  const std::string cb = base + "/contacts/";
  const auto ci = r.dataset<std::int64_t>(c.get(), "i", cb + "i");
  const auto cj = r.dataset<std::int64_t>(c.get(), "j", cb + "j");
  const auto fn = r.dataset<double>(c.get(), "fn", cb + "fn");
  const auto ft = r.dataset<double>(c.get(), "ft", cb + "ft");
  const auto ov = r.dataset<double>(c.get(), "overlap", cb + "overlap");
  const std::size_t nc = ci.size();
  auto optional = [&](const char* name) {
    return r.has_link(c.get(), name) ? r.dataset<double>(c.get(), name, cb + name) : std::vector<double>{};
  };
  const auto bx = optional("branch_x"), by = optional("branch_y"), sp = optional("spring");
  for (auto [name, n] : {std::pair{"j", cj.size()}, std::pair{"fn", fn.size()}, std::pair{"ft", ft.size()},
                         std::pair{"overlap", ov.size()}})
    if (n != nc)
      throw InputError(path_, 0, cb + name, fmt::format("{} entries", n),
                       fmt::format("expected {} (as many as contacts/i)", nc));
  for (auto [name, v] : {std::pair{"branch_x", &bx}, std::pair{"branch_y", &by}, std::pair{"spring", &sp}})
    if (!v->empty() && v->size() != nc)
      throw InputError(path_, 0, cb + name, fmt::format("{} entries", v->size()),
                       fmt::format("expected {} (as many as contacts/i)", nc));
  p.contacts.resize(nc);
  const std::int64_t n = static_cast<std::int64_t>(p.x.size());
  for (std::size_t q = 0; q < nc; ++q) {
    for (auto [name, idx] : {std::pair{"i", ci[q]}, std::pair{"j", cj[q]}})
      if (idx < 0 || idx > std::numeric_limits<std::int32_t>::max())  // the rest: validate_packing
        throw InputError(path_, 0, fmt::format("{}{}[{}]", cb, name, q), std::to_string(idx),
                         fmt::format("particle index out of range [0, {})", n));
    Contact& ct = p.contacts[q];
    ct.i = static_cast<std::int32_t>(ci[q]);
    ct.j = static_cast<std::int32_t>(cj[q]);
    ct.fn = fn[q], ct.ft = ft[q], ct.overlap = ov[q];
    if (!sp.empty()) ct.spring = sp[q];
    if (!bx.empty() && !by.empty()) {
      ct.branch_x = bx[q], ct.branch_y = by[q];
    }
  }
  p.friction = r.attr_double(gid, "friction").value_or(kNaN);
  validate_packing(p, path_ + ":" + base, {.check_branch = !bx.empty() && !by.empty()});
  if (bx.empty() || by.empty()) {
    // Derive branch vectors from positions (minimum image); the stored overlap is kept.
    for (auto& ct : p.contacts) {
      const Vec2 d = p.box.minimum_image(p.x[ct.j] - p.x[ct.i], p.y[ct.j] - p.y[ct.i]);
      ct.branch_x = d.x, ct.branch_y = d.y;
    }
  }


  s.info = read_info(r, gid, base);
  return s;
}

StateInfo RunReader::read_state_info(std::size_t k) const {
  check_state_index(path_, k, n_states_);
  Reader r(path_);
  const std::string base = fmt::format("/states/{}", k);
  Handle states = r.open_group(r.file(), "states", "/states");
  Handle g = r.open_group(states.get(), std::to_string(k), base);
  return read_info(r, g.get(), base);
}

namespace {
void write_group(hid_t f, const std::string& path, const std::string& group, const NamedArrays& a) {
  // Create intermediate groups, replacing the leaf.
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  if (H5Lexists(f, group.c_str(), H5P_DEFAULT) > 0) H5Ldelete(f, group.c_str(), H5P_DEFAULT);
  Handle g(H5Gcreate2(f, group.c_str(), lcpl.get(), group_creation().get(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) write_failure(path, "create group " + group);
  for (const auto& [k, v] : a.columns) write_dataset(g.get(), k, v, path);
  for (const auto& [k, v] : a.attributes) write_attr(g.get(), k, v, path);
  for (const auto& [k, v] : a.text_attributes) write_string_attr(g.get(), k, v, path);
}
}  // namespace

void write_named_arrays(const std::string& path, const std::string& group, const NamedArrays& a) {
  atomic_update(path, false, [&](hid_t f) { write_group(f, path, group, a); });
}

void write_named_arrays(const std::string& path, const std::map<std::string, NamedArrays>& groups,
                        bool fresh_file) {
  atomic_update(path, fresh_file, [&](hid_t f) {
    for (const auto& [group, a] : groups) write_group(f, path, group, a);
  });
}

bool has_group(const std::string& path, const std::string& group) {
  silence_hdf5();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || H5Fis_hdf5(path.c_str()) <= 0) return false;
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.valid()) return false;
  return H5Lexists(f.get(), group.c_str(), H5P_DEFAULT) > 0;
}

NamedArrays read_named_arrays(const std::string& path, const std::string& group) {
  Reader r(path);
  if (H5Lexists(r.file(), group.c_str(), H5P_DEFAULT) <= 0)
    throw InputError(path, 0, group, "", "missing group");
  Handle g(H5Gopen2(r.file(), group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) throw InputError(path, 0, group, "", "not a readable group");
  NamedArrays a;
  for (const auto& name : r.child_names(g.get()))
    a.columns[name] = r.dataset<double>(g.get(), name, group + "/" + name);
  const int na = H5Aget_num_attrs(g.get());
  for (int k = 0; k < na; ++k) {
    Handle at(H5Aopen_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, static_cast<hsize_t>(k),
                             H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
    char buf[256] = {0};
    H5Aget_name(at.get(), sizeof buf, buf);
    at.reset();
    if (auto d = r.attr_double(g.get(), buf)) a.attributes[buf] = *d;
    else if (auto s = r.attr_string(g.get(), buf)) a.text_attributes[buf] = *s;
  }
  return a;
}

}  // namespace jamkit::core
