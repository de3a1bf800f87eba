// Shared by the fuzz targets: a per-process scratch file for loaders that take a path.
#pragma once

#include <unistd.h>

#include <fstream>
#include <string>

namespace armd::fuzz {

inline std::string scratchFile(const std::string& name, const std::string& content) {
  static const std::string dir = [] {
    const char* shm = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(shm) + "/armd_fuzz_" + std::to_string(::getpid()) + "_";
  }();
  const std::string path = dir + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
  return path;
}

}  // namespace armd::fuzz
