// `extends`: a configuration file names the files it builds on (issue 27, item 4;
// docs/config.md section 3). Non-real-time.
//
//   extends: [rig/base.yaml]        # or a single name: extends: rig/base.yaml
//
// Paths are relative to the file that names them. Each file's bases are composed before
// it, depth first in the order listed, so the file itself overrides them key by key, by
// the same rules as a later --config. A file reached twice (two files extending one base)
// is composed once, at its first place; a cycle is refused naming the files.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace armd {

inline constexpr int kMaxExtendsDepth = 8;    // files deep, the one given on the command line first
inline constexpr int kMaxComposedFiles = 64;  // files in one composition, extends included

struct ComposedFile {
  std::string path;  // as named: the command line's, or the extending file's directory joined with the name
  YAML::Node root;   // the file's top-level map, without its `extends` key
};

// The files given (--config, in order) with every file they extend before them: the
// order in which they are merged. Each file is read with loadYamlFile (a regular file of
// bounded size, one plain document). Throws ConfigError naming the file, line and key.
std::vector<ComposedFile> expandExtends(const std::vector<std::string>& paths);

}  // namespace armd
