// Small helpers shared by the runtime tests: temporary directories, files, running armd.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "armd/runtime/config_extends.hpp"
#include "armd/runtime/yaml_reader.hpp"

namespace armd::test {

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

inline bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// A fresh directory under /tmp, removed at destruction.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/armd_test_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    if (!d) throw std::runtime_error("mkdtemp failed");
    path_ = d;
  }
  ~TempDir() { std::system(("rm -rf '" + path_ + "'").c_str()); }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline std::string sourcePath(const std::string& relative) { return std::string(ARMD_SOURCE_DIR) + "/" + relative; }

// A shipped configuration as one self-contained text, for a test that copies or edits it
// elsewhere: the file itself, or, when it extends others, the files composed as armd
// composes them (extends first) and written out as one YAML document (comments dropped).
inline std::string shippedConfigText(const std::string& shipped) {
  const std::string path = sourcePath(shipped);
  const std::vector<ComposedFile> files = expandExtends({path});
  if (files.size() == 1) return readFile(path);
  ConfigSource source;
  for (const ComposedFile& f : files) source.files.push_back(f.path);
  YAML::Node root = files.front().root;
  for (std::size_t i = 1; i < files.size(); ++i) mergeOverlay(root, files[i].root, static_cast<int>(i), source);
  YAML::Emitter e;
  e << root;
  return std::string(e.c_str()) + "\n";
}

// A copy of a shipped config (shippedConfigText) with one text replacement (must match
// exactly once).
inline std::string editedConfig(const std::string& shipped, const std::string& from, const std::string& to) {
  std::string text = shippedConfigText(shipped);
  const auto pos = text.find(from);
  if (pos == std::string::npos || text.find(from, pos + 1) != std::string::npos) {
    throw std::runtime_error("edit target not unique in " + shipped + ": " + from);
  }
  return text.replace(pos, from.size(), to);
}

struct ProcessResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

#ifdef ARMD_BINARY
// Runs the armd binary with `args` (already shell-quoted) from the source directory.
inline ProcessResult runArmdBinary(const std::string& args) {
  char out_tmpl[] = "/tmp/armd_out_XXXXXX";
  const int fd = ::mkstemp(out_tmpl);
  ::close(fd);
  const std::string cmd = "cd '" + std::string(ARMD_SOURCE_DIR) + "' && '" + ARMD_BINARY + "' " + args + " > " +
                          out_tmpl + " 2>&1";
  const int status = std::system(cmd.c_str());
  ProcessResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = readFile(out_tmpl);
  ::unlink(out_tmpl);
  return r;
}
#endif

}  // namespace armd::test
