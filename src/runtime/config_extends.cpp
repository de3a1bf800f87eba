#include "armd/runtime/config_extends.hpp"

#include <filesystem>
#include <set>

#include "armd/runtime/yaml_reader.hpp"

namespace armd {

namespace {

namespace fs = std::filesystem;

std::string lineOf(const std::string& file, const YAML::Node& n) {
  return file + ":" + std::to_string(n.Mark().line >= 0 ? n.Mark().line + 1 : 1);
}

// The same file however it is named ("config/rig/../train.yaml", a symbolic link).
std::string identityOf(const std::string& path) {
  std::error_code error;
  const fs::path canonical = fs::canonical(path, error);
  return error ? fs::path(path).lexically_normal().string() : canonical.string();
}

// `base` named in `file`: relative to the directory of `file`.
std::string resolveBase(const std::string& file, const std::string& base) {
  const fs::path named(base);
  if (named.is_absolute()) return named.lexically_normal().string();
  return (fs::path(file).parent_path() / named).lexically_normal().string();
}

// The names under `extends` (a name or a list of names), the key removed from root.
std::vector<std::string> takeExtends(YAML::Node root, const std::string& file) {
  std::vector<std::string> names;
  const YAML::Node node = static_cast<const YAML::Node&>(root)["extends"];  // const: no key is added
  if (!node) return names;
  const std::string where = lineOf(file, node) + ": extends";
  const auto take = [&](const YAML::Node& n) {
    if (!n.IsScalar() || n.Scalar().empty()) {
      throw ConfigError(where + ": expected a file name or a list of file names (relative to this file)");
    }
    const std::string unsafe = unsafeTextReason(n.Scalar());
    if (!unsafe.empty()) {
      throw ConfigError(where + ": " + unsafe + " in '" + printableText(n.Scalar()) +
                        "'; only printable text is accepted");
    }
    names.push_back(n.Scalar());
  };
  if (node.IsSequence() && node.size() > 0) {
    for (std::size_t i = 0; i < node.size(); ++i) take(node[i]);
  } else if (!node.IsSequence()) {
    take(node);
  } else {
    throw ConfigError(where + ": an empty list (leave the key out instead)");
  }
  root.remove("extends");
  return names;
}

struct ExtendsWalk {
  std::vector<ComposedFile> out;
  std::set<std::string> composed;      // identities of the files in out
  std::vector<std::string> chain;      // the files being expanded, outermost first
  std::vector<std::string> chain_ids;  // their identities
};

std::string chainText(const std::vector<std::string>& chain, const std::string& last) {
  std::string text;
  for (const std::string& f : chain) text += f + " -> ";
  return text + last;
}

// Adds `path`'s bases (recursively) and then `path` to walk.out. `via` names the
// `extends` that brought it ("" for a --config).
void expand(const std::string& path, const std::string& via, ExtendsWalk* walk) {
  const std::string id = identityOf(path);
  for (const std::string& open : walk->chain_ids) {
    if (open == id) throw ConfigError(via + ": a cycle of extends: " + chainText(walk->chain, path));
  }
  if (walk->composed.count(id)) return;  // composed once, at its first place
  if (static_cast<int>(walk->chain.size()) >= kMaxExtendsDepth) {
    throw ConfigError(via + ": extends nested deeper than " + std::to_string(kMaxExtendsDepth) +
                      " files: " + chainText(walk->chain, path));
  }
  if (static_cast<int>(walk->out.size() + walk->chain.size()) >= kMaxComposedFiles) {
    throw ConfigError(via + ": more than " + std::to_string(kMaxComposedFiles) + " files in one configuration");
  }
  YAML::Node root;
  try {
    root = loadYamlFile(path);
  } catch (const ConfigError& e) {
    if (via.empty()) throw;
    throw ConfigError(via + ": " + e.what());
  }
  const YAML::Node extends_node = static_cast<const YAML::Node&>(root)["extends"];
  const std::vector<std::string> bases = takeExtends(root, path);
  walk->chain.push_back(path);
  walk->chain_ids.push_back(id);
  for (const std::string& base : bases) expand(resolveBase(path, base), lineOf(path, extends_node) + ": extends", walk);
  walk->chain.pop_back();
  walk->chain_ids.pop_back();
  walk->composed.insert(id);
  walk->out.push_back(ComposedFile{path, root});
}

}  // namespace

std::vector<ComposedFile> expandExtends(const std::vector<std::string>& paths) {
  ExtendsWalk walk;
  for (const std::string& path : paths) expand(path, "", &walk);
  return walk.out;
}

}  // namespace armd
