#include <gtest/gtest.h>

#include "armd/runtime/config.hpp"
#include "../support/config_errors.hpp"
#include "../support/test_util.hpp"
#include "sim/sim_config.hpp"

namespace armd {
namespace {

using test::editedConfig;
using test::sourcePath;
using test::TempDir;

// Loads a config text; returns the ConfigError message ("" if it loaded).
std::string loadError(const TempDir& dir, const std::string& text, std::vector<std::string> sets = {}) {
  const std::string path = dir / "cfg.yaml";
  test::writeFile(path, text);
  try {
    LoadedConfig loaded;
    loadConfig(path, sets, &loaded);
    sim::readSimSettings(simSection(loaded), loaded.config);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ShippedSimulationConfigsLoad) {
  for (const char* name : {"config/sim_train.yaml", "config/sim_train_thesis.yaml"}) {
    LoadedConfig loaded;
    ASSERT_NO_THROW(loadConfig(sourcePath(name), {}, &loaded)) << name;
    EXPECT_NO_THROW(sim::readSimSettings(simSection(loaded), loaded.config));
    EXPECT_EQ(loaded.config.run.rate_hz, 3000.0);
    EXPECT_EQ(loaded.config.plan.count, 3);
    EXPECT_EQ(loaded.config.controller.rbf[0].nodeCount(), 41);
    EXPECT_DOUBLE_EQ(loaded.config.controller.gamma[0], 1000.0);
  }
}

TEST(Config, MisspeltKeyIsRejectedWithFileLineAndKey) {
  TempDir dir;
  const std::string text = editedConfig("config/sim_train.yaml", "  deadzone_phi: 0.001", "  deadzone_phy: 0.001");
  const std::string err = loadError(dir, text);
  int line = 0;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    ++line;
    if (l.find("deadzone_phy") != std::string::npos) break;
  }
  EXPECT_NE(err.find(dir / "cfg.yaml:" + std::to_string(line) + ": controller.deadzone_phy: unknown key"),
            std::string::npos)
      << err;
}

TEST(Config, WrongTypeNegativeRateAndWrongLengthAreRejected) {
  TempDir dir;
  std::string err = loadError(dir, editedConfig("config/sim_train.yaml", "rate_hz: 3000", "rate_hz: fast"));
  EXPECT_NE(err.find("run.rate_hz: expected a number, got 'fast'"), std::string::npos) << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "rate_hz: 3000", "rate_hz: -3000"));
  EXPECT_NE(err.find("run.rate_hz: value -3000 out of range"), std::string::npos) << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "gamma: [1000, 10, 1000, 10, 10, 10, 10, 1000, 1000]",
                                    "gamma: [1000, 10, 1000]"));
  EXPECT_NE(err.find("controller.gamma: expected 9 numbers, got 3"), std::string::npos) << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "h: [10.5, 10.5]", "h: 10.5"));
  EXPECT_NE(err.find("controller.rbf.h: expected a list of 2 numbers"), std::string::npos) << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "seed: 1", "seed: 1.5"));
  EXPECT_NE(err.find("sim.seed: expected an integer"), std::string::npos) << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "joint1: {model: smooth",
                                    "joint1: {model: smoth"));
  EXPECT_NE(err.find("sim.friction.joint1.model: 'smoth' is not one of: none, smooth, stribeck"), std::string::npos)
      << err;
  err = loadError(dir, editedConfig("config/sim_train.yaml", "deadzone_phi: 0.001", "deadzone_phi: .nan"));
  EXPECT_NE(err.find("controller.deadzone_phi: expected a finite number"), std::string::npos) << err;
}

TEST(Config, SyntaxErrorsAndMissingFilesNameTheFile) {
  TempDir dir;
  std::string err = loadError(dir, "run: {rate_hz: [1, 2\n");
  EXPECT_NE(err.find(dir / "cfg.yaml:"), std::string::npos) << err;
  EXPECT_NE(err.find("YAML syntax error"), std::string::npos) << err;
  try {
    LoadedConfig loaded;
    loadConfig(dir / "nope.yaml", {}, &loaded);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.yaml: cannot open file"), std::string::npos);
  }
}

TEST(Config, SetOverridesAreValidatedLikeTheFile) {
  LoadedConfig loaded;
  loadConfig(sourcePath("config/sim_train.yaml"),
             {"run.rate_hz=1000", "trajectory.phases.1.duration_s=60", "controller.rbf.h=[20, 20]"}, &loaded);
  EXPECT_EQ(loaded.config.run.rate_hz, 1000.0);
  EXPECT_EQ(loaded.config.plan.phases[1].duration_s, 60.0);
  EXPECT_EQ(loaded.config.controller.rbf[1].h, 20.0);
  // The effective configuration records the override.
  EXPECT_EQ(loaded.source.effective["run"]["rate_hz"].as<double>(), 1000.0);

  TempDir dir;
  std::string err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"run.rate_hz=-1"});
  EXPECT_NE(err.find("--set run.rate_hz: value -1 out of range"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"run.rate=5"});
  EXPECT_NE(err.find("--set run.rate: unknown key"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"trajectory.phases.7.duration_s=5"});
  EXPECT_NE(err.find("is not an index of the list"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"run.rate_hz"});
  EXPECT_NE(err.find("expected dotted.key=value"), std::string::npos) << err;
}

// The rig's estimation config on the rig-like plant, as the workflow composes them.
std::vector<std::string> rigDynamic() {
  return {sourcePath("config/estimate_dynamic.yaml"), sourcePath("config/plants/rig_like.yaml")};
}

std::string composedError(const std::vector<std::string>& files, std::vector<std::string> sets = {}) {
  return test::composedLoadError(files, sets);
}

TEST(Config, ReversalHoldIsReadAndValidated) {
  LoadedConfig loaded;
  loadConfig(rigDynamic(), {}, &loaded);
  const ReversalHoldSettings& h = loaded.config.estimator.reversal_hold;
  EXPECT_TRUE(h.enabled);
  EXPECT_EQ(h.approach_velocity_rad_s, 0.006);
  EXPECT_EQ(h.leave_velocity_rad_s, 0.003);
  EXPECT_EQ(h.min_acceleration_rad_s2, 0.005);
  EXPECT_EQ(h.max_s, 0.5);
  EXPECT_EQ(h.release_nm, Vec2(6.0, 4.0));
  LoadedConfig idealised;
  loadConfig(sourcePath("config/sim_train.yaml"), {}, &idealised);
  EXPECT_FALSE(idealised.config.estimator.reversal_hold.enabled);  // the default
  EXPECT_EQ(idealised.config.estimator.reversal_hold.release_nm, Vec2::Zero());
  std::string err = composedError(rigDynamic(), {"estimator.reversal_hold.velocity_rad_s=[0.006]"});
  EXPECT_NE(err.find("estimator.reversal_hold.velocity_rad_s: expected 2 numbers, got 1"), std::string::npos) << err;
  err = composedError(rigDynamic(), {"estimator.reversal_hold.velocity_rad_s=[0.006, 0]"});
  EXPECT_NE(err.find("estimator.reversal_hold.velocity_rad_s: value 0 out of range"), std::string::npos) << err;
  err = composedError(rigDynamic(), {"estimator.reversal_hold.max_s=0"});
  EXPECT_NE(err.find("estimator.reversal_hold.max_s: value 0 out of range"), std::string::npos) << err;
  // Issue 17: a hold of at most 0.5 s (before: up to 60 s was accepted).
  EXPECT_EQ(composedError(rigDynamic(), {"estimator.reversal_hold.max_s=0.5"}), "");
  err = composedError(rigDynamic(), {"estimator.reversal_hold.max_s=0.6"});
  EXPECT_NE(err.find("--set estimator.reversal_hold.max_s: value 0.6 out of range (0, 0.5]"), std::string::npos) << err;
  err = composedError(rigDynamic(), {"estimator.reversal_hold.release_nm=[-1, 4]"});
  EXPECT_NE(err.find("estimator.reversal_hold.release_nm: value -1 out of range"), std::string::npos) << err;
}

TEST(Config, MomentumObserverAlignmentFrictionAndHoldAreRead) {
  LoadedConfig idealised;
  loadConfig(sourcePath("config/sim_estimate_stationary.yaml"), {}, &idealised);
  const MomentumObserverSettings& d = idealised.config.estimator.momentum;
  EXPECT_TRUE(d.align_torque);  // the defaults
  EXPECT_TRUE(d.reversal_hold);
  EXPECT_EQ(d.friction_velocity, FrictionVelocity::kFiltered);
  LoadedConfig rig;
  loadConfig(rigDynamic(), {"estimator.momentum.align_torque=false", "estimator.momentum.reversal_hold=false"}, &rig);
  const MomentumObserverSettings& m = rig.config.estimator.momentum;
  EXPECT_EQ(m.friction_velocity, FrictionVelocity::kByMotion);  // set in the file
  EXPECT_FALSE(m.align_torque);
  EXPECT_FALSE(m.reversal_hold);
  LoadedConfig measured;
  loadConfig(rigDynamic(), {"estimator.momentum.friction_velocity=measured"}, &measured);
  EXPECT_EQ(measured.config.estimator.momentum.friction_velocity, FrictionVelocity::kMeasured);
  const std::string err = composedError(rigDynamic(), {"estimator.momentum.friction_velocity=mean"});
  EXPECT_NE(err.find("estimator.momentum.friction_velocity: 'mean' is not one of: measured, filtered, by_motion"),
            std::string::npos)
      << err;
}

TEST(Config, DefaultsAreFilledAndRecorded) {
  TempDir dir;
  const std::string path = dir / "min.yaml";
  test::writeFile(path, "armd_config: 1\ntrajectory:\n  phases:\n    - {type: hold, duration_s: 1}\n");
  LoadedConfig loaded;
  loadConfig(path, {}, &loaded);
  EXPECT_EQ(loaded.config.controller.test.kp[0], 320000.0);
  EXPECT_EQ(loaded.source.effective["controller"]["test"]["kp"][1].as<double>(), 210000.0);
  EXPECT_EQ(loaded.source.effective["run"]["rate_hz"].as<double>(), 3000.0);
}

// A starting model whose gravity terms the drives cannot deliver would saturate the
// outputs at the first cycle: refused at load. The limit on joint 1 is
// 5 V x 0.0855 N m/A x 161 x 0.5 A/V = 34.41 N m (|a8| + |a9|), on joint 2 34.2 N m (|a9|).
TEST(Config, InitialModelBeyondTheDrivesIsRejected) {
  TempDir dir;
  const std::string text = test::shippedConfigText("config/sim_train.yaml");
  const std::string far = loadError(dir, text, {"controller.initial_a_hat=[0, 0, 0, 0, 0, 0, 0, -1000, 1000]"});
  EXPECT_NE(far.find("controller.initial_a_hat"), std::string::npos) << far;
  EXPECT_NE(far.find("joint 1: its gravity terms ask for up to 2000"), std::string::npos) << far;
  // Just beyond joint 2's limit through a9 alone, and just inside it.
  EXPECT_NE(loadError(dir, text, {"controller.initial_a_hat=[0, 0, 0, 0, 0, 0, 0, 0, 34.5]"})
                .find("beyond the 34.4"), std::string::npos);
  EXPECT_EQ(loadError(dir, text, {"controller.initial_a_hat=[1.166, 0.012, 1.144, -0.004, 0.002, -0.005, -0.006, "
                                  "-3.574, 0.202]"}),
            "");
}

TEST(Config, TargetsBeyondTheSoftLimitsAreRejected) {
  TempDir dir;
  const std::string err = loadError(
      dir, editedConfig("config/sim_train.yaml", "      target_rad: [-1.1, -3.141592653589793]\n      settle_s: 0.5",
                        "      target_rad: [-1.4, -3.141592653589793]\n      settle_s: 0.5"));
  EXPECT_NE(err.find("trajectory.phases.0.target_rad: joint 1 is within 0.01 rad of (or beyond) arm.soft_limit_rad"), std::string::npos)
      << err;
}

TEST(Config, DuplicateKeysEmptyOverridesAndHeldJointTermsAreRejected) {
  TempDir dir;
  std::string err = loadError(dir, editedConfig("config/sim_train.yaml", "  deadzone_phi: 0.001",
                                                "  deadzone_phi: 0.001\n  deadzone_phi: 0.002"));
  EXPECT_NE(err.find("controller.deadzone_phi: key given twice"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"run.rate_hz="});
  EXPECT_NE(err.find("--set run.rate_hz: empty value"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"run.dof=pitch"});
  EXPECT_NE(err.find("trajectory.phases.1.joint2: run.dof is pitch"), std::string::npos) << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"), {"arm.home_position_rad=[1.4, -3.1]"});
  EXPECT_NE(err.find("arm.home_position_rad: joint 1 is within 0.01 rad of (or beyond) arm.soft_limit_rad"),
            std::string::npos)
      << err;
  // Issue 18: a soft limit with no margin (before: accepted, then exit 4 at 0.015 s).
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"),
                  {"arm.soft_limit_rad=[1.105, 15.707963267948966]"});
  EXPECT_NE(err.find("arm.home_position_rad: joint 1 is within 0.01 rad of (or beyond) arm.soft_limit_rad"),
            std::string::npos)
      << err;
  err = loadError(dir, test::shippedConfigText("config/sim_train.yaml"),
                  {"excitation.significant_parameters=[1, 1]"});
  EXPECT_NE(err.find("a parameter is listed twice"), std::string::npos) << err;
}

TEST(Config, EffectiveConfigurationReproducesTheRun) {
  LoadedConfig first;
  loadConfig(sourcePath("config/sim_train.yaml"), {"trajectory.phases.1.duration_s=42", "controller.rbf.h=[9, 11]"},
             &first);
  sim::readSimSettings(simSection(first), first.config);
  TempDir dir;
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << first.source.effective;
  test::writeFile(dir / "effective.yaml", e.c_str());
  LoadedConfig second;
  loadConfig(dir / "effective.yaml", {}, &second);
  const sim::SimSettings sim2 = sim::readSimSettings(simSection(second), second.config);
  const Config& a = first.config;
  const Config& b = second.config;
  ASSERT_EQ(a.plan.count, b.plan.count);
  for (int i = 0; i < a.plan.count; ++i) {
    EXPECT_EQ(a.plan.phases[i].duration_s, b.plan.phases[i].duration_s);
    EXPECT_EQ(a.plan.phases[i].has_target, b.plan.phases[i].has_target);
    EXPECT_EQ(a.plan.phases[i].has_origin, b.plan.phases[i].has_origin);
    EXPECT_EQ(a.plan.phases[i].target_rad, b.plan.phases[i].target_rad);
    EXPECT_EQ(a.plan.phases[i].term_count, b.plan.phases[i].term_count);
  }
  EXPECT_EQ(b.plan.phases[1].duration_s, 42.0);
  EXPECT_FALSE(b.plan.phases[2].has_target);  // "hold where the last phase ended" survives
  EXPECT_EQ(b.controller.rbf[1].h, 11.0);
  EXPECT_EQ(a.controller.gamma, b.controller.gamma);
  EXPECT_EQ(sim2.plant.a_true, sim::readSimSettings(simSection(first), first.config).plant.a_true);
}

}  // namespace
}  // namespace armd
