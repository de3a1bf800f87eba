// A run's log directory (issue 11): owned by one run at a time, never mixed with an
// earlier run's files, never followed through a planted symlink, and with disk space
// reserved for what must survive a full disk (learned parameters, summary).
//
// open():
//  - creates the directory (and its parents, mode 0755);
//  - takes an exclusive flock on <dir>/.armd.lock (released by the kernel when the process
//    dies, so a SIGKILLed run never blocks the next one);
//  - finds the outputs of an earlier run (kOutputNames, temporaries, reserves): refuses the
//    directory unless `replace`, and then removes them before anything new is written, so a
//    stale summary.json never sits beside new files;
//  - checks the free space (statvfs) against the expected log size plus the reserve;
//  - reserves space for the final files by preallocating (posix_fallocate) their temporary
//    files, which writeReserved() fills and renames into place.
// Every file is opened relative to the directory descriptor with O_NOFOLLOW; new files with
// O_EXCL. Non-real-time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace armd {

// The files a run writes into its log directory.
inline constexpr const char* kOutputNames[] = {"control.csv",         "params.csv",
                                               "summary.json",        "effective_config.yaml",
                                               "learned_params.yaml", "learned_params_at_fault.yaml",
                                               "fault_ring.csv"};  // the flight recorder (issue 10)

enum class ReserveSlot { kLearnedParams, kSummary };

class LogDirectory {
 public:
  LogDirectory() = default;
  LogDirectory(const LogDirectory&) = delete;
  LogDirectory& operator=(const LogDirectory&) = delete;
  ~LogDirectory();

  // Returns false with a message naming the directory and the problem.
  bool open(const std::string& path, bool replace, std::uint64_t expected_log_bytes, std::string* error);

  // A new file in the directory for writing (O_CREAT | O_EXCL | O_NOFOLLOW); -1 and error.
  int createFile(const std::string& name, std::string* error) const;

  // Writes `name` atomically (temporary with O_EXCL in the directory, fsync, rename).
  bool writeAtomic(const std::string& name, const std::string& content, std::string* error) const;
  // The same into the space reserved at open() for `slot` (once per slot); falls back to
  // writeAtomic when the slot was used already.
  bool writeReserved(ReserveSlot slot, const std::string& name, const std::string& content, std::string* error);

  const std::string& path() const { return path_; }
  int fd() const { return dir_fd_; }
  std::uint64_t freeBytes() const;  // available to this user, now
  static std::uint64_t reserveBytes(ReserveSlot slot);

 private:
  struct Reserve {
    std::string temp_name;
    int fd = -1;
  };
  std::string path_;
  int dir_fd_ = -1;
  int lock_fd_ = -1;
  Reserve reserves_[2];
};

}  // namespace armd
