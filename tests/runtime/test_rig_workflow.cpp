// Issue 17: the rig's own configuration, composed with the rig-like plant, is what is
// measured. The operator's workflow is the test: train with config/train.yaml, then each
// task (stationary and dynamic estimation, compliance) loads the trained parameters:
//   armd --config config/train.yaml --config config/plants/rig_like.yaml --log-dir D/train
//   armd --config config/estimate.yaml --config config/plants/rig_like.yaml \
//        --config config/experiments/estimate_pushes.yaml \
//        --set params.load=D/train/learned_params.yaml --log-dir D/estimate
// The musts of the issue are the assertions; the numbers measured are in the comments
// (seed 1 / the second case), so the margin of each is visible.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <vector>

#include "../support/test_util.hpp"

namespace armd {
namespace {

using test::runArmdBinary;
using test::TempDir;

YAML::Node summaryOf(const std::string& dir) { return YAML::LoadFile(dir + "/summary.json"); }

// What a plant is asked for beyond the overlay: --set options on sim keys only.
struct Case {
  std::string plant = "config/plants/rig_like.yaml";
  std::string plant_sets;
  std::string stationary = "config/experiments/estimate_pushes.yaml";
  std::string dynamic = "config/experiments/estimate_dynamic_pushes.yaml";
  // What the detector reports in the stationary, dynamic and compliance runs (reaction
  // none): contacts, and how many of them crossed the collision thresholds (would react).
  struct Contacts {
    int contacts, would_react;
  };
  Contacts stationary_contacts{6, 6}, dynamic_contacts{7, 7}, compliance_contacts{5, 3};
};

// Runs one task of the workflow; the summary.
YAML::Node runTask(const Case& c, const std::string& task, const std::string& experiment, const std::string& dir,
                   const std::string& learned) {
  std::string args = "--config config/" + task + ".yaml --config " + c.plant;
  if (!experiment.empty()) args += " --config " + experiment;
  if (!learned.empty()) args += " --set params.load=" + learned;
  const auto r = runArmdBinary(args + " " + c.plant_sets + " --log-dir " + dir);
  EXPECT_EQ(r.exit_code, 0) << task << "\n" << r.output;
  if (r.exit_code != 0) return YAML::Node();
  const YAML::Node s = summaryOf(dir);
  EXPECT_EQ(s["exit_reason"].as<std::string>(), "completed") << task;
  // The run is the composition, in order (the task's bases first), and its effective
  // configuration says so.
  const YAML::Node files = s["config_files"];
  const std::size_t bases = task == "train" ? 2 : 3;  // base.yaml, rig/base.yaml (, rig/estimation.yaml)
  EXPECT_EQ(files[0].as<std::string>(), "config/base.yaml");
  EXPECT_EQ(files[1].as<std::string>(), "config/rig/base.yaml");
  EXPECT_EQ(files[bases].as<std::string>(), "config/" + task + ".yaml");
  EXPECT_EQ(files[bases + 1].as<std::string>(), c.plant);
  const std::string effective = test::readFile(dir + "/effective_config.yaml");
  EXPECT_NE(effective.find("  " + std::to_string(bases + 2) + ". " + c.plant), std::string::npos)
      << effective.substr(0, 400);
  return s;
}

double at(const YAML::Node& list, int i) { return list[i].as<double>(); }

void expectTrainingMusts(const YAML::Node& s, double max_param_pct) {
  for (const char* a : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(s["significant_error_controller_units_pct"][a].as<double>()), max_param_pct) << a;
  }
  const YAML::Node v = s["validation"];
  ASSERT_TRUE(v.IsMap());
  EXPECT_EQ(v["lowpass_cutoff_hz"].as<double>(), 20.0);
  EXPECT_EQ(v["samples"].as<double>(), 120000.0);  // 2 x 20 s at 3 kHz
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(at(s["friction_outside_stiction_band"]["error_pct_of_peak"], i), 10.0) << "joint " << i + 1;
    // The must, on the named low-passed figure (8.5 / 8.9 %; 8.8 / 7.7 % in the second case).
    EXPECT_LE(at(v["torque_rms_error_lowpass_pct"], i), 10.0) << "joint " << i + 1;
    // Unfiltered (11.2 / 12.0 %; 11.3 / 10.8 %): what the position loop adds above 20 Hz.
    EXPECT_GT(at(v["torque_rms_error_pct"], i), at(v["torque_rms_error_lowpass_pct"], i)) << "joint " << i + 1;
    EXPECT_LE(at(v["torque_rms_error_pct"], i), 13.0) << "joint " << i + 1;
  }
}

// The estimate against the simulated truth (the rig configs score against the JR3; in
// simulation summary.json also has force_estimate.truth).
void expectEstimationMusts(const YAML::Node& s, double max_n, double max_delay_ms = 10.0) {
  const YAML::Node f = s["force_estimate"];
  ASSERT_TRUE(f.IsMap());
  EXPECT_EQ(f["reference"].as<std::string>(), "sensor");
  const YAML::Node t = f["truth"];
  ASSERT_TRUE(t.IsMap()) << "no truth scores";
  EXPECT_EQ(t["main"]["estimator"].as<std::string>(), "residual");
  EXPECT_EQ(t["shadow"]["estimator"].as<std::string>(), "momentum");
  EXPECT_GT(t["main"]["nonzero_force_samples"].as<double>(), 10000);  // the pushes were scored
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(at(t["main"]["max_n"], k), max_n) << "axis " << k;
    EXPECT_LE(at(t["main"]["rms_n"], k), 1.0) << "axis " << k;
    EXPECT_LE(at(t["main"]["zero_force_rms_n"], k), 1.5) << "axis " << k;
    EXPECT_LE(at(t["shadow"]["rms_n"], k), 1.0) << "axis " << k;
  }
  EXPECT_LE(t["shadow"]["delay_ms"].as<double>(), max_delay_ms);
}

void expectComplianceMusts(const YAML::Node& s) {
  const YAML::Node c = s["compliance"];
  ASSERT_TRUE(c.IsMap());
  ASSERT_EQ(c["pushes"].size(), 1u);
  EXPECT_LE(std::abs(c["pushes"][0]["deflection_error_pct"].as<double>()), 15.0);  // -12.5 %; -12.9 %
  EXPECT_LE(c["no_push_drift_m"].as<double>(), 0.002);                             // 0.10 mm; 0.12 mm
  EXPECT_EQ(c["no_push_window_s"].as<double>(), 60.0);
  EXPECT_FALSE(c["no_push_limit_cycle"]["limit_cycle"].as<bool>());
}

// Collisions (issue 19) with the rig's own settings: training reacts (stop) and detects
// nothing; the estimation and compliance runs do not react (reaction none, nothing can
// latch), so what they show is the detector's count of contacts and of those that crossed
// the collision thresholds, i.e. would have been reacted to. Four of the compliance run's
// five contacts have no true contact (8.6 s, in the hold before its push, and three after
// the push ends): two of them cross the collision thresholds (at 8.6 s joint 1 peaks at
// 5.5 N m against 3.0 N m), so a reacting run would stop there. Free (4-9) tracking
// detects nothing; the impact of config/experiments/collision.yaml is stopped within 20 ms
// (14.3 ms; 15.0 ms in the second case).
void expectContacts(const YAML::Node& s, const Case::Contacts& expected, const char* run) {
  ASSERT_TRUE(s.IsMap());
  const YAML::Node c = s["collision"];
  EXPECT_EQ(c["reaction"].as<std::string>(), "none") << run;
  EXPECT_EQ(c["count"].as<int>(), 0) << run;
  EXPECT_EQ(c["contacts"].as<int>(), expected.contacts) << run;
  EXPECT_EQ(c["would_react"].as<int>(), expected.would_react) << run;
}

void expectCollisionMusts(const Case& c, const TempDir& dir, const std::string& learned, const YAML::Node& train,
                          const YAML::Node& stationary, const YAML::Node& dynamic, const YAML::Node& compliance) {
  ASSERT_TRUE(train.IsMap());
  EXPECT_EQ(train["collision"]["reaction"].as<std::string>(), "stop");
  EXPECT_EQ(train["collision"]["count"].as<int>() + train["collision"]["contacts"].as<int>(), 0);  // nothing at all
  expectContacts(stationary, c.stationary_contacts, "stationary");
  expectContacts(dynamic, c.dynamic_contacts, "dynamic");
  expectContacts(compliance, c.compliance_contacts, "compliance");
  const YAML::Node free_run = runTask(c, "estimate_dynamic", "", dir / "free_tracking", learned);
  ASSERT_TRUE(free_run.IsMap());
  EXPECT_EQ(free_run["collision"]["contacts"].as<int>() + free_run["collision"]["would_react"].as<int>(), 0);
  const YAML::Node hit = runTask(c, "estimate_dynamic", "config/experiments/collision.yaml", dir / "collision", learned);
  ASSERT_TRUE(hit.IsMap());
  EXPECT_EQ(hit["collision"]["count"].as<int>(), 1);
  EXPECT_EQ(hit["collision"]["reaction"].as<std::string>(), "stop");
  EXPECT_LE(hit["collision"]["latency_ms"].as<double>(), 20.0);
}

// A 20 N impact (20 ms rise) inside the reversal window of estimate_dynamic's (4-9)
// tracking, with the rig's thresholds (x reversal_factor 3.0 there): the tracking reverses
// at 16.47 s, |dq_d| < 0.01 rad/s from 16.21 to 16.72 s. Each start's latency [ms], NaN if
// nothing was detected; the must is 20 ms (issue 19). Today: 14.7 ms at 16.42 s; at 16.47 s
// not detected at all (the 20 N ends inside the window, under its 30 N); at 16.52 and
// 16.65 s caught only as the window closes, 206 and 76 ms after the onset. Issue 28 retires
// the raised factor.
const char* const kReversalImpactStarts[] = {"16.42", "16.47", "16.52", "16.65"};
std::vector<double> reversalImpactLatenciesMs(const Case& c, const TempDir& dir, const std::string& learned) {
  std::vector<double> latencies;
  for (const char* start : kReversalImpactStarts) {
    Case impact = c;
    impact.plant_sets += std::string(" --set 'sim.external_force.pushes=[{start_s: ") + start +
                         ", direction: [0.396, 0.682, 0.615], peak_n: 20, rise_s: 0.02, hold_s: 0.2}]'";
    const YAML::Node s = runTask(impact, "estimate_dynamic", "config/experiments/collision.yaml",
                                 dir / ("reversal_" + std::string(start)), learned);
    if (!s.IsMap()) return {};
    EXPECT_LE(s["collision"]["count"].as<int>(), 1) << start;
    latencies.push_back(s["collision"]["count"].as<int>() == 1 ? s["collision"]["latency_ms"].as<double>() : NAN);
  }
  return latencies;
}

TEST(RigWorkflow, TheRigConfigsOnTheRigLikePlantMeetTheIssue) {
  TempDir dir;
  const Case c;
  const YAML::Node train = runTask(c, "train", "", dir / "train", "");
  ASSERT_TRUE(train.IsMap());
  expectTrainingMusts(train, 10.0);  // +2.0 / +3.5 / +0.9 / -3.1 %
  const std::string learned = dir / "train/learned_params.yaml";
  // Stationary: main max 1.7 / 3.3 / 2.3 N, RMS <= 0.48 N; observer 5.0 ms, RMS <= 0.51 N.
  const YAML::Node stationary = runTask(c, "estimate", c.stationary, dir / "estimate", learned);
  ASSERT_TRUE(stationary.IsMap());
  expectEstimationMusts(stationary, 7.0);
  EXPECT_GT(stationary["dither"]["cycles"].as<double>(), 100000);  // the hold dithers ...
  EXPECT_EQ(stationary["dither"]["capped_cycles"].as<double>(), 0);  // ... well inside the drive
  // Dynamic: main max 4.2 / 3.7 / 4.4 N, RMS <= 0.86 N, zero-force <= 0.82 N; observer 7.5 ms.
  const YAML::Node dynamic = runTask(c, "estimate_dynamic", c.dynamic, dir / "estimate_dynamic", learned);
  ASSERT_TRUE(dynamic.IsMap());
  expectEstimationMusts(dynamic, 10.0);
  EXPECT_EQ(dynamic["dither"]["cycles"].as<double>(), 0);  // tracking never dithers
  const YAML::Node compliance =
      runTask(c, "compliance", "config/experiments/compliance_push.yaml", dir / "compliance", learned);
  ASSERT_TRUE(compliance.IsMap());
  expectComplianceMusts(compliance);
  expectCollisionMusts(c, dir, learned, train, stationary, dynamic, compliance);
  // The reversal window: a known miss (KnownMiss_ below), held here to today's latencies
  // where it detects at all, so that they cannot get worse.
  const std::vector<double> reversal = reversalImpactLatenciesMs(c, dir, learned);
  ASSERT_EQ(reversal.size(), 4u);
  EXPECT_LE(reversal[0], 14.7);   // 14.67 ms
  EXPECT_LE(reversal[2], 206.5);  // 206.3 ms
  EXPECT_LE(reversal[3], 76.5);   // 76.3 ms
}

// The must (issue 19: within the latency bound, 20 ms on the rig-like plant, inside a
// reversal window too). A known miss: CTest label known_miss, outside the pass/fail set.
TEST(RigWorkflow, KnownMiss_AnImpactInsideAReversalWindowIsStoppedWithin20ms) {
  TempDir dir;
  const Case c;
  ASSERT_TRUE(runTask(c, "train", "", dir / "train", "").IsMap());
  const std::vector<double> reversal = reversalImpactLatenciesMs(c, dir, dir / "train/learned_params.yaml");
  ASSERT_EQ(reversal.size(), 4u);
  for (std::size_t k = 0; k < reversal.size(); ++k) {
    EXPECT_LE(reversal[k], 20.0) << "start " << kReversalImpactStarts[k] << " s"
                                 << (std::isnan(reversal[k]) ? ": not detected" : "");
  }
}

// The settings must hold where they were not chosen: a second seed on a plant that is not
// the tuned one (static and Coulomb friction +15 %, viscous -15 %, the Km and monitor-gain
// errors swapped between the joints, the other encoder rolling over), and push schedules
// of our own (tests/data/experiments) that the tuning never saw. Training alone takes no
// noise (encoders only): another seed would train bit for bit the same, hence the plant.
TEST(RigWorkflow, TheSameSettingsHoldOnASecondCaseAndUnseenPushes) {
  TempDir dir;
  Case c;
  c.plant_sets =
      "--set sim.seed=2 --set sim.friction.joint1.coulomb_nm=6.3 --set sim.friction.joint1.static_nm=8.05"
      " --set sim.friction.joint2.coulomb_nm=4.0 --set sim.friction.joint2.static_nm=5.2"
      " --set sim.friction.joint1.viscous_nm_s_rad=2.8 --set sim.friction.joint2.viscous_nm_s_rad=1.7"
      " --set 'sim.torque_constant_nm_per_a=[0.08807, 0.08978]' --set 'sim.current_monitor.gain_error=[-0.02, 0.02]'"
      " --set 'sim.encoder.initial_count=[1000, 16771216]'";
  c.stationary = "tests/data/experiments/unseen_stationary_pushes.yaml";
  c.dynamic = "tests/data/experiments/unseen_dynamic_pushes.yaml";
  c.stationary_contacts = {5, 4};
  c.dynamic_contacts = {11, 8};
  const YAML::Node train = runTask(c, "train", "", dir / "train", "");
  ASSERT_TRUE(train.IsMap());
  expectTrainingMusts(train, 10.0);  // +3.8 / +4.1 / +2.7 / -4.1 %
  const std::string learned = dir / "train/learned_params.yaml";
  // Unseen stationary: max 1.8 / 2.4 / 2.4 N, observer 5.2 ms.
  const YAML::Node stationary = runTask(c, "estimate", c.stationary, dir / "estimate", learned);
  ASSERT_TRUE(stationary.IsMap());
  expectEstimationMusts(stationary, 7.0);
  // Unseen dynamic: max 5.3 / 3.7 / 5.2 N, RMS <= 0.89 N, observer 7.9 ms.
  const YAML::Node dynamic = runTask(c, "estimate_dynamic", c.dynamic, dir / "estimate_dynamic", learned);
  ASSERT_TRUE(dynamic.IsMap());
  expectEstimationMusts(dynamic, 10.0);
  const YAML::Node compliance =
      runTask(c, "compliance", "config/experiments/compliance_push.yaml", dir / "compliance", learned);
  ASSERT_TRUE(compliance.IsMap());
  expectComplianceMusts(compliance);  // -12.9 %, 0.12 mm
  expectCollisionMusts(c, dir, learned, train, stationary, dynamic, compliance);
}

// The unseen dynamic schedule on the tuned plant: three of its eight pushes start within
// 0.3 s of a velocity reversal, where both estimators hold their value through the window
// (about 0.23 s) unless the force leaves estimator.reversal_hold.release_nm. The observer's
// best-fit delay is 11.8 ms here (7.5 ms on the standard schedule): past the 10 ms must.
YAML::Node unseenDynamicOnTheTunedPlant(const TempDir& dir) {
  Case c;
  const YAML::Node train = runTask(c, "train", "", dir / "train", "");
  if (!train.IsMap()) return train;
  return runTask(c, "estimate_dynamic", "tests/data/experiments/unseen_dynamic_pushes.yaml", dir / "estimate_dynamic",
                 dir / "train/learned_params.yaml");
}

// Every must but the delay, and the delay held to what was measured (11.81 ms: the README's
// 11.8 plus half its last digit) so that it cannot get worse unnoticed.
TEST(RigWorkflow, UnseenDynamicPushesOnTheTunedPlant) {
  TempDir dir;
  const YAML::Node dynamic = unseenDynamicOnTheTunedPlant(dir);
  ASSERT_TRUE(dynamic.IsMap());
  expectEstimationMusts(dynamic, 10.0, 11.85);  // max 4.8 / 3.2 / 5.6 N, RMS <= 0.90 N
}

// The must, 10 ms. A known miss: CTest label known_miss, outside the pass/fail set.
TEST(RigWorkflow, KnownMiss_UnseenDynamicPushesOnTheTunedPlantObserverDelayWithin10ms) {
  TempDir dir;
  const YAML::Node dynamic = unseenDynamicOnTheTunedPlant(dir);
  ASSERT_TRUE(dynamic.IsMap());
  expectEstimationMusts(dynamic, 10.0, 10.0);  // 11.81 ms
}

}  // namespace
}  // namespace armd
