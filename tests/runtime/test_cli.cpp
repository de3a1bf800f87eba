// End-to-end tests of the armd binary on the simulated backend, run as a user would.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <sstream>
#include <thread>
#include <vector>

#include "../support/test_util.hpp"
#include "armd/runtime/command_server.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/plan_report.hpp"

namespace armd {
namespace {

using test::exists;
using test::readFile;
using test::runArmdBinary;
using test::sourcePath;
using test::TempDir;

YAML::Node summaryOf(const std::string& dir) { return YAML::LoadFile(dir + "/summary.json"); }

// Starts armd (args from the source directory) in the background; returns its pid.
pid_t startDaemon(const std::string& args, const std::string& out) {
  const std::string cmd = "cd '" + std::string(ARMD_SOURCE_DIR) + "' && exec '" + ARMD_BINARY + "' " + args + " > " +
                          out + " 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}



int countLines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

// Checks that control.csv ends on a full line, that every row has all 66 columns and that
// the data rows match summary.json's count; returns the number of data rows.
int expectCompleteControlCsv(const std::string& path, const YAML::Node& summary) {
  const std::string csv = readFile(path);
  EXPECT_FALSE(csv.empty());
  if (csv.empty()) return 0;
  EXPECT_EQ(csv.back(), '\n');
  std::istringstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line); ++lines) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 65) << "row " << lines;
  }
  EXPECT_EQ(lines - 1, summary["log"]["rows"].as<int>());
  return lines - 1;
}

TEST(Cli, HelpVersionAndUsageErrors) {
  EXPECT_EQ(runArmdBinary("--help").exit_code, 0);
  const auto v = runArmdBinary("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.output.find("armd " ARMD_VERSION), std::string::npos);
  const auto bad = runArmdBinary("--config config/sim_train.yaml --frobnicate");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("not expected: --frobnicate"), std::string::npos) << bad.output;
  EXPECT_EQ(runArmdBinary("").exit_code, 2);
}

TEST(Cli, TrainingOnTheSimulatedArmConvergesWithinFivePercent) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_train.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "completed");
  for (const char* k : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LT(std::abs(s["significant_error_pct"][k].as<double>()), 5.0) << k;
  }
  for (int i = 0; i < 2; ++i) EXPECT_LT(s["friction_error_pct_of_peak"][i].as<double>(), 5.0) << i;
  EXPECT_GT(s["friction_velocity_range_rad_s"]["joint1"][1].as<double>(), 0.9);
  EXPECT_FALSE(s["excitation"]["train"]["poorly_exciting"].as<bool>());
  EXPECT_EQ(s["log"]["dropped"].as<int>(), 0);
  // One cycle per period of the plan, and the last one that sees it end (not a pinned number).
  LoadedConfig loaded;
  loadConfig(sourcePath("config/sim_train.yaml"), {}, &loaded);
  const double planned_s = analyzePlan(loaded.config).planned_duration_s;
  EXPECT_NEAR(s["cycles"].as<double>(), planned_s * loaded.config.run.rate_hz + 1, 1.0);
  EXPECT_NEAR(s["cycles"].as<double>(), s["sim_time_s"].as<double>() * loaded.config.run.rate_hz + 1, 1.0);
  // control.csv: a header plus one row per logged cycle (100 Hz), complete to the end.
  const std::string csv = readFile(dir / "control.csv");
  EXPECT_EQ(csv.rfind("t_s,phase,adapting,q_d1_rad", 0), 0u);
  EXPECT_EQ(countLines(csv) - 1, s["log"]["rows"].as<int>());
  EXPECT_NEAR(s["log"]["rows"].as<double>(), 602.5 * 100, 2);
  EXPECT_EQ(countLines(readFile(dir / "params.csv")) - 1, s["log"]["params_rows"].as<int>());
  EXPECT_TRUE(exists(dir / "learned_params.yaml"));
  EXPECT_TRUE(exists(dir / "effective_config.yaml"));
  EXPECT_LT(s["tracking_max_rad"][0].as<double>(), 0.01);

  // The learned parameters load back and, in test mode, stay exactly as learned.
  TempDir again;
  const auto r2 = runArmdBinary("--config config/sim_train.yaml --log-dir " + again.path() + " --set params.load=" +
                                dir / "learned_params.yaml" +
                                " --set 'trajectory.phases=[{type: hold, duration_s: 2, mode: test}]'");
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const YAML::Node s2 = summaryOf(again.path());
  for (int k = 0; k < 9; ++k) EXPECT_EQ(s2["a_hat"][k].as<double>(), s["a_hat"][k].as<double>());
  EXPECT_LT(s2["tracking_max_rad"][0].as<double>(), 1e-3);
}

TEST(Cli, ThesisTrajectoryIsFlaggedAndItsSummaryTellsTheTruth) {
  TempDir dir;
  const auto check = runArmdBinary("--config config/sim_train_thesis.yaml --check --log-dir " + dir / "never");
  EXPECT_EQ(check.exit_code, 0);
  EXPECT_NE(check.output.find("is poorly exciting"), std::string::npos) << check.output;
  EXPECT_FALSE(exists(dir / "never"));
  const auto r = runArmdBinary("--config config/sim_train_thesis.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("is poorly exciting"), std::string::npos);
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_TRUE(s["excitation"]["train"]["poorly_exciting"].as<bool>());
  EXPECT_GT(std::abs(s["significant_error_pct"]["a1"].as<double>()), 10.0);  // SPEC 9: about +28 %
}

TEST(Cli, PitchOnlyModeTrainsJointOneAndHoldsJointTwo) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_train.yaml --log-dir " + dir.path() +
                               " --set run.dof=pitch --set 'trajectory.phases.1.joint2=[]'"
                               " --set trajectory.phases.1.duration_s=120"
                               " --set 'excitation.significant_parameters=[1, 8, 9]'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // With the roll fixed, cos^2 q2 = 1: a1 q1'' and a2 cos^2(q2) q1'' are the same column,
  // so a1 cannot be identified apart from a2. The check must say so.
  EXPECT_NE(r.output.find("phase 1 (train) is poorly exciting"), std::string::npos) << r.output;
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_LT(std::abs(s["excitation"]["train"]["min_eigenvalue"].as<double>()), 1e-9);
  EXPECT_EQ(s["a_hat"][2].as<double>(), 0.0);  // a3 only sees joint 2, which does not adapt
  EXPECT_LT(std::abs(s["significant_error_pct"]["a8"].as<double>()), 10.0);
  EXPECT_LT(s["tracking_max_rad"][1].as<double>(), 1e-3);  // roll held at -pi
  EXPECT_EQ(s["friction_velocity_range_rad_s"]["joint2"][1].as<double>(), 0.0);
}

struct BadInput {
  const char* name;
  std::string args;
  std::string expect;  // in the message
};

TEST(Cli, BadInputExitsTwoNamesTheProblemAndWritesNothing) {
  TempDir dir;
  const std::string cfg = test::shippedConfigText("config/sim_train.yaml");
  test::writeFile(dir / "misspelt.yaml", test::editedConfig("config/sim_train.yaml", "  deadzone_phi:", "  deadzone_phy:"));
  test::writeFile(dir / "type.yaml", test::editedConfig("config/sim_train.yaml", "  rate_hz: 3000", "  rate_hz: [3000]"));
  test::writeFile(dir / "negative.yaml", test::editedConfig("config/sim_train.yaml", "  rate_hz: 3000", "  rate_hz: -3000"));
  test::writeFile(dir / "length.yaml", test::editedConfig("config/sim_train.yaml", "kp: [5000, 5000]", "kp: [5000]"));
  // A learned-parameter file from a real (short) run, then damaged two ways.
  const auto train = runArmdBinary("--config config/sim_train.yaml --log-dir " + dir / "short" +
                                   " --set trajectory.phases.1.duration_s=4");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const std::string learned = readFile(dir / "short/learned_params.yaml");
  test::writeFile(dir / "truncated.yaml", learned.substr(0, learned.size() / 2));
  std::string mismatched = learned;
  mismatched.replace(mismatched.find("rbf_k_max: 20"), 13, "rbf_k_max: 30");
  test::writeFile(dir / "mismatched.yaml", mismatched);

  const std::vector<BadInput> cases = {
      {"misspelt key", "--config " + dir / "misspelt.yaml", "controller.deadzone_phy: unknown key"},
      {"wrong type", "--config " + dir / "type.yaml", "run.rate_hz: expected a number"},
      {"negative rate", "--config " + dir / "negative.yaml", "run.rate_hz: value -3000 out of range"},
      {"wrong length", "--config " + dir / "length.yaml", "controller.train.kp: expected 2 numbers, got 1"},
      {"missing file", "--config " + dir / "absent.yaml", "absent.yaml: cannot open file"},
      {"bad --set", "--config config/sim_train.yaml --set controller.gamma=[1,2]", "--set controller.gamma: expected 9"},
      {"truncated params", "--config config/sim_train.yaml --set params.load=" + dir / "truncated.yaml",
       dir / "truncated.yaml"},
      {"mismatched params", "--config config/sim_train.yaml --set params.load=" + dir / "mismatched.yaml",
       "joint1.rbf_coefficients_nm: expected 51 numbers, got 41"},
  };
  // An earlier run's outputs in the target directory must survive untouched.
  test::writeFile(dir / "out/control.csv", "");
  std::system(("mkdir -p " + dir / "out").c_str());
  test::writeFile(dir / "out/control.csv", "earlier run\n");
  test::writeFile(dir / "out/learned_params.yaml", learned);
  for (const BadInput& c : cases) {
    const auto r = runArmdBinary(c.args + " --log-dir " + dir / "out");
    EXPECT_EQ(r.exit_code, 2) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_EQ(readFile(dir / "out/control.csv"), "earlier run\n") << c.name;
    EXPECT_EQ(readFile(dir / "out/learned_params.yaml"), learned) << c.name;
    EXPECT_FALSE(exists(dir / "out/summary.json")) << c.name;
  }
  // Messages from the file carry the line number.
  const auto r = runArmdBinary("--config " + dir / "misspelt.yaml --check");
  EXPECT_NE(r.output.find(dir / "misspelt.yaml:"), std::string::npos) << r.output;
}

TEST(Cli, SensorFaultIsASafetyStopThatKeepsTheSavedParameters) {
  TempDir dir;
  test::writeFile(dir / "precious.yaml", "keep me\n");
  const auto r = runArmdBinary("--config config/sim_train.yaml --log-dir " + dir / "run" + " --set params.save=" +
                               dir / "precious.yaml" + " --set 'sim.faults=[{type: nan_current, time_s: 2, joint: 1}]'");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("current monitor reading is not finite (joint 1)"), std::string::npos) << r.output;
  EXPECT_EQ(readFile(dir / "precious.yaml"), "keep me\n");
  EXPECT_FALSE(exists(dir / "run/learned_params.yaml"));
  EXPECT_TRUE(exists(dir / "run/learned_params_at_fault.yaml"));
  const YAML::Node s = summaryOf(dir / "run");
  EXPECT_EQ(s["exit_code"].as<int>(), 4);
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "safety_stop");
}

TEST(Cli, SigtermStopsSafelyWithCompleteLogsAndParameters) {
  TempDir dir;
  const pid_t pid = startDaemon("--config config/sim_train.yaml --set trajectory.phases.1.duration_s=100000 --log-dir " +
                                    dir.path(),
                                dir / "out.txt");
  ASSERT_GE(pid, 0);
  // Signal once the run is well under way (control.csv has rows), as a user would.
  for (int wait = 0; wait < 400; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (countLines(readFile(dir / "control.csv")) > 2000) break;
  }
  kill(pid, SIGTERM);
  EXPECT_EQ(waitExit(pid), 143) << readFile(dir / "out.txt");
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "sigterm");
  EXPECT_GT(s["sim_time_s"].as<double>(), 10.0);
  EXPECT_GT(expectCompleteControlCsv(dir / "control.csv", s), 0);  // every row complete
  EXPECT_NO_THROW(YAML::LoadFile(dir / "learned_params.yaml"));
  EXPECT_NE(readFile(dir / "out.txt").find("outputs at zero volts"), std::string::npos);
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

void expectForceEstimateMeetsTheIssue(const YAML::Node& f) {
  ASSERT_EQ(f["reference"].as<std::string>(), "sim_truth");
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(f["main"]["rms_n"][k].as<double>(), 0.6) << "axis " << k;
    EXPECT_LE(f["main"]["max_n"][k].as<double>(), 5.0) << "axis " << k;
    EXPECT_LE(f["shadow"]["rms_n"][k].as<double>(), 0.6) << "axis " << k;
  }
  EXPECT_EQ(f["main"]["estimator"].as<std::string>(), "residual");
  EXPECT_EQ(f["shadow"]["estimator"].as<std::string>(), "momentum");
  EXPECT_LE(f["shadow"]["delay_ms"].as<double>(), 10.0);
  // The thesis's estimator carries the elliptic filter's 18.3 ms group delay.
  EXPECT_NEAR(f["main"]["delay_ms"].as<double>(), 18.3, 2.0);
  EXPECT_GT(f["main"]["zero_force_samples"].as<double>(), 1000);
}

TEST(CliForce, StationaryEstimateMeetsTheTargets) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_estimate_stationary.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expectForceEstimateMeetsTheIssue(summaryOf(dir.path())["force_estimate"]);
}

TEST(CliForce, DynamicEstimateMeetsTheTargets) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_estimate_dynamic.yaml --log-dir " + dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expectForceEstimateMeetsTheIssue(summaryOf(dir.path())["force_estimate"]);
}

// One column of a CSV file with a header row, as numbers.
std::vector<double> csvColumn(const std::string& path, const std::string& name) {
  std::istringstream in(readFile(path));
  std::string line;
  std::getline(in, line);
  int index = -1, c = 0;
  std::istringstream header(line);
  for (std::string cell; std::getline(header, cell, ','); ++c)
    if (cell == name) index = c;
  std::vector<double> out;
  while (index >= 0 && std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (int k = 0; k <= index; ++k) std::getline(row, cell, ',');
    out.push_back(std::stod(cell));
  }
  return out;
}

// estimator.torque_scale (issue 28 item 6): without it the run says on stderr and in
// summary.json that the scale is uncalibrated; with it both estimators' torque is that
// many times the uncalibrated one; out of range it is refused, naming the key.
TEST(CliForce, TorqueScaleIsSaidWhenUncalibratedAndScalesBothEstimators) {
  TempDir dir;
  const std::string base = "--config config/sim_estimate_dynamic.yaml --set run.max_duration_s=6 --log-dir ";
  const auto unc = runArmdBinary(base + dir / "unc");
  ASSERT_EQ(unc.exit_code, 0) << unc.output;
  EXPECT_NE(unc.output.find("estimator.torque_scale: uncalibrated"), std::string::npos) << unc.output;
  const YAML::Node u = summaryOf(dir / "unc")["torque_scale"];
  EXPECT_FALSE(u["calibrated"].as<bool>());
  EXPECT_TRUE(u["source"].IsNull());
  EXPECT_EQ(u["value"][0].as<double>(), 1.0);

  const auto cal = runArmdBinary(base + dir / "cal" + " --set estimator.torque_scale=[1.05,0.97]");
  ASSERT_EQ(cal.exit_code, 0) << cal.output;
  EXPECT_EQ(cal.output.find("uncalibrated"), std::string::npos) << cal.output;
  const YAML::Node c = summaryOf(dir / "cal")["torque_scale"];
  EXPECT_TRUE(c["calibrated"].as<bool>());
  EXPECT_EQ(c["source"].as<std::string>(), "--set");
  EXPECT_EQ(c["value"][1].as<double>(), 0.97);
  const double k[2] = {1.05, 0.97};
  for (const char* column : {"tau_residual1_nm", "tau_residual2_nm", "tau_momentum1_nm", "tau_momentum2_nm"}) {
    const int j = column[std::string(column).size() - 4] - '1';
    const std::vector<double> a = csvColumn(dir / "unc/control.csv", column), b = csvColumn(dir / "cal/control.csv", column);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_GT(a.size(), 100u);
    int compared = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::abs(a[i]) < 0.1) continue;
      EXPECT_NEAR(b[i], k[j] * a[i], 1e-6 * std::abs(a[i]) + 1e-9) << column << " row " << i;
      ++compared;
    }
    EXPECT_GT(compared, 10) << column;
  }

  const auto bad = runArmdBinary(base + dir / "bad" + " --set estimator.torque_scale=[3,1]");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("estimator.torque_scale"), std::string::npos) << bad.output;
  EXPECT_FALSE(exists(dir / "bad"));
}

TEST(CliForce, ForceProfileCsvDrivesTheSimulationAndBadFilesAreRejected) {
  TempDir dir;
  // The hold starts at 69.1 s after 60 s of training; a 20 N push along z from 70.5 s.
  test::writeFile(dir / "push.csv", "t,fx,fy,fz\n0,0,0,0\n70.5,0,0,0\n71,0,0,20\n74,0,0,20\n74.5,0,0,0\n");
  test::writeFile(dir / "bad.csv", "t,fx,fy,fz\n0,0,0,0\n1,0,zero,0\n");
  // Train briefly, then hold with the CSV force only.
  const std::string run = "--config config/sim_estimate_stationary.yaml --set trajectory.phases.1.duration_s=60"
                          " --set 'trajectory.phases.3.duration_s=8' --set 'sim.external_force.pushes=[]'"
                          " --set sim.external_force.csv=";
  const auto bad = runArmdBinary(run + dir / "bad.csv" + " --log-dir " + dir / "b");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find(dir / "bad.csv:3: expected 4 finite numbers t,fx,fy,fz"), std::string::npos) << bad.output;
  EXPECT_FALSE(exists(dir / "b"));
  const auto good = runArmdBinary(run + dir / "push.csv" + " --log-dir " + dir / "g");
  ASSERT_EQ(good.exit_code, 0) << good.output;
  const YAML::Node f = summaryOf(dir / "g")["force_estimate"];
  EXPECT_GT(f["main"]["samples"].as<int>() - f["main"]["zero_force_samples"].as<int>(), 3000);  // > 3 s of push
  for (int k = 0; k < 3; ++k) EXPECT_LT(f["main"]["max_n"][k].as<double>(), 5.0);
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

double deflectionOf(const YAML::Node& c) { return c["pushes"][0]["steady_deflection_m"].as<double>(); }

TEST(CliCompliance, SensorAndEstimateSourcesFollowTheMassSpringDamper) {
  TempDir dir;
  const auto sensor = runArmdBinary("--config config/sim_compliance_sensor.yaml --log-dir " + dir / "sensor");
  ASSERT_EQ(sensor.exit_code, 0) << sensor.output;
  const YAML::Node s = summaryOf(dir / "sensor")["compliance"];
  ASSERT_EQ(s["pushes"].size(), 1u);
  const YAML::Node p = s["pushes"][0];
  EXPECT_LT(std::abs(p["deflection_error_pct"].as<double>()), 2.0);     // steady deflection vs F/k
  EXPECT_LT(std::abs(p["time_constant_error_pct"].as<double>()), 5.0);  // vs the model's slow pole
  EXPECT_NEAR(p["model_time_constant_s"].as<double>(), 9.95, 0.01);
  EXPECT_LT(p["residual_after_release_m"].as<double>(), 1e-3);          // back within 1 mm
  EXPECT_GT(p["release_window_s"].as<double>(), 60.0);

  const auto estimate = runArmdBinary("--config config/sim_compliance_estimate.yaml --log-dir " + dir / "estimate");
  ASSERT_EQ(estimate.exit_code, 0) << estimate.output;
  const YAML::Node e = summaryOf(dir / "estimate")["compliance"];
  EXPECT_EQ(e["source"].as<std::string>(), "estimate");
  EXPECT_LT(std::abs(deflectionOf(e) / deflectionOf(s) - 1.0), 0.10);  // within 10 % of the sensor's
  EXPECT_LT(e["no_push_drift_m"].as<double>(), 2e-3);                    // Section 5.3's drift
  EXPECT_GE(e["no_push_window_s"].as<double>(), 60.0);  // the 60 s before the push
}

TEST(CliCompliance, WallSettlesWithDefaultDampingAndChattersWithLittle) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_wall.yaml --log-dir " + dir / "default");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const YAML::Node w = summaryOf(dir / "default")["compliance"]["wall"];
  EXPECT_TRUE(w["contact"].as<bool>());
  EXPECT_LE(w["contact_losses"].as<int>(), 1);
  EXPECT_NEAR(w["settled_force_n"].as<double>(), w["expected_force_n"].as<double>(), 0.05 * 4.0);
  EXPECT_NEAR(w["expected_force_n"].as<double>(), 4.0, 1e-6);  // k x 2 cm
  const auto low = runArmdBinary("--config config/sim_wall.yaml --log-dir " + dir / "low" +
                                 " --set 'compliance.damping_ns_m=[85, 85, 85]'");  // zeta = 0.3
  ASSERT_EQ(low.exit_code, 0) << low.output;
  EXPECT_GE(summaryOf(dir / "low")["compliance"]["wall"]["contact_losses"].as<int>(), 3);
}

TEST(CliCompliance, MissingSensorReadingIsAHardwareFault) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_compliance_sensor.yaml --log-dir " + dir.path() +
                               " --set trajectory.phases.1.duration_s=10 --set 'sim.faults=[{type: fts_error, time_s: 20}]'");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("force/torque sensor gave no valid reading"), std::string::npos) << r.output;
}

TEST(CliCompliance, EstimationRunsAtOtherRates) {
  TempDir dir;
  const auto r = runArmdBinary("--config config/sim_estimate_stationary.yaml --log-dir " + dir.path() +
                               " --set run.rate_hz=1000 --set trajectory.phases.1.duration_s=60 --check");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("at 1000 Hz: 3 sections"), std::string::npos) << r.output;
  const auto slow = runArmdBinary("--config config/sim_train.yaml --set run.rate_hz=500 --set estimator.enabled=true --check");
  EXPECT_EQ(slow.exit_code, 0) << slow.output;
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

// CI runs tests in parallel on a 2-core VM that is not real-time: keep the deadline policy
// from stopping these functional tests (the policy itself is tested in RealtimeLoop tests).
const std::string kRelaxedDeadlines =
    " --set realtime.hard_limit_us=10000000 --set realtime.max_consecutive_misses=1000000";

std::string ctl(const std::string& socket, const std::string& command) {
  return runArmdBinary("ctl --socket " + socket + " " + command).output;
}

bool waitForSocket(const std::string& socket) {
  for (int i = 0; i < 200; ++i) {
    if (ctl(socket, "status").find("\"cycles\"") != std::string::npos) return true;  // running
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(CliRealtime, OperatorCommandsOnARunningDaemon) {
  TempDir dir;
  const std::string sock = dir / "armd.sock";
  const pid_t pid = startDaemon("--config config/sim_realtime.yaml --log-dir " + dir / "run" + " --set realtime.socket=" +
                                    sock + " --set trajectory.phases.2.duration_s=0" + kRelaxedDeadlines,
                                dir / "out.txt");
  ASSERT_TRUE(waitForSocket(sock)) << readFile(dir / "out.txt");
  struct stat st;
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  const std::string first = ctl(sock, "status");
  EXPECT_NE(first.find("\"mode\":\"train\""), std::string::npos) << first;
  EXPECT_NE(first.find("\"arm_mode\":\"plan_"), std::string::npos) << first;
  // Each reply is the control thread's mode machine's verdict, with its reason and the mode after it.
  EXPECT_EQ(ctl(sock, "hold"), "ok hold: braking to rest, then holding; adaptation off (mode hold)\n");
  EXPECT_EQ(ctl(sock, "hold"), "error: hold: already holding (mode hold)\n");
  EXPECT_EQ(ctl(sock, "recover"), "error: recover: no collision to recover from (mode hold)\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string held = ctl(sock, "status");
  EXPECT_NE(held.find("\"override\":true"), std::string::npos) << held;
  EXPECT_NE(held.find("\"mode\":\"test\""), std::string::npos) << held;
  EXPECT_NE(held.find("\"arm_mode\":\"hold\""), std::string::npos) << held;
  EXPECT_EQ(ctl(sock, "retrain").rfind("ok retrain: ", 0), 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string training = ctl(sock, "status");
  EXPECT_NE(training.find("\"adapting\":true"), std::string::npos) << training;
  EXPECT_EQ(ctl(sock, "estimate").rfind("ok estimate: ", 0), 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_NE(ctl(sock, "status").find("\"adapting\":false"), std::string::npos);
  const auto bad = runArmdBinary("ctl --socket " + sock + " 'launch missiles'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("error: unknown command 'launch missiles'"), std::string::npos) << bad.output;
  // The reply says what was written (issue 18), and status reports it.
  EXPECT_EQ(ctl(sock, "save-params").rfind("ok save-params: learned parameters at t = ", 0), 0u);
  EXPECT_NE(ctl(sock, "status").find("\"last_save\":{\"ok\":true"), std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_NO_THROW(YAML::LoadFile(dir / "run/learned_params.yaml"));
  // Somebody who is neither the socket's owner nor in its group is refused by the kernel.
  if (geteuid() == 0) {
    const pid_t child = fork();
    if (child == 0) {
      if (setgid(65534) != 0 || setuid(65534) != 0) _exit(10);
      std::string reply, error;
      const bool sent = sendCommand(sock, "stop", &reply, &error);
      _exit(sent ? 11 : (error.find("Permission denied") != std::string::npos ? 0 : 12));
    }
    EXPECT_EQ(waitExit(child), 0) << "an unprivileged user could use the socket";
  }
  EXPECT_EQ(ctl(sock, "stop"), "ok stop: ending the run at the next cycle (mode stopped)\n");
  EXPECT_EQ(waitExit(pid), 0) << readFile(dir / "out.txt");
  const YAML::Node s = summaryOf(dir / "run");
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "operator_stop");
  EXPECT_EQ(s["clock"].as<std::string>(), "realtime");
  EXPECT_GT(s["timing"]["wakeup_latency_us"]["samples"].as<double>(), 3000);
  EXPECT_FALSE(exists(sock));  // removed on exit
}

TEST(CliRealtime, SigtermStopsTheDaemonSafely) {
  TempDir dir;
  const std::string sock = dir / "armd.sock";
  const pid_t pid = startDaemon("--config config/sim_realtime.yaml --log-dir " + dir / "run" + " --set realtime.socket=" +
                                    sock + " --set trajectory.phases.2.duration_s=0" + kRelaxedDeadlines,
                                dir / "out.txt");
  ASSERT_TRUE(waitForSocket(sock)) << readFile(dir / "out.txt");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGTERM);
  EXPECT_EQ(waitExit(pid), 143) << readFile(dir / "out.txt");
  const YAML::Node s = summaryOf(dir / "run");
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "sigterm");
  EXPECT_GT(expectCompleteControlCsv(dir / "run/control.csv", s), 100);
  EXPECT_NO_THROW(YAML::LoadFile(dir / "run/learned_params.yaml"));
}

// Issue 27: a save-params waits for the logger (up to 3 s); a SIGTERM in that wait is acted
// on within the supervisor's tick, and the reply says the save is unconfirmed.
TEST(CliRealtime, SigtermDuringASaveParamsWaitStopsAtOnce) {
  TempDir dir;
  const std::string sock = dir / "armd.sock";
  // The slow logger: one drain a second, so a save-params waits up to a second.
  const pid_t pid = startDaemon("--config config/sim_realtime.yaml --log-dir " + dir / "run" + " --set realtime.socket=" +
                                    sock + " --set realtime.logger_period_ms=1000 --set trajectory.phases.2.duration_s=0" +
                                    kRelaxedDeadlines,
                                dir / "out.txt");
  ASSERT_TRUE(waitForSocket(sock)) << readFile(dir / "out.txt");
  // The first save is confirmed by a drain; the logger then sleeps a second, in which the
  // second one waits.
  ASSERT_EQ(ctl(sock, "save-params").rfind("ok save-params", 0), 0u);
  using Clock = std::chrono::steady_clock;
  std::string reply, error;
  Clock::time_point replied;
  std::thread client([&] {
    sendCommand(sock, "save-params", &reply, &error);
    replied = Clock::now();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const Clock::time_point signalled = Clock::now();
  kill(pid, SIGTERM);
  const int code = waitExit(pid);
  const double exit_s = std::chrono::duration<double>(Clock::now() - signalled).count();
  client.join();
  const double reply_s = std::chrono::duration<double>(replied - signalled).count();
  const std::string out = readFile(dir / "out.txt");
  EXPECT_EQ(code, 143) << out;
  EXPECT_EQ(reply.rfind("error: save-params not confirmed: armd is stopping (signal 15)", 0), 0u) << reply << error;
  // One tick is 20 ms; before, the reply and the stop waited for the logger's drain (~0.9 s
  // here). The bounds leave room for a loaded CI VM.
  EXPECT_LT(reply_s, 0.3) << reply;
  EXPECT_LT(exit_s, 0.8) << out;
  EXPECT_NE(out.find("outputs at zero volts"), std::string::npos) << out;
  const YAML::Node s = summaryOf(dir / "run");
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "sigterm");
  EXPECT_GT(expectCompleteControlCsv(dir / "run/control.csv", s), 100);
  EXPECT_NO_THROW(YAML::LoadFile(dir / "run/learned_params.yaml"));
}

TEST(CliRealtime, EnforcePolicyWithoutPrivilegesExitsThree) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to drop to an unprivileged user";
  TempDir dir;
  std::system(("chmod 777 " + dir.path()).c_str());
  test::writeFile(dir / "sim_realtime.yaml", test::shippedConfigText("config/sim_realtime.yaml"));  // bases merged in
  ASSERT_EQ(std::system(("cp '" + std::string(ARMD_BINARY) + "' '" + dir.path() + "' && chmod 755 '" + dir / "armd" +
                         "' && chmod 644 '" + dir / "sim_realtime.yaml" + "'")
                            .c_str()),
            0);
  const pid_t child = fork();
  if (child == 0) {
    if (setgid(65534) != 0 || setuid(65534) != 0) _exit(10);
    // Everything the unprivileged user runs is copied to the world-readable directory: the
    // checkout may sit where uid 65534 cannot enter (CI clones inside a 0700 directory).
    const std::string cmd = "cd '" + dir.path() + "' && exec ./armd --config sim_realtime.yaml --set "
                            "realtime.policy=enforce --set realtime.socket=" + dir / "s.sock" + " --log-dir " +
                            dir / "run" + " > " + dir / "out.txt" + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  EXPECT_EQ(waitExit(child), 3) << readFile(dir / "out.txt");
  const std::string out = readFile(dir / "out.txt");
  EXPECT_TRUE(out.find("RLIMIT_MEMLOCK") != std::string::npos || out.find("CAP_SYS_NICE") != std::string::npos) << out;
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

TEST(CliRealtime, DeadlinePolicyStopsSafely) {
  TempDir dir;
  // A 1 us hard limit: the first late wake-up is a safe stop (exit 4).
  const auto r = runArmdBinary("--config config/sim_realtime.yaml --log-dir " + dir.path() +
                               " --set realtime.socket=" + dir / "s.sock" +
                               " --set realtime.deadline_tolerance_us=1 --set realtime.hard_limit_us=1");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("deadline policy"), std::string::npos) << r.output;
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "deadline");
  EXPECT_GE(s["timing"]["deadline_misses"].as<int>(), 1);
  EXPECT_TRUE(exists(dir / "learned_params_at_fault.yaml"));
}

// The rows of fault_ring.csv: the header's columns by name, then the values.
struct FaultRing {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::string at(std::size_t row, const std::string& column) const {
    for (std::size_t c = 0; c < columns.size(); ++c)
      if (columns[c] == column) return rows[row][c];
    return "?";
  }
};

FaultRing readFaultRing(const std::string& path) {
  FaultRing ring;
  std::istringstream in(readFile(path));
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    return out;
  };
  std::string line;
  if (std::getline(in, line)) ring.columns = split(line);
  while (std::getline(in, line)) ring.rows.push_back(split(line));
  return ring;
}

// The acceptance check of issue 10: a stall of stall_s in the HAL read at t = 3 s is a
// deadline stop on that very cycle, on the real-time daemon and on the virtual clock; the
// outputs go to zero and the stall is in fault_ring.csv. On the real clock the samples carry
// the real time (issue 30): the stalled interval is the stall plus the machine's own
// lateness, up to real_slack_s.
void expectStallStop(const std::string& config, const std::string& extra, double stall_s = 0.03,
                     double real_slack_s = 0.0) {
  TempDir dir;
  char stall[64], stop[64];
  std::snprintf(stall, sizeof stall, "%.3f", stall_s);
  std::snprintf(stop, sizeof stop, real_slack_s > 0.0 ? "safety stop at t = %.1f" : "safety stop at t = %.3f s",
                3.0 + stall_s);
  const auto r = runArmdBinary("--config " + config + " --log-dir " + dir.path() +
                               " --set 'sim.faults=[{type: stall, time_s: 3, duration_s: " + stall + "}]'" + extra);
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(stop), std::string::npos) << r.output;  // the stalled sample
  EXPECT_NE(r.output.find("deadline policy: sample interval beyond one period plus realtime.hard_limit_us"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("outputs at zero volts"), std::string::npos) << r.output;
  const YAML::Node s = summaryOf(dir.path());
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "deadline");
  const FaultRing ring = readFaultRing(dir / "fault_ring.csv");
  ASSERT_EQ(ring.rows.size(), 6000u) << "2 s at 3 kHz";
  const std::size_t last = ring.rows.size() - 1;
  const double stalled_dt_s = stall_s + 1.0 / 3000;  // the stall
  EXPECT_GE(std::stod(ring.at(last, "dt1_s")), stalled_dt_s - 1e-9);
  EXPECT_LE(std::stod(ring.at(last, "dt1_s")), stalled_dt_s + 1e-9 + real_slack_s);
  EXPECT_GE(std::stod(ring.at(last, "t_s")), 3.0 + stall_s - 1e-3);
  EXPECT_LE(std::stod(ring.at(last, "t_s")), 3.0 + stall_s + 1e-3 + real_slack_s);
  EXPECT_EQ(ring.at(last, "output_written"), "0");  // nothing computed from it
  EXPECT_EQ(std::stoul(ring.at(last, "fault_flags")) & kFaultDeadline, kFaultDeadline);
  EXPECT_NEAR(std::stod(ring.at(last - 1, "dt1_s")), 1.0 / 3000, 1e-9 + real_slack_s);  // the cycle before: on time
  EXPECT_EQ(ring.at(last - 1, "output_written"), "1");
  EXPECT_TRUE(exists(dir / "learned_params_at_fault.yaml"));
}

TEST(CliRigTools, ZeroAndProbeNeedAConfigAndSayWhatTheyCannotDo) {
  EXPECT_EQ(runArmdBinary("zero").exit_code, 2);
  EXPECT_EQ(runArmdBinary("probe").exit_code, 2);
  const auto sim_zero = runArmdBinary("zero --config config/sim_train.yaml");
  EXPECT_EQ(sim_zero.exit_code, 0) << sim_zero.output;
  EXPECT_NE(sim_zero.output.find("no outputs to zero"), std::string::npos) << sim_zero.output;
  const auto sim_probe = runArmdBinary("probe --config config/sim_train.yaml --seconds 1");
  EXPECT_EQ(sim_probe.exit_code, 2) << sim_probe.output;
  EXPECT_NE(sim_probe.output.find("needs hal.backend: comedi"), std::string::npos) << sim_probe.output;
#ifdef ARMD_HAVE_COMEDI_BINARY
  if (!exists("/dev/comedi0")) {
    const auto rig_zero = runArmdBinary("zero --config config/train.yaml");
    EXPECT_EQ(rig_zero.exit_code, 3) << rig_zero.output;
    EXPECT_NE(rig_zero.output.find("/dev/comedi0"), std::string::npos) << rig_zero.output;
    // Issue 18: armd zero reads hal.comedi alone; an error elsewhere (before: exit 2, the
    // outputs left as they were) does not keep it from the board.
    for (const char* unrelated : {" --set params.save=/nonexistent/dir/p.yaml", " --set controller.bogus=1",
                                  " --set run.rate_hz=-5"}) {
      const auto z = runArmdBinary(std::string("zero --config config/train.yaml") + unrelated);
      EXPECT_EQ(z.exit_code, 3) << unrelated << "\n" << z.output;
      EXPECT_NE(z.output.find("/dev/comedi0"), std::string::npos) << z.output;
    }
    const auto bad_board = runArmdBinary("zero --config config/train.yaml --set hal.comedi.bogus=1");
    EXPECT_EQ(bad_board.exit_code, 2) << bad_board.output;  // hal.comedi itself is still checked
    EXPECT_NE(bad_board.output.find("hal.comedi.bogus: unknown key"), std::string::npos) << bad_board.output;
  }
#endif
}

TEST(CliDeadline, StallOnTheVirtualClockIsADeadlineStopWithTheStallInTheFlightRecorder) {
  expectStallStop("config/sim_train.yaml", "");
}

TEST(CliDeadline, StallOnTheRealTimeDaemonIsADeadlineStopWithTheStallInTheFlightRecorder) {
  // sim_realtime.yaml's limits except a 150 ms hard limit and a 300 ms stall: this VM is not
  // PREEMPT_RT, and under the sanitizer run with two tests at once a real wake-up came
  // 24.6 ms late before a 30 ms stall could (with a 20 ms limit; 2026-12-16). Its 10-minute
  // tails reached 69 and 102 ms under load (config/sim_realtime.yaml), and with a 100 ms
  // limit a 100.3 ms stall of the VM at t = 0.02 s stopped this run once in CI's ctest
  // (2026-12-21); this run lasts 3 s.
  TempDir sock;
  expectStallStop("config/sim_realtime.yaml",
                  " --set realtime.hard_limit_us=150000 --set realtime.socket=" + sock / "s.sock", 0.3, 0.05);
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

#ifdef ARMD_HAVE_COMEDI_BINARY
// Issue 27: the operator's own command, by hand, on a machine without the DAQ: exit 3 naming
// /dev/comedi0 at once, whatever the state of /run/armd (which only tools/armd.service
// creates; its absence is reported after the devices), as root or not, and nothing written:
// no log directory, no socket, no /run/armd.
TEST(CliRig, WithoutTheHardwareTrainExitsThreeNamingTheDeviceAndWritesNothing) {
  if (exists("/dev/comedi0")) GTEST_SKIP() << "a DAQ is here";
  const auto expectNoDevice = [](const test::ProcessResult& r, double seconds) {
    EXPECT_EQ(r.exit_code, 3) << r.output;
    EXPECT_LT(seconds, 1.0);
    EXPECT_NE(r.output.find("/dev/comedi0: No such file or directory"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("ni_pcimio"), std::string::npos) << r.output;  // says what to check
    EXPECT_EQ(r.output.find("realtime.socket"), std::string::npos) << r.output;
  };
  const bool had_run_dir = exists("/run/armd"), had_socket = exists("/run/armd/armd.sock");
  const std::string default_log_dir = sourcePath("logs/train");  // train.yaml's run.log_dir
  struct stat before {};
  const bool had_log_dir = ::stat(default_log_dir.c_str(), &before) == 0;
  for (const char* mode : {"", " --check"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = runArmdBinary(std::string("--config config/train.yaml") + mode);  // the README's command
    expectNoDevice(r, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  struct stat after {};
  EXPECT_EQ(::stat(default_log_dir.c_str(), &after) == 0, had_log_dir);
  if (had_log_dir) {
    EXPECT_TRUE(after.st_mtim.tv_sec == before.st_mtim.tv_sec && after.st_mtim.tv_nsec == before.st_mtim.tv_nsec)
        << "logs/train was written";
  }
  EXPECT_EQ(exists("/run/armd"), had_run_dir);
  EXPECT_EQ(exists("/run/armd/armd.sock"), had_socket);
  // The same with a log directory of the test's own, and (as root) as an unprivileged user,
  // from a world-readable copy of the binary and the configs.
  TempDir dir;
  auto t0 = std::chrono::steady_clock::now();
  expectNoDevice(runArmdBinary("--config config/train.yaml --log-dir " + dir / "run"),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_FALSE(exists(dir / "run"));
  if (geteuid() == 0) {
    ASSERT_EQ(std::system(("chmod 777 '" + dir.path() + "' && cp '" + std::string(ARMD_BINARY) + "' '" + dir.path() +
                           "' && cp -r '" + sourcePath("config") + "' '" + dir.path() + "' && chmod -R a+rX '" +
                           dir.path() + "'").c_str()),
              0);
    t0 = std::chrono::steady_clock::now();
    const pid_t child = fork();
    if (child == 0) {
      if (setgid(65534) != 0 || setuid(65534) != 0) _exit(10);
      const std::string cmd = "cd '" + dir.path() + "' && exec ./armd --config config/train.yaml > out.txt 2>&1";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    test::ProcessResult r;
    r.exit_code = waitExit(child);
    r.output = readFile(dir / "out.txt");
    expectNoDevice(r, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    EXPECT_FALSE(exists(dir / "logs"));
    EXPECT_EQ(exists("/run/armd"), had_run_dir);
  }
  // The production binary links the real comedilib.
  const int rc = std::system(("ldd '" + std::string(ARMD_BINARY) + "' | grep -q libcomedi").c_str());
  EXPECT_EQ(rc, 0);
}
#endif

// Issue 27: a missing socket directory, found once the devices are usable, is exit 2 with the
// command that makes it as the unit does (the simulated arm in real time stands in for the rig).
TEST(CliRig, AMissingSocketDirectoryIsReportedAfterTheDevicesWithTheCommandThatFixesIt) {
  TempDir dir;
  for (const char* mode : {" --check", ""}) {
    const auto r = runArmdBinary("--config config/sim_realtime.yaml --set realtime.socket=" + dir / "no/armd.sock" +
                                 " --log-dir " + dir / "run" + mode);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("realtime.socket: directory '" + dir / "no" + "' does not exist; create it: sudo install -d "
                            "-m 0750 -o "),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find(" -g armd " + dir / "no" + " (the unit's mode and group)"), std::string::npos) << r.output;
    EXPECT_FALSE(exists(dir / "run"));
    EXPECT_FALSE(exists(dir / "no"));
  }
}

// Issue 17: --config repeats; --check takes the same arguments; each composition error
// names its file (and line) and exits 2 with nothing written.
TEST(CliRig, ComposedConfigsCheckRunAndRefuseWithTheFileNamed) {
  TempDir dir;
  const std::string rig = "--config config/estimate.yaml --config config/plants/rig_like.yaml --set 'params.load=\"\"'";
  const auto check = runArmdBinary(rig + " --config config/experiments/estimate_pushes.yaml --check");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("configuration config/estimate.yaml + config/plants/rig_like.yaml + "
                              "config/experiments/estimate_pushes.yaml is valid"),
            std::string::npos)
      << check.output;
  test::writeFile(dir / "typo.yaml", "armd_config: 1\nsim:\n  seed: 2\n  sed: 3\n");
  test::writeFile(dir / "clash.yaml", "armd_config: 1\nsim:\n  friction: 5\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --config " + dir / "typo.yaml", dir / "typo.yaml:4: sim.sed: unknown key"},
      {" --config " + dir / "clash.yaml",
       dir / "clash.yaml:3: sim.friction: a single value here, but a map of keys in config/plants/rig_like.yaml:"},
      {" --config " + dir / "missing.yaml", dir / "missing.yaml"},
  };
  for (const auto& [extra, message] : cases) {
    for (const char* mode : {" --check", ""}) {
      const auto r = runArmdBinary(rig + extra + mode + " --log-dir " + dir / "run");
      EXPECT_EQ(r.exit_code, 2) << extra << mode << "\n" << r.output;
      EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
      EXPECT_FALSE(exists(dir / "run"));
    }
  }
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

TEST(Cli, VirtualClockRunsAreDeterministicForASeed) {
  TempDir dir;
  const std::string args = "--config config/sim_estimate_dynamic.yaml --set trajectory.phases.1.duration_s=20";
  ASSERT_EQ(runArmdBinary(args + " --log-dir " + dir / "a").exit_code, 0);
  ASSERT_EQ(runArmdBinary(args + " --log-dir " + dir / "b").exit_code, 0);
  ASSERT_EQ(runArmdBinary(args + " --set sim.seed=2 --log-dir " + dir / "c").exit_code, 0);
  EXPECT_EQ(readFile(dir / "a/control.csv"), readFile(dir / "b/control.csv"));
  EXPECT_EQ(readFile(dir / "a/learned_params.yaml"), readFile(dir / "b/learned_params.yaml"));
  EXPECT_NE(readFile(dir / "a/control.csv"), readFile(dir / "c/control.csv"));  // the noise comes from the seed
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

TEST(Cli, PlansThatWouldJumpOrLeaveTheLimitsAreRejected) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--set trajectory.phases.2.target_rad=[-0.5,-3.14159]", "holds a target away from where the previous phase ends"},
      {"--set 'trajectory.phases.1.joint1=[{amplitude_rad: 2.0, frequency_hz: 0.1}]'", "within 0.01 rad of (or beyond) its soft limit"},
      {"--set 'trajectory.phases.1.joint2=[{amplitude_rad: 0.5, frequency_hz: 2.0}]'", "beyond safety.max_speed_rad_s"},
      {"--set trajectory.phases.1.duration_s=601", "ends with desired velocity"},
  };
  for (const auto& [args, expect] : cases) {
    const auto r = runArmdBinary("--config config/sim_train.yaml --check " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(expect), std::string::npos) << args << "\n" << r.output;
  }
  const auto rig = runArmdBinary("--config config/sim_estimate_stationary.yaml --set hal.backend=comedi --check");
  EXPECT_EQ(rig.exit_code, 2);
  EXPECT_NE(rig.output.find("'sim_truth' exists only in simulation"), std::string::npos) << rig.output;
}

}  // namespace
}  // namespace armd
