// The shipped MuJoCo configurations through the armd program (issue 12): training, the
// stationary force-estimation test and the wall, scored by summary.json against the
// model's truth; and a broken model file refused before anything moves.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sys/stat.h>

#include <cmath>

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
// in MuJoCo behind the rig-like sensor path), composed as on the rig-like plant. Training
// within 10 % is the must (measured: +0.04 / +0.05 / -0.07 / +1.41 % in the controller's
// units); the tasks load the trained model and run with their experiments (measured:
// stationary main max 1.7 / 3.3 / 2.3 N, observer 7.5 ms; dynamic main RMS 0.49 / 1.01 /
// 0.76 N; compliance deflection -6.3 %).
TEST(CliMujoco, RigConfigsOnTheMujocoPlant) {
  TempDir dir;
  const std::string plant = " --config config/plants/mujoco.yaml";
  const auto train = runArmdBinary("--config config/train.yaml" + plant + " --log-dir " + dir / "train");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const YAML::Node s = summaryOf(dir / "train");
  EXPECT_EQ(s["backend"].as<std::string>(), "mujoco");
  for (const char* k : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(s["significant_error_controller_units_pct"][k].as<double>()), 10.0) << k;
  }
  const std::string load = " --set params.load=" + dir / "train/learned_params.yaml";
  const auto est = runArmdBinary("--config config/estimate.yaml" + plant +
                                 " --config config/experiments/estimate_pushes.yaml" + load + " --log-dir " +
                                 dir / "estimate");
  ASSERT_EQ(est.exit_code, 0) << est.output;
  const YAML::Node t = summaryOf(dir / "estimate")["force_estimate"]["truth"];
  ASSERT_TRUE(t.IsMap());
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(t["main"]["max_n"][k].as<double>(), 7.0) << "axis " << k;
    EXPECT_LE(t["main"]["rms_n"][k].as<double>(), 1.0) << "axis " << k;
  }
  EXPECT_LE(t["shadow"]["delay_ms"].as<double>(), 10.0);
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
// the arm stops 3.7 ms after first touch at 17.6 N. Free tracking detects nothing.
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
