// Running armd in the background and checking its outputs (tests of the issue-11 output
// policy; the same as test_cli.cpp's helpers, shared from here).
#pragma once

#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <sstream>
#include <string>

#include "test_util.hpp"

namespace armd::test {

#ifdef ARMD_BINARY
// Starts armd (args from the source directory) through sh, so that `prefix` can set limits
// (e.g. "ulimit -f 2048;"); returns its pid.
inline pid_t startArmd(const std::string& args, const std::string& out, const std::string& prefix = "") {
  const std::string cmd = prefix + " cd '" + std::string(ARMD_SOURCE_DIR) + "' && exec '" + ARMD_BINARY + "' " + args +
                          " > " + out + " 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}
#endif

inline int exitCodeOf(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Data rows of a CSV whose every line is complete (ends in '\n', `columns` fields); -1 if not.
inline int wholeRows(const std::string& path, int columns) {
  const std::string csv = readFile(path);
  if (csv.empty() || csv.back() != '\n') return -1;
  std::istringstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line); ++lines) {
    if (std::count(line.begin(), line.end(), ',') != columns - 1) return -1;
  }
  return lines - 1;
}

}  // namespace armd::test
