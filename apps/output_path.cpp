#include "output_path.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "jamkit/core/error.hpp"

namespace jamkit::apps {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) {
  if (e == EFBIG) return std::string(std::strerror(e)) + " (the file size limit, ulimit -f)";
  return std::strerror(e);
}

// The path's own kind (not following a symlink) refused as an output, or "" when it is absent
// or a regular file.
std::string refused_kind(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return "";
  if (S_ISDIR(st.st_mode)) return "is a directory";
  if (S_ISLNK(st.st_mode)) return "is a symbolic link (its target is not replaced: name the target itself)";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "is a device";
  return "is not a regular file (a FIFO or socket)";
}

void check_directory(const std::string& path, const char* flag) {
  const fs::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0)
    throw core::InputError(path, 0, flag, path, fmt::format("directory {} does not exist", dir));
  if (!S_ISDIR(st.st_mode)) throw core::InputError(path, 0, flag, path, fmt::format("{} is not a directory", dir));
  struct statvfs vfs {};
  if (::statvfs(dir.c_str(), &vfs) == 0 && (vfs.f_flag & ST_RDONLY) != 0)
    throw core::InputError(path, 0, flag, path, fmt::format("directory {} is on a read-only file system", dir));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw core::InputError(path, 0, flag, path, fmt::format("directory {} is not writable", dir));
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  struct stat sa {}, sb {};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

void check_output(const std::string& path, const char* flag, const std::vector<NamedInput>& inputs,
                  Existing existing, bool force) {
  if (path.empty()) return;
  for (const auto& in : inputs)
    if (same_file(path, in.path))
      throw core::InputError(path, 0, flag, path,
                             fmt::format("is the input {} ({}): an output never replaces an input", in.path, in.role));
  if (const std::string kind = refused_kind(path); !kind.empty())
    throw core::InputError(path, 0, flag, path, kind + ": only regular files are replaced");
  check_directory(path, flag);
  std::error_code ec;
  if (existing == Existing::needs_force && !force && fs::exists(fs::symlink_status(path, ec)))
    throw core::InputError(path, 0, flag, path, "exists: give --force to replace it");
}

void write_output_file(const std::string& path, const std::string& text, const char* flag) {
  if (const std::string kind = refused_kind(path); !kind.empty())
    throw core::InputError(path, 0, flag, path, kind + ": only regular files are replaced");
  check_directory(path, flag);
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  const std::string tmp = fmt::format("{}.partial-{}-{:08x}-{}", path, ::getpid(), salt, counter++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    throw core::InputError(path, 0, flag, errno_text(e), "cannot be written");
  }
  int err = 0;
  for (std::size_t done = 0; done < text.size() && err == 0;) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) err = n < 0 ? errno : EIO;
    else done += static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    throw core::InputError(path, 0, flag, errno_text(err), "cannot be written (the file is unchanged)");
  }
}

}  // namespace jamkit::apps
