// Inputs that are not what they claim (issue 11): non-regular files, oversized files,
// several YAML documents, tags, complex keys, deep nesting, non-decimal numbers, control
// characters, --set errors, force CSV limits; and the O(1) push script against a plain sum.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <random>

#include "../support/test_util.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/input_file.hpp"
#include "armd/runtime/learned_params.hpp"
#include "sim/external_force.hpp"
#include "sim/sim_config.hpp"

namespace armd {
namespace {

using test::editedConfig;
using test::readFile;
using test::sourcePath;
using test::TempDir;

std::string loadError(const std::string& path, std::vector<std::string> sets = {}) {
  try {
    LoadedConfig loaded;
    loadConfig(path, sets, &loaded);
    sim::readSimSettings(simSection(loaded), loaded.config);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string textError(const TempDir& dir, const std::string& text, std::vector<std::string> sets = {}) {
  test::writeFile(dir / "cfg.yaml", text);
  return loadError(dir / "cfg.yaml", sets);
}

const std::string kTrain = "config/sim_train.yaml";

TEST(Inputs, AFifoIsRefusedAtOnceInsteadOfBlocking) {
  TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "cfg.yaml").c_str(), 0600), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string err = loadError(dir / "cfg.yaml");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_NE(err.find(dir / "cfg.yaml: is a FIFO, expected a regular file"), std::string::npos) << err;
}

TEST(Inputs, DirectoriesAndDevicesAreRefusedAsConfigParamsAndForceFiles) {
  TempDir dir;
  EXPECT_NE(loadError(dir.path()).find(dir.path() + ": is a directory"), std::string::npos);
  EXPECT_NE(loadError("/dev/null").find("/dev/null: is a character device"), std::string::npos);
  try {
    loadLearnedParams(dir.path());
    ADD_FAILURE() << "a directory loaded as learned parameters";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(dir.path() + ": is a directory"), std::string::npos) << e.what();
  }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(sim::readForceCsv("/dev/zero"), ConfigError);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
}

TEST(Inputs, OversizedFilesAreRefusedBeforeParsing) {
  TempDir dir;
  std::string big = test::shippedConfigText(kTrain);
  big += "#" + std::string(kMaxConfigBytes, 'x') + "\n";
  const std::string err = textError(dir, big);
  EXPECT_NE(err.find("larger than the limit of 1048576 bytes"), std::string::npos) << err;
}

TEST(Inputs, OneYamlDocumentOnlyAndNoTagsOrComplexKeys) {
  TempDir dir;
  const std::string base = test::shippedConfigText(kTrain);
  std::string err = textError(dir, base + "---\nrun: {rate_hz: 100}\n");
  EXPECT_NE(err.find("a second YAML document"), std::string::npos) << err;
  const std::string tagged = editedConfig(kTrain, "rate_hz: 3000", "rate_hz: !!float 3000");
  err = textError(dir, tagged);
  const auto line = std::count(tagged.begin(), tagged.begin() + tagged.find("!!float"), '\n') + 1;
  EXPECT_NE(err.find(":" + std::to_string(line) + ": YAML tag 'tag:yaml.org,2002:float' is not accepted"),
            std::string::npos)
      << err;
  err = textError(dir, base + "? [a, b]\n: 1\n");
  EXPECT_NE(err.find("a key must be a plain name"), std::string::npos) << err;
  err = textError(dir, base + "deep: " + std::string(300, '[') + std::string(300, ']') + "\n");
  EXPECT_NE(err.find("nested deeper than 32 levels"), std::string::npos) << err;
  std::string block = "deep:\n";
  for (int i = 1; i < 40; ++i) block += std::string(2 * i, ' ') + "k:\n";
  err = textError(dir, base + block);
  EXPECT_NE(err.find("nested deeper than 32 levels"), std::string::npos) << err;
  // Anchors and aliases (issue 17): a later --config or a --set that changes one place of
  // a shared node would change all of them.
  err = textError(dir, editedConfig(kTrain, "train: {kp: [5000, 5000], kd: [300, 300]}",
                                    "train: &gains {kp: [5000, 5000], kd: [300, 300]}"));
  EXPECT_NE(err.find("YAML anchors and aliases are not accepted"), std::string::npos) << err;
}

// yaml-cpp 0.7's LoadAll never returns on a stray token after a document (it reports one
// empty document after another); the fuzz targets found it in a --set value and in a
// learned-parameter file. Each must now be refused, at once.
TEST(Inputs, StrayTokenAfterADocumentIsRefusedNotLoopedOn) {
  TempDir dir;
  std::string err = loadError(sourcePath(kTrain), {"run.name=[1], x"});
  EXPECT_EQ(err.rfind("--set run.name: a second YAML document (or a stray token after the first)", 0), 0u) << err;
  err = loadError(sourcePath(kTrain), {"run.name={a: 1}, x"});
  EXPECT_EQ(err.rfind("--set run.name: a second YAML document", 0), 0u) << err;
  err = textError(dir, std::string("[1], x\n"));
  EXPECT_NE(err.find(":1: a second YAML document"), std::string::npos) << err;
  err = textError(dir, std::string(",\n"));
  EXPECT_FALSE(err.empty());
}

TEST(Inputs, NumbersAreDecimalAndNamesPrintable) {
  TempDir dir;
  std::string err = textError(dir, editedConfig(kTrain, "rate_hz: 3000", "rate_hz: 0xBB8"));
  EXPECT_NE(err.find("run.rate_hz: expected a number, got '0xBB8'"), std::string::npos) << err;
  for (const char* bad : {"\"a\\nb\"", "\"a\\eb\"", "\"a\\0b\""}) {
    err = textError(dir, test::shippedConfigText(kTrain), {std::string("run.name=") + bad});
    EXPECT_NE(err.find("--set run.name: control character"), std::string::npos) << bad << ": " << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << "the message itself must stay one line";
  }
}

TEST(Inputs, SetErrorsBlameTheSetNotTheFile) {
  TempDir dir;
  std::string err = loadError(sourcePath(kTrain), {"run.rate_hz.x.y=1"});
  EXPECT_EQ(err.rfind("--set run.rate_hz.x.y: run.rate_hz is a single value", 0), 0u) << err;
  err = loadError(sourcePath(kTrain), {"run={[a]: 1}"});
  EXPECT_EQ(err.rfind("--set run: a key must be a plain name", 0), 0u) << err;
  err = loadError(sourcePath(kTrain), {"run.rate_hz=!!str 1"});
  EXPECT_EQ(err.rfind("--set run.rate_hz: YAML tag", 0), 0u) << err;
  err = loadError(sourcePath(kTrain), {"run.rate_hz=1\n---\n2"});
  EXPECT_EQ(err.rfind("--set run.rate_hz: a second YAML document", 0), 0u) << err;
}

TEST(Inputs, ForceCsvRejectsHugeForcesLongLinesAndNegativeTimes) {
  TempDir dir;
  auto csvError = [&](const std::string& text) {
    try {
      sim::parseForceCsv(text, "f.csv");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(csvError("t,fx,fy,fz\n0,0,0,0\n1,10000,-10000,0\n"), "");
  EXPECT_NE(csvError("0,0,0,0\n612,1e308,0,0\n").find("f.csv:2: force 1e+308 N is beyond the simulated hand's range of +-10000 N"), std::string::npos);
  EXPECT_NE(csvError("0,0,0,0\n1,0,0,10000.5\n").find("beyond the simulated hand's range"), std::string::npos);
  EXPECT_NE(csvError("-1,0,0,0\n").find("f.csv:1: time -1"), std::string::npos);
  EXPECT_NE(csvError("0,0,0,0\n" + std::string(300, '1') + "\n").find("f.csv:2: line longer than 256"), std::string::npos);
  EXPECT_NE(csvError(std::string("0,0,\0,0\n", 8)).find("f.csv:1:"), std::string::npos);
  EXPECT_NE(csvError("0,0,0,0,\n").find("f.csv:1: expected 4"), std::string::npos);
}

// The interval index must give exactly what summing every push gives, forwards, backwards
// and at the breakpoints.
TEST(Inputs, PushScriptMatchesThePlainSumAndLimitsOverlap) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> start(0.0, 50.0), len(0.01, 2.0), peak(-50.0, 50.0);
  std::vector<sim::Push> pushes;
  for (int i = 0; i < 200; ++i) {
    sim::Push p;
    p.start_s = start(rng);
    p.rise_s = len(rng);
    p.hold_s = len(rng);
    p.peak_n = peak(rng);
    p.direction = Vec3(peak(rng), peak(rng), peak(rng)).normalized();
    pushes.push_back(p);
  }
  auto plain = [&](double t) {
    Vec3 f = Vec3::Zero();
    sim::ExternalForceScript one;
    for (const sim::Push& p : pushes) {
      one.setPushes({p});
      f += one.at(t);
    }
    return f;
  };
  sim::ExternalForceScript script;
  script.setPushes(pushes);
  std::uniform_real_distribution<double> any_t(-1.0, 56.0);
  for (double t = -0.5; t < 56.0; t += 0.0371) ASSERT_LT((script.at(t) - plain(t)).norm(), 1e-9) << t;
  for (int i = 0; i < 500; ++i) {
    const double t = any_t(rng);
    ASSERT_LT((script.at(t) - plain(t)).norm(), 1e-9) << t;
  }
  for (const sim::Push& p : pushes) {
    for (double t : {p.start_s, p.endS(), p.start_s + p.rise_s}) ASSERT_LT((script.at(t) - plain(t)).norm(), 1e-9);
  }
  EXPECT_GT(sim::maxOverlappingPushes(pushes), 3);
  std::vector<sim::Push> stacked(sim::kMaxOverlappingPushes + 1);
  EXPECT_EQ(sim::maxOverlappingPushes(stacked), sim::kMaxOverlappingPushes + 1);
  std::vector<sim::Push> chain(100);
  for (int i = 0; i < 100; ++i) chain[i].start_s = 2.5 * i;  // each lasts 2.6 s
  EXPECT_EQ(sim::maxOverlappingPushes(chain), 2);
  for (int i = 0; i < 100; ++i) chain[i].start_s = 3.0 * i;
  EXPECT_EQ(sim::maxOverlappingPushes(chain), 1);
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

// Everything the run would reject late is refused at load (issue 11, "passes --check,
// fails late"): each case of the issue, one --set each, error naming the key.
TEST(Validation, ValuesTheRunWouldRejectLateAreRefusedAtLoad) {
  TempDir dir;
  struct Case {
    std::string set, key;
  };
  const std::vector<Case> cases = {
      {"compliance.soft_limit_margin_rad=100", "compliance.soft_limit_margin_rad: must be below arm.soft_limit_rad"},
      {"estimator.filter={order: 16, passband_ripple_db: 0.01, stopband_attenuation_db: 200, cutoff_hz: 0.000001}",
       "estimator.filter.stopband_attenuation_db: value 200 out of range"},
      {"estimator.filter.cutoff_hz=0.000001", "estimator.filter (with --set estimator.filter.cutoff_hz): no usable elliptic filter"},
      {"estimator.filter={order: 16, passband_ripple_db: 0.01, stopband_attenuation_db: 100, cutoff_hz: 0.000001}",
       "estimator.filter: no usable elliptic filter"},
      {"estimator.filter.passband_ripple_db=1e-300", "estimator.filter.passband_ripple_db: value"},
      {"params.save=" + dir.path() + "/missing/p.yaml", "params.save: directory '" + dir.path() + "/missing' does not exist"},
      {"params.save=" + dir.path(), "params.save: '" + dir.path() + "' exists and is not a regular file"},
      {"controller.test.kp=[1e308, 1e308]", "controller.test.kp: value 1e+308 out of range"},
      {"controller.gamma=[1e300, 10, 1000, 10, 10, 10, 10, 1000, 1000]", "controller.gamma: value 1e+300 out of range"},
      {"arm.output_limit_v=[1e-300, 5]", "arm.output_limit_v: value 1e-300 out of range"},
      {"controller.rbf.h=[1e-300, 10.5]", "controller.rbf.h: value 1e-300 out of range"},
      {"controller.rbf.k_max=[-20, -20]", "controller.rbf.k_max: a friction network needs at least 3 nodes"},
      {"controller.deadzone_phi=1e300", "controller.deadzone_phi: value 1e+300 out of range"},
      {"run.control_log_rate_hz=1e-300", "run.control_log_rate_hz: value 1e-300 out of range"},
      {"run.params_log_period_s=1e-9", "run.params_log_period_s: value 1e-09 out of range"},
      {"run.log_dir=''", "run.log_dir: must not be empty"},
  };
  for (const Case& c : cases) {
    const std::string err = loadError(sourcePath("config/sim_estimate_stationary.yaml"), {c.set});
    EXPECT_NE(err.find(c.key.substr(0, c.key.find(':'))), std::string::npos) << c.set << ": " << err;
    EXPECT_NE(err.find("--set "), std::string::npos) << c.set << ": " << err;
    EXPECT_NE(err.find(c.key.substr(c.key.find(':'))), std::string::npos) << c.set << ": " << err;
  }
  // The shipped values still design a filter.
  EXPECT_EQ(loadError(sourcePath("config/sim_estimate_stationary.yaml")), "");
}

TEST(Validation, LearnedValuesBeyondTheConfigsLimitsAreRefused) {
  TempDir dir;
  LoadedConfig loaded;
  loadConfig(sourcePath(kTrain), {}, &loaded);
  AdaptiveController controller;
  ASSERT_TRUE(controller.configure(loaded.config.controller));
  LearnedParams p = captureLearnedParams(controller, "test", 1.0);
  saveLearnedParams(dir / "ok.yaml", p);
  EXPECT_NO_THROW(loadLearnedParams(dir / "ok.yaml"));
  for (int which = 0; which < 3; ++which) {
    LearnedParams bad = p;
    if (which == 0) bad.a_hat[2] = 1e300;
    if (which == 1) bad.rbf[0][3] = -1e300;
    if (which == 2) bad.hinge[1][0] = 5e3;
    saveLearnedParams(dir / "bad.yaml", bad);
    try {
      loadLearnedParams(dir / "bad.yaml");
      ADD_FAILURE() << "accepted case " << which;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(dir / "bad.yaml:"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace armd
