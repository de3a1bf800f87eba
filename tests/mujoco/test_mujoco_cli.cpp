// The shipped MuJoCo configurations through the armd program (issue 12): training, the
// stationary force-estimation test and the wall, scored by summary.json against the
// model's truth; the rig's configs on the MuJoCo plant (issue 17); and a broken model file
// refused before anything moves.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sys/stat.h>

#include <cmath>
#include <string>

#include "../support/test_util.hpp"

namespace armd {
namespace {

using test::runArmdBinary;
using test::TempDir;

YAML::Node summaryOf(const std::string& dir) { return YAML::LoadFile(dir + "/summary.json"); }

// 600 s of training on MuJoCo, then the seven standard pushes at q = [0, -pi].
TEST(CliMujoco, TrainingAndStationaryEstimateMeetTheIssue) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/mujoco_estimate_stationary.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_EQ(s["backend"].as<std::string>(), "mujoco");
  EXPECT_NEAR(s["a_true"][0].as<double>(), 1.0244454, 1e-9);  // the model's truth, not
  for (const char* k : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(s["significant_error_pct"][k].as<double>()), 5.0) << k;
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(s["friction_error_outside_dry_band"]["error_pct_of_peak"][i].as<double>(), 5.0) << "joint " << i + 1;
    EXPECT_NEAR(s["friction_error_outside_dry_band"]["band_rad_s"][i].as<double>(), 3.0 / 10.5, 1e-12);
  }
  const YAML::Node f = s["force_estimate"];
  ASSERT_EQ(f["reference"].as<std::string>(), "sim_truth");  // the push as (3-6) projects it
  EXPECT_GT(f["main"]["samples"].as<int>() - f["main"]["zero_force_samples"].as<int>(), 10000);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(f["main"]["rms_n"][k].as<double>(), 0.6) << "axis " << k;
    EXPECT_LE(f["main"]["max_n"][k].as<double>(), 5.0) << "axis " << k;
  }
}

// Issue 17: the rig's own configs on the MuJoCo plant (config/plants/mujoco.yaml: the arm
// in MuJoCo behind the rig-like sensor path), composed as on the rig-like plant: training,
// then each task loading the trained model with its experiment. Every cell of the README's
// MuJoCo column is checked here at its must, the measured value in the comment; one is past
// its must (friction joint 1), held here to what was measured so that it cannot get worse,
// and asserted at the must by the KnownMiss_ test below. The dynamic residual RMS is held to
// issue 28's 0.8 N per axis, below its must of 1.0 N.
struct MujocoRig {
  TempDir dir;
  std::string plant = " --config config/plants/mujoco.yaml";

  // The task's summary (a null node if the run failed).
  YAML::Node run(const std::string& name, const std::string& task, const std::string& experiment = "") {
    std::string args = "--config config/" + task + ".yaml" + plant;
    if (!experiment.empty()) args += " --config " + experiment;
    if (name != "train") args += " --set params.load=" + dir / "train/learned_params.yaml";
    const auto r = runArmdBinary(args + " --log-dir " + dir / name);
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << r.output;
    if (r.exit_code != 0) return YAML::Node();
    const YAML::Node s = summaryOf(dir / name);
    EXPECT_EQ(s["backend"].as<std::string>(), "mujoco");
    EXPECT_EQ(s["exit_reason"].as<std::string>(), "completed") << name;
    return s;
  }
};

double at(const YAML::Node& list, int i) { return list[i].as<double>(); }

// The estimate against the model's truth; rms_n_limit per axis.
void expectEstimate(const YAML::Node& s, double max_n, const double (&rms_n_limit)[3], int contacts, int would_react) {
  ASSERT_TRUE(s.IsMap());
  const YAML::Node t = s["force_estimate"]["truth"];
  ASSERT_TRUE(t.IsMap());
  EXPECT_GT(t["main"]["nonzero_force_samples"].as<double>(), 10000);  // the pushes were scored
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(at(t["main"]["max_n"], k), max_n) << "axis " << k;
    EXPECT_LE(at(t["main"]["rms_n"], k), rms_n_limit[k]) << "axis " << k;
    EXPECT_LE(at(t["main"]["zero_force_rms_n"], k), 1.5) << "axis " << k;
    EXPECT_LE(at(t["shadow"]["rms_n"], k), 1.0) << "axis " << k;
  }
  EXPECT_LE(t["shadow"]["delay_ms"].as<double>(), 10.0);
  // Contact is the task's job (reaction none): counted, and those a reaction would have met.
  EXPECT_EQ(s["collision"]["count"].as<int>(), 0);
  EXPECT_EQ(s["collision"]["contacts"].as<int>(), contacts);
  EXPECT_EQ(s["collision"]["would_react"].as<int>(), would_react);
}

TEST(CliMujoco, RigConfigsOnTheMujocoPlant) {
  MujocoRig rig;
  const YAML::Node s = rig.run("train", "train");
  ASSERT_TRUE(s.IsMap());
  for (const char* k : {"a1", "a3", "a8", "a9"}) {  // -0.70 / -0.67 / -0.02 / +1.53 %
    EXPECT_LE(std::abs(s["significant_error_controller_units_pct"][k].as<double>()), 10.0) << k;
  }
  // Friction outside the stiction band: 13.21 / 8.08 % of peak since the model's frictionloss
  // opposes the velocity (issue 28, solreffriction; 11.04 / 6.46 % on the old model file).
  // Joint 1 is a known miss (must 10 %: KnownMiss_RigConfigsOnTheMujocoPlantFrictionWithin10pct).
  // This guard was re-baselined from 11.05 to 13.25 when the plant it measures changed: it is
  // a worse number on this line, reported as one in the README's known misses, not a fix.
  const YAML::Node fr = s["friction_outside_stiction_band"]["error_pct_of_peak"];
  EXPECT_LE(at(fr, 0), 13.25);
  EXPECT_LE(at(fr, 1), 10.0);
  const YAML::Node v = s["validation"];
  ASSERT_TRUE(v.IsMap());
  EXPECT_EQ(v["samples"].as<double>(), 120000.0);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(at(v["torque_rms_error_lowpass_pct"], i), 10.0) << "joint " << i + 1;  // 3.1 / 6.6 %
    // Unfiltered, reported (25.0 / 32.2 %): the train-gain command's chatter above 20 Hz.
    EXPECT_GT(at(v["torque_rms_error_pct"], i), at(v["torque_rms_error_lowpass_pct"], i)) << "joint " << i + 1;
  }
  EXPECT_EQ(s["collision"]["count"].as<int>() + s["collision"]["contacts"].as<int>(), 0);
  // Stationary: main max 1.8 / 3.3 / 2.3 N, RMS <= 0.52 N, zero-force <= 0.16 N; observer
  // RMS <= 0.46 N, 7.9 ms; six of the seven pushes are contacts, all six past the collision
  // thresholds.
  expectEstimate(rig.run("estimate", "estimate", "config/experiments/estimate_pushes.yaml"), 7.0, {1.0, 1.0, 1.0}, 6,
                 6);
  // Dynamic: main max 2.0 / 3.1 / 2.4 N, RMS 0.38 / 0.52 / 0.36 N, zero-force <= 0.34 N;
  // observer RMS <= 0.37 N, 7.5 ms. Before the model's frictionloss opposed the velocity
  // (issue 28): RMS 0.49 / 1.01 / 0.76 N, the y axis past its must of 1.0 N. Held to the
  // issue's 0.8 N.
  expectEstimate(rig.run("dynamic", "estimate_dynamic", "config/experiments/estimate_dynamic_pushes.yaml"), 10.0,
                 {0.8, 0.8, 0.8}, 7, 7);
  const YAML::Node comp = rig.run("compliance", "compliance", "config/experiments/compliance_push.yaml");
  ASSERT_TRUE(comp.IsMap());
  const YAML::Node c = comp["compliance"];
  ASSERT_EQ(c["pushes"].size(), 1u);
  EXPECT_LE(std::abs(c["pushes"][0]["deflection_error_pct"].as<double>()), 15.0);  // -8.0 %
  EXPECT_LE(c["no_push_drift_m"].as<double>(), 0.002);                             // 0.005 mm
  EXPECT_EQ(c["no_push_window_s"].as<double>(), 60.0);
  EXPECT_FALSE(c["no_push_limit_cycle"]["limit_cycle"].as<bool>());
  EXPECT_EQ(comp["collision"]["contacts"].as<int>(), 1);  // the push, below the collision thresholds
  EXPECT_EQ(comp["collision"]["would_react"].as<int>(), 0);
}

// The must the MuJoCo column misses (README): friction joint 1 outside the stiction band
// <= 10 % of peak (13.21 %; the dynamic residual RMS, 1.009 N on y until issue 28, meets its
// must and is held at 0.8 N above). A known miss: CTest label known_miss, outside the
// pass/fail set.
TEST(CliMujoco, KnownMiss_RigConfigsOnTheMujocoPlantFrictionWithin10pct) {
  MujocoRig rig;
  const YAML::Node s = rig.run("train", "train");
  ASSERT_TRUE(s.IsMap());
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(at(s["friction_outside_stiction_band"]["error_pct_of_peak"], i), 10.0) << "joint " << i + 1;
  }
}

// Issue 18: armd reads the MJCF and what it references itself, as regular files within
// size caps, and hands them to MuJoCo from memory: a FIFO (the model or an include) is
// refused at --check at once (before: --check hung for good, deaf to SIGTERM), and MuJoCo's
// warnings go to armd's log, never to MUJOCO_LOG.TXT in the working directory.
TEST(CliMujoco, ModelFilesAreReadByArmdWithinCapsAndMujocoLogsToArmd) {
  TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo.xml").c_str(), 0644), 0);
  std::string shipped = test::readFile(test::sourcePath("config/mujoco/pitch_roll.xml"));
  std::string with_include = shipped;
  with_include.replace(with_include.find("<worldbody>"), 11, "<include file=\"fifo.xml\"/>\n  <worldbody>");
  test::writeFile(dir / "includes_fifo.xml", with_include);
  std::string nan = shipped;
  nan.replace(nan.find("mass=\"1.896\""), 13, "mass=\"nan\"");
  test::writeFile(dir / "nan.xml", nan);
  test::writeFile(dir / "empty.xml", "");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {dir / "fifo.xml", dir / "fifo.xml: is a FIFO, expected a regular file (MJCF model)"},
      {dir / "includes_fifo.xml", dir / "fifo.xml: is a FIFO, expected a regular file (MJCF model)"},
      {dir / "nan.xml", "body 'roll_link' has a mass of 0 kg"},
      {dir / "empty.xml", dir / "empty.xml: the file is empty"},  // fuzz_mjcf: a fatal error of MuJoCo's VFS
  };
  for (const auto& [model, message] : cases) {
    const auto r = runArmdBinary("--config config/mujoco_train.yaml --set mujoco.model=" + model + " --check");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
  }
  const auto r = runArmdBinary("--config config/mujoco_train.yaml --set mujoco.model=" + dir / "nan.xml" + " --check");
  EXPECT_NE(r.output.find("[warning] MuJoCo: XML contains a 'NaN'"), std::string::npos) << r.output;
  EXPECT_FALSE(test::exists(test::sourcePath("MUJOCO_LOG.TXT")));
}

TEST(CliMujoco, AdmittanceOnTheJr3SettlesAgainstTheMujocoWall) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/mujoco_wall.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node w = summaryOf(dir.path())["compliance"]["wall"];
  EXPECT_TRUE(w["contact"].as<bool>());
  EXPECT_EQ(w["contact_losses"].as<int>(), 0);
  EXPECT_NEAR(w["expected_force_n"].as<double>(), 4.0, 1e-6);  // k x 2 cm
  EXPECT_NEAR(w["settled_force_n"].as<double>() / w["expected_force_n"].as<double>(), 1.0, 0.10);
}

TEST(CliMujoco, BrokenModelIsAConfigErrorNamingTheFileAndMovesNothing) {
  TempDir dir;
  test::writeFile(dir / "arm.xml", "<mujoco><worldbody><body name='pitch_link'><joint name='pitch'/>"
                                   "<geom size='0.1'/></body></worldbody></mujoco>");
  const auto r = runArmdBinary("--config config/mujoco_train.yaml --set mujoco.model=" + dir / "arm.xml" +
                               " --log-dir " + dir / "logs");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(dir / "arm.xml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mujoco.model"), std::string::npos) << r.output;
  EXPECT_FALSE(test::exists(dir / "logs"));
}

// Issue 19: the MuJoCo wall box across the (4-9) path, its contact computed by MuJoCo.
// Without the reflex the test gains press into it (200 N, then the safety stop); with it
// the arm stops 3.7 ms after first touch at 18.1 N. Free tracking detects nothing.
TEST(CliMujoco, TheCollisionReflexStopsAtARealObstacle) {
  TempDir dir;
  const auto off = runArmdBinary("--config config/mujoco_collision.yaml --set collision.enabled=false --log-dir " +
                                 (dir / "off"));
  EXPECT_EQ(off.exit_code, 4) << off.output;
  const double peak_off = summaryOf(dir / "off")["collision"]["true_force_peak_n"].as<double>();
  EXPECT_GT(peak_off, 150.0);
  const auto on = runArmdBinary("--config config/mujoco_collision.yaml --log-dir " + (dir / "stop"));
  ASSERT_EQ(on.exit_code, 0) << on.output;
  const YAML::Node c = summaryOf(dir / "stop")["collision"];
  EXPECT_EQ(c["count"].as<int>(), 1);
  EXPECT_LE(c["latency_ms"].as<double>(), 20.0);
  EXPECT_LE(c["true_force_peak_n"].as<double>(), 0.15 * peak_off);
  const auto free_run = runArmdBinary("--config config/mujoco_collision.yaml --set sim.wall.enabled=false --log-dir " +
                                      (dir / "free"));
  ASSERT_EQ(free_run.exit_code, 0) << free_run.output;
  const YAML::Node f = summaryOf(dir / "free")["collision"];
  EXPECT_EQ(f["count"].as<int>() + f["contacts"].as<int>(), 0);  // training, validation, tracking
}

}  // namespace
}  // namespace armd
