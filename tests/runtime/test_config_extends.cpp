// Issue 27, item 4: a configuration names the files it builds on (`extends`), and no
// shipped configuration restates what another already says.
#include <dirent.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "../support/config_errors.hpp"
#include "../support/test_util.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/config_extends.hpp"

namespace armd {
namespace {

using test::sourcePath;
using test::TempDir;

constexpr const char* kBase =
    "armd_config: 1\n"
    "run:\n"
    "  name: base\n"
    "  rate_hz: 2000\n"
    "controller:\n"
    "  train: {kp: [100, 200], kd: [10, 20]}\n"
    "  gamma: [1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
    "trajectory:\n"
    "  phases:\n"
    "    - {type: hold, duration_s: 1}\n"
    "hal:\n"
    "  backend: sim\n";

std::string loadError(const std::vector<std::string>& files, const std::vector<std::string>& sets = {}) {
  return test::composedLoadError(files, sets);
}

struct Printed {
  int exit_code = -1;
  std::string out, err;
};

// `armd ARGS` from the source directory, stdout and stderr apart.
Printed runArmd(const std::string& args, const TempDir& dir) {
  const std::string cmd = "cd '" + std::string(ARMD_SOURCE_DIR) + "' && '" + ARMD_BINARY + "' " + args + " > " +
                          dir / "stdout" + " 2> " + dir / "stderr";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::readFile(dir / "stdout"), test::readFile(dir / "stderr")};
}

// ------------------------------------------------------------------ the rule

TEST(ConfigExtends, BasesComposeFirstRelativeToTheFileAndTheFileOverridesThem) {
  TempDir dir;
  ASSERT_EQ(::mkdir((dir / "tasks").c_str(), 0755), 0);
  test::writeFile(dir / "base.yaml", kBase);
  test::writeFile(dir / "gains.yaml", "armd_config: 1\ncontroller:\n  train: {kd: [30, 40]}\n");
  test::writeFile(dir / "tasks/task.yaml",
                  "armd_config: 1\nextends: [../base.yaml, ../gains.yaml]\nrun:\n  name: task\n");
  test::writeFile(dir / "over.yaml", "armd_config: 1\nrun:\n  rate_hz: 1000\n");
  LoadedConfig loaded;
  loadConfig({dir / "tasks/task.yaml", dir / "over.yaml"}, {}, &loaded);
  const Config& c = loaded.config;
  EXPECT_EQ(c.run.name, "task");                     // the file over its bases
  EXPECT_EQ(c.controller.train.kp, Vec2(100, 200));  // from the first base ...
  EXPECT_EQ(c.controller.train.kd, Vec2(30, 40));    // ... merged with the second, listed after it
  EXPECT_EQ(c.run.rate_hz, 1000.0);                  // a later --config over all of them
  EXPECT_EQ(c.source_files, (std::vector<std::string>{dir / "base.yaml", dir / "gains.yaml", dir / "tasks/task.yaml",
                                                      dir / "over.yaml"}));
  EXPECT_EQ(c.source_file, dir / "tasks/task.yaml + " + dir / "over.yaml");  // as given
  EXPECT_FALSE(loaded.source.effective["extends"]);                          // a file's own key, not a setting
  // A single name is a list of one.
  test::writeFile(dir / "tasks/one.yaml", "armd_config: 1\nextends: ../base.yaml\n");
  loadConfig({dir / "tasks/one.yaml"}, {}, &loaded);
  EXPECT_EQ(loaded.config.run.name, "base");
}

TEST(ConfigExtends, AFileReachedTwiceIsComposedOnceAtItsFirstPlace) {
  TempDir dir;
  test::writeFile(dir / "base.yaml", kBase);
  test::writeFile(dir / "a.yaml", "armd_config: 1\nextends: base.yaml\nrun:\n  rate_hz: 1000\n");
  test::writeFile(dir / "b.yaml", "armd_config: 1\nextends: base.yaml\nrun:\n  name: b\n");
  LoadedConfig loaded;
  loadConfig({dir / "a.yaml", dir / "b.yaml"}, {}, &loaded);
  // base is not composed again before b: a's rate stands.
  EXPECT_EQ(loaded.config.run.rate_hz, 1000.0);
  EXPECT_EQ(loaded.config.run.name, "b");
  EXPECT_EQ(loaded.config.source_files, (std::vector<std::string>{dir / "base.yaml", dir / "a.yaml", dir / "b.yaml"}));
}

TEST(ConfigExtends, CyclesDepthAndBadNamesAreRefusedNamingTheFiles) {
  TempDir dir;
  test::writeFile(dir / "a.yaml", "armd_config: 1\nextends: b.yaml\n");
  test::writeFile(dir / "b.yaml", "armd_config: 1\n\nextends: [a.yaml]\n");
  std::string err = loadError({dir / "a.yaml"});
  EXPECT_NE(err.find(dir / "b.yaml:3: extends: a cycle of extends: " + dir / "a.yaml -> " + dir / "b.yaml -> " +
                     dir / "a.yaml"),
            std::string::npos)
      << err;
  test::writeFile(dir / "self.yaml", "armd_config: 1\nextends: self.yaml\n");
  err = loadError({dir / "self.yaml"});
  EXPECT_NE(err.find("a cycle of extends: " + dir / "self.yaml -> " + dir / "self.yaml"), std::string::npos) << err;
  // A chain deeper than kMaxExtendsDepth.
  for (int i = 0; i <= kMaxExtendsDepth; ++i) {
    test::writeFile(dir / ("d" + std::to_string(i) + ".yaml"),
                    "armd_config: 1\nextends: d" + std::to_string(i + 1) + ".yaml\n");
  }
  err = loadError({dir / "d0.yaml"});
  EXPECT_NE(err.find("extends nested deeper than " + std::to_string(kMaxExtendsDepth) + " files"), std::string::npos)
      << err;
  // A missing base: the file and line that named it, then the path.
  test::writeFile(dir / "missing.yaml", "armd_config: 1\nextends: [nope.yaml]\n");
  err = loadError({dir / "missing.yaml"});
  EXPECT_NE(err.find(dir / "missing.yaml:2: extends: " + dir / "nope.yaml: cannot open file"), std::string::npos)
      << err;
  // A directory, a device: refused by the same input-file checks as --config.
  ASSERT_EQ(::mkdir((dir / "sub").c_str(), 0755), 0);
  test::writeFile(dir / "dir.yaml", "armd_config: 1\nextends: sub\n");
  err = loadError({dir / "dir.yaml"});
  EXPECT_NE(err.find("is a directory, expected a regular file"), std::string::npos) << err;
  test::writeFile(dir / "device.yaml", "armd_config: 1\nextends: /dev/zero\n");
  err = loadError({dir / "device.yaml"});
  EXPECT_NE(err.find("/dev/zero: is a character device"), std::string::npos) << err;
  // Not a name or a list of names.
  for (const char* bad : {"extends: {file: a.yaml}", "extends: []", "extends: [[a.yaml]]", "extends: \"\""}) {
    test::writeFile(dir / "bad.yaml", std::string("armd_config: 1\n") + bad + "\n");
    err = loadError({dir / "bad.yaml"});
    EXPECT_NE(err.find(dir / "bad.yaml:2: extends: "), std::string::npos) << bad << ": " << err;
  }
  // Only a file says what it extends: not --set, not inside a section.
  test::writeFile(dir / "base.yaml", kBase);
  err = loadError({dir / "base.yaml"}, {"extends=a.yaml"});
  EXPECT_NE(err.find("--set extends: unknown key"), std::string::npos) << err;
  test::writeFile(dir / "nested.yaml", "armd_config: 1\nextends: base.yaml\ncontroller:\n  extends: base.yaml\n");
  err = loadError({dir / "nested.yaml"});
  EXPECT_NE(err.find(dir / "nested.yaml:4: controller.extends: unknown key"), std::string::npos) << err;
}

TEST(ConfigExtends, TheStrictRulesOfComposingHoldBetweenAFileAndItsBase) {
  TempDir dir;
  test::writeFile(dir / "base.yaml", kBase);
  test::writeFile(dir / "clash.yaml", "armd_config: 1\nextends: base.yaml\ncontroller:\n  train: 5\n");
  std::string err = loadError({dir / "clash.yaml"});
  EXPECT_NE(err.find(dir / "clash.yaml:4: controller.train: a single value here, but a map of keys in " +
                     dir / "base.yaml:6"),
            std::string::npos)
      << err;
  test::writeFile(dir / "empty.yaml", "armd_config: 1\nextends: base.yaml\ncontroller:\n");
  err = loadError({dir / "empty.yaml"});
  EXPECT_NE(err.find(dir / "empty.yaml:3: controller: empty here, but a map of keys in " + dir / "base.yaml:6"),
            std::string::npos)
      << err;
  // An unknown key in a base names the base, with its line.
  test::writeFile(dir / "typo_base.yaml", std::string(kBase) + "safety:\n  max_trackin_error_rad: 1\n");
  test::writeFile(dir / "task.yaml", "armd_config: 1\nextends: typo_base.yaml\nrun:\n  name: task\n");
  err = loadError({dir / "task.yaml"});
  EXPECT_NE(err.find(dir / "typo_base.yaml:14: safety.max_trackin_error_rad: unknown key"), std::string::npos) << err;
}

TEST(ConfigExtends, ConfigPrintIsTheRunsEffectiveConfigurationAndItsErrors) {
  TempDir dir;
  const std::string sets = " --set run.name=printed --set run.max_duration_s=1";
  const Printed printed = runArmd("config --print config/sim_train.yaml" + sets, dir);
  ASSERT_EQ(printed.exit_code, 0) << printed.err;
  const auto run = test::runArmdBinary("--config config/sim_train.yaml" + sets + " --log-dir " + dir / "run");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // Every file composed, in order, in both; the values the same but for the directory.
  for (const std::string& text : {printed.out, test::readFile(dir / "run/effective_config.yaml")}) {
    EXPECT_NE(text.find("#   1. config/base.yaml\n#   2. config/sim/base.yaml\n#   3. config/sim_train.yaml\n"),
              std::string::npos)
        << text.substr(0, 600);
  }
  YAML::Node a = YAML::Load(printed.out), b = YAML::LoadFile(dir / "run/effective_config.yaml");
  EXPECT_EQ(a["run"]["log_dir"].as<std::string>(), "logs/sim_train");
  a["run"]["log_dir"] = dir / "run";
  YAML::Emitter ea, eb;
  ea << a;
  eb << b;
  EXPECT_EQ(std::string(ea.c_str()), std::string(eb.c_str()));
  // A bad configuration: exit 2, the run's message on stderr, nothing on stdout.
  const Printed bad = runArmd("config --print config/sim_train.yaml --set run.rate_hx=5", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("[error] --set run.rate_hx: unknown key"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.out, "");
  const auto as_run = test::runArmdBinary("--config config/sim_train.yaml --set run.rate_hx=5 --check");
  EXPECT_NE(as_run.output.find("[error] --set run.rate_hx: unknown key"), std::string::npos) << as_run.output;
  EXPECT_EQ(runArmd("config config/sim_train.yaml", dir).exit_code, 2);  // --print is the action
}

// ------------------------------------------------------------------ the shipped configs

// Every shipped armd configuration (config/**.yaml but the sweep specs), relative paths.
std::vector<std::string> shippedConfigs() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(sourcePath("config"))) {
    const std::string rel = "config/" + std::filesystem::relative(e.path(), sourcePath("config")).string();
    if (e.is_regular_file() && e.path().extension() == ".yaml" && rel.rfind("config/sweeps/", 0) != 0) {
      out.push_back(rel);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The files `relative` names under extends, as paths relative to the source directory.
std::vector<std::string> directBases(const std::string& relative) {
  std::vector<std::string> out;
  const YAML::Node root = loadYamlFile(sourcePath(relative));
  const YAML::Node names = root["extends"];
  if (!names) return out;
  const std::filesystem::path dir = std::filesystem::path(relative).parent_path();
  const auto add = [&](const YAML::Node& n) { out.push_back((dir / n.Scalar()).lexically_normal().string()); };
  if (names.IsSequence()) {
    for (const auto& n : names) add(n);
  } else {
    add(names);
  }
  return out;
}

// A value as comparable text: numbers by value (1.0 == 1), maps by key.
std::string canonical(const YAML::Node& n) {
  if (n.IsMap()) {
    std::map<std::string, std::string> keys;
    for (const auto& kv : n) keys[kv.first.Scalar()] = canonical(kv.second);
    std::string out = "{";
    for (const auto& [k, v] : keys) out += k + ": " + v + ", ";
    return out + "}";
  }
  if (n.IsSequence()) {
    std::string out = "[";
    for (const auto& v : n) out += canonical(v) + ", ";
    return out + "]";
  }
  if (n.IsScalar() && isDecimalNumber(n.Scalar())) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", std::strtod(n.Scalar().c_str(), nullptr));
    return text;
  }
  return n.IsScalar() ? "'" + n.Scalar() + "'" : "~";
}

// Dotted key -> value of every leaf (a value or a list; lists replace whole).
void leaves(const YAML::Node& n, const std::string& prefix, std::map<std::string, std::string>* out) {
  if (!n.IsMap()) {
    (*out)[prefix] = canonical(n);
    return;
  }
  for (const auto& kv : n)
    leaves(kv.second, prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar(), out);
}

// What a file's bases compose to (its extends, recursively), as leaves.
std::map<std::string, std::string> composedBases(const std::string& relative) {
  std::map<std::string, std::string> out;
  std::vector<std::string> bases;
  for (const std::string& b : directBases(relative)) bases.push_back(sourcePath(b));
  if (bases.empty()) return out;
  LoadedConfig loaded;
  composeConfigTree(bases, {}, &loaded);
  leaves(loaded.root, "", &out);
  return out;
}

TEST(ShippedConfigs, NoFileSetsAValueItsBasesAlreadyGive) {
  for (const std::string& f : shippedConfigs()) {
    const std::map<std::string, std::string> base = composedBases(f);
    if (base.empty()) continue;
    YAML::Node own = loadYamlFile(sourcePath(f));
    own.remove("extends");
    std::map<std::string, std::string> mine;
    leaves(own, "", &mine);
    for (const auto& [key, value] : mine) {
      if (key == "armd_config") continue;  // each file says which schema it is written in
      const auto it = base.find(key);
      EXPECT_FALSE(it != base.end() && it->second == value) << f << ": " << key << " restates its base's " << value;
    }
  }
}

TEST(ShippedConfigs, ABlockEveryFileOfABaseSharesLivesInTheBase) {
  std::map<std::string, std::vector<std::string>> children;  // base -> the files extending it
  for (const std::string& f : shippedConfigs()) {
    for (const std::string& b : directBases(f)) children[b].push_back(f);
  }
  ASSERT_GE(children.size(), 4u);  // config/base.yaml, rig/base.yaml, rig/estimation.yaml, sim/base.yaml, ...
  for (const auto& [base, files] : children) {
    if (files.size() < 2) continue;
    std::map<std::string, std::set<std::string>> values;  // top-level key -> its values over the files
    std::map<std::string, std::size_t> holders;
    for (const std::string& f : files) {
      for (const auto& kv : loadYamlFile(sourcePath(f))) {
        values[kv.first.Scalar()].insert(canonical(kv.second));
        holders[kv.first.Scalar()]++;
      }
    }
    for (const auto& [key, distinct] : values) {
      if (key == "armd_config" || key == "extends") continue;
      EXPECT_FALSE(holders[key] == files.size() && distinct.size() == 1)
          << "every file extending " << base << " sets the same " << key << ": it belongs in " << base;
    }
  }
}

TEST(ShippedConfigs, NoTwoRigTasksShareABlock) {
  const std::vector<std::string> tasks = {"config/train.yaml", "config/estimate.yaml", "config/estimate_dynamic.yaml",
                                          "config/compliance.yaml"};
  std::map<std::string, std::string> seen;  // key + value -> the first task that set it
  for (const std::string& f : tasks) {
    for (const auto& kv : loadYamlFile(sourcePath(f))) {
      const std::string key = kv.first.Scalar();
      if (key == "armd_config" || key == "extends") continue;
      const auto [it, fresh] = seen.emplace(key + " = " + canonical(kv.second), f);
      EXPECT_TRUE(fresh) << f << " and " << it->second << " share " << key << ": one base should hold it";
    }
  }
}

TEST(ShippedConfigs, EveryRunIsComposedOfItsBasesInOrder) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"config/train.yaml", {"config/base.yaml", "config/rig/base.yaml", "config/train.yaml"}},
      {"config/compliance.yaml",
       {"config/base.yaml", "config/rig/base.yaml", "config/rig/estimation.yaml", "config/compliance.yaml"}},
      {"config/sim_train.yaml", {"config/base.yaml", "config/sim/base.yaml", "config/sim_train.yaml"}},
      {"config/sim_wall.yaml",
       {"config/base.yaml", "config/sim/base.yaml", "config/sim/estimation.yaml", "config/sim_wall.yaml"}},
      // Two bases that extend one: sim/base.yaml composed once, at its first place.
      {"config/mujoco_wall.yaml",
       {"config/base.yaml", "config/sim/base.yaml", "config/sim/mujoco.yaml", "config/sim/estimation.yaml",
        "config/mujoco_wall.yaml"}}};
  for (const auto& [task, files] : expected) {
    std::vector<std::string> composed;
    for (const ComposedFile& f : expandExtends({sourcePath(task)})) composed.push_back(f.path);
    std::vector<std::string> want;
    for (const std::string& f : files) want.push_back(sourcePath(f));
    EXPECT_EQ(composed, want) << task;
  }
}

}  // namespace
}  // namespace armd
