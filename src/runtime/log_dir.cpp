#include "armd/runtime/log_dir.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace armd {

namespace {

constexpr const char* kLockName = ".armd.lock";
constexpr const char* kReservePrefix = ".armd-reserve-";

std::string errnoText(int err) { return std::strerror(err); }

// mkdir -p; returns "" or the problem.
std::string makeDirectories(const std::string& dir) {
  std::string partial;
  if (dir[0] == '/') partial = "/";
  std::size_t pos = 0;
  while (pos <= dir.size()) {
    const std::size_t slash = dir.find('/', pos);
    const std::string part = dir.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos);
    pos = slash == std::string::npos ? dir.size() + 1 : slash + 1;
    if (part.empty()) continue;
    partial += part + "/";
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
      return partial + ": cannot create the log directory: " + errnoText(errno);
    }
  }
  return "";
}

bool isRunOutput(const std::string& name) {
  if (name.rfind(kReservePrefix, 0) == 0) return true;
  for (const char* out : kOutputNames) {
    const std::string o = out;
    if (name == o || name.rfind(o + ".tmp.", 0) == 0) return true;
  }
  return false;
}

bool writeAll(int fd, const std::string& content, off_t offset) {
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::pwrite(fd, content.data() + done, content.size() - done, offset + static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::uint64_t LogDirectory::reserveBytes(ReserveSlot slot) {
  // Learned parameters: 9 + 2 x 201 numbers of 25 characters is ~10 kB; a summary ~10 kB.
  return slot == ReserveSlot::kLearnedParams ? 256u << 10 : 256u << 10;
}

LogDirectory::~LogDirectory() {
  for (Reserve& r : reserves_) {
    if (r.fd >= 0) {
      ::close(r.fd);
      ::unlinkat(dir_fd_, r.temp_name.c_str(), 0);
    }
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock; the lock file stays (no unlink race)
  if (dir_fd_ >= 0) ::close(dir_fd_);
}

bool LogDirectory::open(const std::string& path, bool replace, std::uint64_t expected_log_bytes, std::string* error) {
  if (path.empty()) {
    *error = "log directory: empty path";
    return false;
  }
  path_ = path;
  const std::string made = makeDirectories(path);
  if (!made.empty()) {
    *error = made;
    return false;
  }
  dir_fd_ = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd_ < 0) {
    *error = path + ": cannot open the log directory: " + errnoText(errno);
    return false;
  }
  lock_fd_ = ::openat(dir_fd_, kLockName, O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    *error = path + ": cannot write into the log directory (" + kLockName + "): " + errnoText(errno);
    return false;
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {0};
    const ssize_t n = ::pread(lock_fd_, pid, sizeof pid - 1, 0);
    *error = path + ": another armd run" + (n > 0 ? " (pid " + std::string(pid, static_cast<std::size_t>(n)) + ")" : "") +
             " is writing into this log directory";
    return false;
  }
  const std::string me = std::to_string(::getpid());
  if (::ftruncate(lock_fd_, 0) != 0 || !writeAll(lock_fd_, me, 0)) {
    *error = path + ": cannot write into the log directory: " + errnoText(errno);
    return false;
  }

  // An earlier run's outputs: refused, or removed before anything new is written.
  std::vector<std::string> earlier;
  const int scan_fd = ::dup(dir_fd_);
  DIR* d = scan_fd >= 0 ? ::fdopendir(scan_fd) : nullptr;
  if (!d) {
    if (scan_fd >= 0) ::close(scan_fd);
    *error = path + ": cannot list the log directory: " + errnoText(errno);
    return false;
  }
  for (const dirent* e; (e = ::readdir(d)) != nullptr;) {
    if (isRunOutput(e->d_name)) earlier.push_back(e->d_name);
  }
  ::closedir(d);
  if (!earlier.empty() && !replace) {
    std::string list;
    for (std::size_t i = 0; i < earlier.size() && i < 4; ++i) list += (i ? ", " : "") + earlier[i];
    if (earlier.size() > 4) list += ", ...";
    *error = path + ": holds the outputs of an earlier run (" + list +
             "); pass --replace (or run.replace_outputs: true) to remove them first, or choose another --log-dir";
    return false;
  }
  for (const std::string& name : earlier) {
    if (::unlinkat(dir_fd_, name.c_str(), 0) != 0 && errno != ENOENT) {
      *error = path + "/" + name + ": cannot remove the earlier run's file: " + errnoText(errno);
      return false;
    }
  }
  if (!earlier.empty()) ::fsync(dir_fd_);

  const std::uint64_t reserve = reserveBytes(ReserveSlot::kLearnedParams) + reserveBytes(ReserveSlot::kSummary);
  const std::uint64_t free_bytes = freeBytes();
  if (free_bytes < expected_log_bytes + reserve) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  ": %.1f MiB free, the run needs about %.1f MiB (logs %.1f MiB, %.1f MiB reserved for the learned "
                  "parameters and summary); free space, lower run.control_log_rate_hz or choose another --log-dir",
                  free_bytes / 1048576.0, (expected_log_bytes + reserve) / 1048576.0, expected_log_bytes / 1048576.0,
                  reserve / 1048576.0);
    *error = path + msg;
    return false;
  }
  const char* slot_names[2] = {"learned_params", "summary"};
  for (int s = 0; s < 2; ++s) {
    Reserve& r = reserves_[s];
    r.temp_name = std::string(kReservePrefix) + slot_names[s] + "." + me;
    r.fd = ::openat(dir_fd_, r.temp_name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (r.fd < 0) {
      *error = path + "/" + r.temp_name + ": cannot create: " + errnoText(errno);
      return false;
    }
    const int rc = ::posix_fallocate(r.fd, 0, static_cast<off_t>(reserveBytes(static_cast<ReserveSlot>(s))));
    if (rc != 0) {
      *error = path + ": cannot reserve space for the " + slot_names[s] + ": " + errnoText(rc);
      return false;
    }
  }
  return true;
}

std::uint64_t LogDirectory::freeBytes() const {
  struct statvfs vfs;
  if (dir_fd_ < 0 || ::fstatvfs(dir_fd_, &vfs) != 0) return 0;
  return static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
}

int LogDirectory::createFile(const std::string& name, std::string* error) const {
  const int fd = ::openat(dir_fd_, name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) *error = path_ + "/" + name + ": cannot create: " + errnoText(errno);
  return fd;
}

bool LogDirectory::writeAtomic(const std::string& name, const std::string& content, std::string* error) const {
  static int counter = 0;
  const std::string temp = name + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(++counter);
  const int fd = createFile(temp, error);
  if (fd < 0) return false;
  if (!writeAll(fd, content, 0) || ::fsync(fd) != 0) {
    *error = path_ + "/" + name + ": write failed: " + errnoText(errno);
    ::close(fd);
    ::unlinkat(dir_fd_, temp.c_str(), 0);
    return false;
  }
  if (::close(fd) != 0 || ::renameat(dir_fd_, temp.c_str(), dir_fd_, name.c_str()) != 0) {
    *error = path_ + "/" + name + ": cannot move into place: " + errnoText(errno);
    ::unlinkat(dir_fd_, temp.c_str(), 0);
    return false;
  }
  ::fsync(dir_fd_);
  return true;
}

bool LogDirectory::writeReserved(ReserveSlot slot, const std::string& name, const std::string& content,
                                 std::string* error) {
  Reserve& r = reserves_[static_cast<int>(slot)];
  if (r.fd < 0) return writeAtomic(name, content, error);
  const int fd = r.fd;
  r.fd = -1;
  const bool written = writeAll(fd, content, 0) && ::ftruncate(fd, static_cast<off_t>(content.size())) == 0 &&
                       ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!written || ::renameat(dir_fd_, r.temp_name.c_str(), dir_fd_, name.c_str()) != 0) {
    *error = path_ + "/" + name + ": write failed even into the reserved space: " + errnoText(written ? errno : err);
    ::unlinkat(dir_fd_, r.temp_name.c_str(), 0);
    return false;
  }
  ::fsync(dir_fd_);
  return true;
}

}  // namespace armd
