// Friction near zero velocity (issue 28, docs/friction.md), as the operator runs it:
//   armd --config config/identify_friction.yaml --config PLANT --log-dir D/idf
//   armd identify D/idf --presliding                     # writes D/idf/friction.yaml
//   armd --config config/train.yaml --config PLANT --config D/idf/friction.yaml --log-dir D/train
//   armd --config config/estimate_dynamic.yaml --config PLANT ... --set params.load=D/train/learned_params.yaml
// On the LuGre plant (config/plants/rig_like_lugre.yaml, presliding) the identification
// resolves a presliding distance, and the rig's own configs then meet the issue's lines
// with the reversal hold out of the way (it is off for joints whose friction follows the
// path). On the rig-like Stribeck plant (no presliding) it resolves none, and the workflow
// is today's. The identification's last phase calibrates the estimate's torque scale
// against the JR3 (issue 28 item 6, FrictionWorkflow.TheTorqueScale*, below). Each number in
// a comment is this test's own run.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "../support/test_util.hpp"

namespace armd {
namespace {

using test::runArmdBinary;
using test::TempDir;

YAML::Node run(const std::string& args, const std::string& dir) {
  const auto r = runArmdBinary(args + " --log-dir " + dir);
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
  if (r.exit_code != 0) return YAML::Node();
  return YAML::LoadFile(dir + "/summary.json");
}

// The identification run and `armd identify --presliding`; the overlay it wrote. plant: a
// plant config file, or "--config FILE --set ..." for a case of our own.
YAML::Node identifyFriction(const std::string& plant, const TempDir& dir) {
  if (!run("--config config/identify_friction.yaml --config " + plant, dir / "idf").IsMap()) return YAML::Node();
  const auto id = runArmdBinary("identify " + dir / "idf" + " --presliding");
  EXPECT_EQ(id.exit_code, 0) << id.output;
  EXPECT_NE(id.output.find("presliding distance x_p"), std::string::npos) << id.output;
  return YAML::LoadFile(dir / "idf/friction.yaml");
}

double at(const YAML::Node& list, int i) { return list[i].as<double>(); }

// Each joint's identified presliding distance resolved, between a fifth and twice the plant's
// f_c / sigma_0 order (1e-4 rad).
void expectPreslidingResolved(const YAML::Node& friction) {
  ASSERT_TRUE(friction.IsMap());
  const YAML::Node hinge = friction["controller"]["hinge"];
  for (int i = 0; i < 2; ++i) {
    EXPECT_GE(at(hinge["presliding_rad"], i), 2e-5) << "joint " << i + 1;
    EXPECT_LE(at(hinge["presliding_rad"], i), 2e-4) << "joint " << i + 1;
  }
  EXPECT_EQ(hinge["feedforward"].as<std::string>(), "desired");
}

// The training with the identification's overlay: it completes, a1 / a3 / a8 / a9 within 10 %.
YAML::Node trainWithIdentifiedFriction(const std::string& plant, const TempDir& dir) {
  const YAML::Node train =
      run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train");
  if (!train.IsMap()) return train;
  EXPECT_EQ(train["exit_reason"].as<std::string>(), "completed");
  for (const char* a : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(train["significant_error_controller_units_pct"][a].as<double>()), 10.0) << a;
  }
  return train;
}

// Issue 28's estimation musts on one run, both estimators against the simulated truth.
void expectEstimationMusts(const YAML::Node& summary, double max_n, double rms_n, const char* what) {
  ASSERT_TRUE(summary.IsMap()) << what;
  const YAML::Node t = summary["force_estimate"]["truth"];
  ASSERT_TRUE(t.IsMap()) << what;
  for (const char* e : {"main", "shadow"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(at(t[e]["max_n"], k), max_n) << what << " " << e << " axis " << k;
      EXPECT_LE(at(t[e]["rms_n"], k), rms_n) << what << " " << e << " axis " << k;
    }
  }
  EXPECT_LE(t["shadow"]["delay_ms"].as<double>(), 10.0) << what;
  EXPECT_EQ(summary["collision"]["count"].as<int>(), 0) << what;  // no false collision
}

// A 20 N impact (20 ms rise) against the motion, starting 50 ms before, at, 50 ms and 180 ms
// after the (4-9) reversal at 16.47 s of config/estimate_dynamic.yaml: the rig's collision
// settings (config/rig/estimation.yaml: reversal_factor 3.0, which no longer applies to a
// joint that follows the path) stop each within 20 ms. Returns the latencies [ms], NaN
// where nothing was detected.
std::vector<double> reversalImpactLatenciesMs(const std::string& plant, const TempDir& dir, const std::string& learned) {
  std::vector<double> latencies;
  for (const char* start : {"16.42", "16.47", "16.52", "16.65"}) {
    const YAML::Node s = run("--config config/estimate_dynamic.yaml --config " + plant +
                                 " --config config/experiments/collision.yaml" + learned +
                                 " --set 'sim.external_force.pushes=[{start_s: " + start +
                                 ", direction: [0.396, 0.682, 0.615], peak_n: 20, rise_s: 0.02, hold_s: 0.2}]'",
                             dir / ("impact_" + std::string(start)));
    if (!s.IsMap()) return {};
    EXPECT_LE(s["collision"]["count"].as<int>(), 1) << start;
    latencies.push_back(s["collision"]["count"].as<int>() == 1 ? s["collision"]["latency_ms"].as<double>() : NAN);
  }
  return latencies;
}

// A 20 N push (20 ms rise, against the motion) starting at start_s in the dynamic task,
// logged at the cycle rate: the time from its onset until each estimator's force along the
// push reaches 80 % of it (16 N) [ms], NaN if it never does within 0.5 s. {main, observer}.
std::pair<double, double> msTo80PercentOfAPush(const std::string& plant, const TempDir& dir, const std::string& learned,
                                               const std::string& start_s) {
  const std::string out = dir / ("push_" + start_s);
  const YAML::Node s = run("--config config/estimate_dynamic.yaml --config " + plant + learned +
                               " --set run.max_duration_s=18 --set run.control_log_rate_hz=3000"
                               " --set 'sim.external_force.pushes=[{start_s: " + start_s +
                               ", direction: [0.396, 0.682, 0.615], peak_n: 20, rise_s: 0.02, hold_s: 0.5}]'",
                           out);
  if (!s.IsMap()) return {NAN, NAN};
  const double norm = std::sqrt(0.396 * 0.396 + 0.682 * 0.682 + 0.615 * 0.615);
  const double u[3] = {0.396 / norm, 0.682 / norm, 0.615 / norm};
  std::ifstream csv(out + "/control.csv");
  std::string line;
  std::vector<std::string> header;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    for (std::string name; std::getline(ss, name, ',');) header.push_back(name);
    break;
  }
  const auto column = [&](const std::string& name) {
    for (std::size_t k = 0; k < header.size(); ++k) {
      if (header[k] == name) return static_cast<int>(k);
    }
    ADD_FAILURE() << "no column " << name;
    return 0;
  };
  const int t_col = column("t_s");
  int cols[2][3];
  for (int e = 0; e < 2; ++e) {
    for (int a = 0; a < 3; ++a) {
      cols[e][a] = column(std::string(e == 0 ? "f_main_" : "f_shadow_") + "xyz"[a] + "_n");
    }
  }
  const double t0 = std::stod(start_s);
  double ms[2] = {NAN, NAN};
  std::vector<double> row;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    row.clear();
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
    if (row.size() != header.size()) continue;
    const double t = row[t_col];
    if (t < t0 || t > t0 + 0.5) continue;
    for (int e = 0; e < 2; ++e) {
      const double along = u[0] * row[cols[e][0]] + u[1] * row[cols[e][1]] + u[2] * row[cols[e][2]];
      if (std::isnan(ms[e]) && along >= 16.0) ms[e] = 1000.0 * (t - t0);
    }
  }
  return {ms[0], ms[1]};
}

// Today's velocity-only network on the same LuGre run (train.yaml + rig_like_lugre.yaml,
// collision.reaction none so that a false contact at 600.5 s does not end it before
// validation): validation.reversal_window 2.59 / 1.11 N m (main at 8617f98's successor).
constexpr double kTodayReversalWindowNm[2] = {2.59, 1.11};

TEST(FrictionWorkflow, OnTheLugrePlantTheIdentifiedModelMeetsTheIssue) {
  TempDir dir;
  const std::string plant = "config/plants/rig_like_lugre.yaml";
  expectPreslidingResolved(identifyFriction(plant, dir));  // f_c / sigma_0 1e-4 rad; identified 5e-5 / 1e-4

  // Training: a1 / a3 / a8 / a9 -5.8 / +2.0 / -2.4 / -6.9 % (today a9 -23.8 %); friction over
  // the whole visited range 8.8 / 12.0 % of peak (today 82.6 / 89.1 %); the reversal window
  // 0.66 / 0.34 N m; validation unfiltered 7.3 / 12.5 % (today 12.5 / 21.1 %).
  const YAML::Node train = trainWithIdentifiedFriction(plant, dir);
  ASSERT_TRUE(train.IsMap());
  const YAML::Node v = train["validation"];
  ASSERT_TRUE(v.IsMap());
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(at(train["friction_error_pct_of_peak"], i), 25.0) << "joint " << i + 1;
    EXPECT_LE(at(v["reversal_window"]["torque_rms_error_nm"], i), 0.5 * kTodayReversalWindowNm[i]) << "joint " << i + 1;
  }
  EXPECT_LE(at(v["torque_rms_error_pct"], 0), 10.0);
  EXPECT_LE(at(v["torque_rms_error_pct"], 1), 13.0);  // 12.5 %: a known miss of the 10 % (below)
  EXPECT_EQ(train["collision"]["count"].as<int>() + train["collision"]["contacts"].as<int>(), 0);

  // Dynamic estimation, the reversal hold off for both joints (they follow the path): main
  // max 2.6 / 3.9 / 3.0 N, RMS 0.71 / 0.72 / 0.62 N; observer max 1.9 / 2.5 / 2.5 N, RMS
  // 0.67 / 0.65 / 0.57 N, delay 8.0 ms. Today's velocity-only model on the same run: main
  // max 6.9 / 9.7 / 10.6 N, RMS 1.41 / 2.04 / 2.01 N with the hold; 18.3 / 23.8 / 24.9 N,
  // RMS 1.65 / 2.64 / 2.50 N without it (docs/friction.md).
  const std::string learned = " --set params.load=" + dir / "train/learned_params.yaml";
  const YAML::Node dynamic = run("--config config/estimate_dynamic.yaml --config " + plant +
                                     " --config config/experiments/estimate_dynamic_pushes.yaml" + learned,
                                 dir / "dynamic");
  ASSERT_TRUE(dynamic.IsMap());
  const YAML::Node t = dynamic["force_estimate"]["truth"];
  ASSERT_TRUE(t.IsMap());
  for (const char* e : {"main", "shadow"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(at(t[e]["max_n"], k), 10.0) << e << " axis " << k;
      EXPECT_LE(at(t[e]["rms_n"], k), 0.8) << e << " axis " << k;
    }
  }
  EXPECT_LE(t["shadow"]["delay_ms"].as<double>(), 10.0);
  EXPECT_EQ(dynamic["collision"]["count"].as<int>(), 0);

  // Compliance on the estimate: drift 0.007 mm in 60 s; deflection -12.8 % of F/k (the must
  // is +-8 %: a known miss, as on the Stribeck plant's -12.5 %).
  const YAML::Node compliance = run("--config config/compliance.yaml --config " + plant +
                                        " --config config/experiments/compliance_push.yaml" + learned,
                                    dir / "compliance");
  ASSERT_TRUE(compliance.IsMap());
  const YAML::Node c = compliance["compliance"];
  EXPECT_LE(c["no_push_drift_m"].as<double>(), 0.002);
  EXPECT_LE(std::abs(c["pushes"][0]["deflection_error_pct"].as<double>()), 15.0);
  EXPECT_EQ(compliance["collision"]["count"].as<int>(), 0);

  // Stationary, without the dither (it leaves out joints that follow the path; here both):
  // main max 1.85 / 3.17 / 2.47 N, RMS 0.29 / 0.51 / 0.39 N; observer RMS <= 0.47 N, delay
  // 7.5 ms. With the dither forced on (before it left these joints out) 1.92 / 3.13 / 2.57 N,
  // RMS 0.30 / 0.50 / 0.40 N, 7.6 ms, and capped on 72,566 of its 134,901 cycles.
  const YAML::Node stationary = run("--config config/estimate.yaml --config " + plant +
                                        " --config config/experiments/estimate_pushes.yaml" + learned,
                                    dir / "stationary");
  expectEstimationMusts(stationary, 7.0, 0.8, "stationary");
  EXPECT_EQ(stationary["dither"]["cycles"].as<double>(), 0);

  // Impacts inside the reversal window: 14.3 / 13.0 / 14.3 / 15.0 ms (the reversal factor
  // 1.5 for these joints: 18.0 / 17.0 / 18.0 / 17.0 ms; 3.0: not detected twice, 206 and
  // 76 ms).
  const std::vector<double> impacts = reversalImpactLatenciesMs(plant, dir, learned);
  ASSERT_EQ(impacts.size(), 4u);
  for (double ms : impacts) EXPECT_LE(ms, 20.0);  // NaN fails too

  // A 20 N push starting 50 ms before and 50 ms after that reversal: the observer reaches
  // 80 % in 25.7 / 26.0 ms, the main estimator in 40.3 / 40.0 ms, as far from any reversal
  // (39.3 ms at 11.47 s): its 20 Hz elliptic filter. The 30 ms line for the main estimator
  // is a known miss (below), held here at 45 ms.
  for (const char* start : {"16.42", "16.52"}) {
    const auto [main_ms, observer_ms] = msTo80PercentOfAPush(plant, dir, learned, start);
    EXPECT_LE(observer_ms, 30.0) << start;
    EXPECT_LE(main_ms, 45.0) << start;
  }
}

// The settings were chosen on the case above. A second case they never saw: another seed on
// a perturbed LuGre plant (dry friction of joint 1 +15 %, joint 2 +14 %, viscous -15 %,
// bristle stiffness 4.5e4 on both joints, so f_c / sigma_0 is 1.4e-4 / 8.9e-5 rad, the Km
// and monitor-gain errors swapped between the joints, the other encoder rolling over) and
// the push schedules of our own (tests/data/experiments) no setting was tuned on.
const char* const kSecondLugreCase =
    "config/plants/rig_like_lugre.yaml --set sim.seed=2 --set sim.friction.joint1.coulomb_nm=6.3"
    " --set sim.friction.joint1.static_nm=8.05 --set sim.friction.joint2.coulomb_nm=4.0"
    " --set sim.friction.joint2.static_nm=5.2 --set sim.friction.joint1.viscous_nm_s_rad=2.8"
    " --set sim.friction.joint2.viscous_nm_s_rad=1.7 --set sim.friction.joint1.bristle_stiffness_nm_rad=45000"
    " --set sim.friction.joint2.bristle_stiffness_nm_rad=45000 --set sim.friction.joint2.bristle_damping_nm_s_rad=5"
    " --set 'sim.torque_constant_nm_per_a=[0.08807, 0.08978]' --set 'sim.current_monitor.gain_error=[-0.02, 0.02]'"
    " --set 'sim.encoder.initial_count=[1000, 16771216]'";

TEST(FrictionWorkflow, OnASecondLugreCaseAndUnseenPushesTheModelHolds) {
  TempDir dir;
  const std::string plant = kSecondLugreCase;
  expectPreslidingResolved(identifyFriction(plant, dir));  // identified 1e-4 / 5e-5 rad
  // Training: -4.95 / -0.29 / -1.84 / -5.85 %; friction 9.3 / 19.5 % of peak; validation
  // unfiltered 6.9 / 11.2 % (joint 2 a known miss of the 10 %); reversal window 0.61 / 0.51 N m.
  const YAML::Node train = trainWithIdentifiedFriction(plant, dir);
  ASSERT_TRUE(train.IsMap());
  for (int i = 0; i < 2; ++i) EXPECT_LE(at(train["friction_error_pct_of_peak"], i), 25.0) << "joint " << i + 1;
  EXPECT_LE(at(train["validation"]["torque_rms_error_pct"], 0), 10.0);
  EXPECT_LE(at(train["validation"]["torque_rms_error_pct"], 1), 12.0);  // 11.2 %: the known miss below
  EXPECT_EQ(train["collision"]["count"].as<int>() + train["collision"]["contacts"].as<int>(), 0);
  const std::string learned = " --set params.load=" + dir / "train/learned_params.yaml";

  // Unseen stationary, no dither: main max 1.57 / 2.16 / 2.09 N, RMS <= 0.35 N; observer
  // RMS <= 0.42 N, 7.6 ms; its 5 pushes each a contact, nothing else.
  const YAML::Node stationary = run("--config config/estimate.yaml --config " + plant +
                                        " --config tests/data/experiments/unseen_stationary_pushes.yaml" + learned,
                                    dir / "stationary");
  expectEstimationMusts(stationary, 7.0, 0.8, "stationary");
  EXPECT_EQ(stationary["collision"]["contacts"].as<int>(), 5);
  EXPECT_EQ(stationary["dither"]["cycles"].as<double>(), 0);
  // Unseen dynamic (8 pushes, three within 0.3 s of a reversal): main max 2.43 / 2.33 /
  // 2.72 N, RMS 0.90 / 0.63 / 0.73 N; observer RMS 0.87 / 0.58 / 0.71 N, 8.3 ms. The RMS on
  // x misses the 0.8 N (KnownMiss_ below); held here at 1.0, issue 17's must.
  const YAML::Node dynamic = run("--config config/estimate_dynamic.yaml --config " + plant +
                                     " --config tests/data/experiments/unseen_dynamic_pushes.yaml" + learned,
                                 dir / "dynamic");
  expectEstimationMusts(dynamic, 10.0, 1.0, "dynamic");
  EXPECT_EQ(dynamic["collision"]["contacts"].as<int>(), 11);  // as on the Stribeck plant's second case
  // Compliance: drift 0.020 mm; deflection -12.2 % (a known miss of the +-8 %).
  const YAML::Node compliance = run("--config config/compliance.yaml --config " + plant +
                                        " --config config/experiments/compliance_push.yaml" + learned,
                                    dir / "compliance");
  ASSERT_TRUE(compliance.IsMap());
  EXPECT_LE(compliance["compliance"]["no_push_drift_m"].as<double>(), 0.002);
  EXPECT_LE(std::abs(compliance["compliance"]["pushes"][0]["deflection_error_pct"].as<double>()), 15.0);
  EXPECT_EQ(compliance["collision"]["count"].as<int>(), 0);
  // Impacts inside the reversal window: 13.7 / 13.3 / 14.0 / 13.7 ms.
  const std::vector<double> impacts = reversalImpactLatenciesMs(plant, dir, learned);
  ASSERT_EQ(impacts.size(), 4u);
  for (double ms : impacts) EXPECT_LE(ms, 20.0);
}

// What the second case misses, at the musts.
TEST(FrictionWorkflow, KnownMiss_OnASecondLugreCaseDynamicRmsValidationAndComplianceMeetTheMusts) {
  TempDir dir;
  const std::string plant = kSecondLugreCase;
  ASSERT_TRUE(identifyFriction(plant, dir).IsMap());
  const YAML::Node train =
      run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train");
  ASSERT_TRUE(train.IsMap());
  EXPECT_LE(at(train["validation"]["torque_rms_error_pct"], 1), 10.0);  // 11.2 %
  const std::string learned = " --set params.load=" + dir / "train/learned_params.yaml";
  const YAML::Node dynamic = run("--config config/estimate_dynamic.yaml --config " + plant +
                                     " --config tests/data/experiments/unseen_dynamic_pushes.yaml" + learned,
                                 dir / "dynamic");
  expectEstimationMusts(dynamic, 10.0, 0.8, "dynamic");  // main RMS x 0.90 N, observer 0.87 N
  const YAML::Node compliance = run("--config config/compliance.yaml --config " + plant +
                                        " --config config/experiments/compliance_push.yaml" + learned,
                                    dir / "compliance");
  ASSERT_TRUE(compliance.IsMap());
  EXPECT_LE(std::abs(compliance["compliance"]["pushes"][0]["deflection_error_pct"].as<double>()), 8.0);  // -12.2 %
}

// The two lines the identified model still misses on the LuGre plant, at their musts.
TEST(FrictionWorkflow, KnownMiss_OnTheLugrePlantValidationAndComplianceMeetTheMusts) {
  TempDir dir;
  const std::string plant = "config/plants/rig_like_lugre.yaml";
  ASSERT_TRUE(identifyFriction(plant, dir).IsMap());
  const YAML::Node train =
      run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train");
  ASSERT_TRUE(train.IsMap());
  EXPECT_LE(at(train["validation"]["torque_rms_error_pct"], 1), 10.0);  // 12.5 %
  const YAML::Node compliance = run("--config config/compliance.yaml --config " + plant +
                                        " --config config/experiments/compliance_push.yaml --set params.load=" +
                                        dir / "train/learned_params.yaml",
                                    dir / "compliance");
  ASSERT_TRUE(compliance.IsMap());
  EXPECT_LE(std::abs(compliance["compliance"]["pushes"][0]["deflection_error_pct"].as<double>()), 8.0);  // -12.8 %
  const std::string learned = " --set params.load=" + dir / "train/learned_params.yaml";
  EXPECT_LE(msTo80PercentOfAPush(plant, dir, learned, "16.42").first, 30.0);  // main 40.3 ms
}

// No presliding to resolve: the rig-like plant's friction is a static map of velocity, and
// the residual falls all the way to the smallest candidate (1 urad, one encoder count).
// The overlay then keeps the velocity step for the estimators and the law: today's workflow.
TEST(FrictionWorkflow, OnTheStribeckPlantNoPreslidingIsResolved) {
  TempDir dir;
  const YAML::Node friction = identifyFriction("config/plants/rig_like.yaml", dir);
  ASSERT_TRUE(friction.IsMap());
  const YAML::Node hinge = friction["controller"]["hinge"];
  EXPECT_EQ(at(hinge["presliding_rad"], 0), 0.0);
  EXPECT_EQ(at(hinge["presliding_rad"], 1), 0.0);
  EXPECT_EQ(hinge["feedforward"].as<std::string>(), "measured");
}

// The estimate's scale calibrated against the JR3 (issue 28 item 6, docs/friction.md): the
// identification run with the operator's hand pushes (config/experiments/identify_pushes.yaml
// standing in for the hand) on plants whose motors are off the data sheet, the scale fitted
// by armd identify into the friction overlay, carried by the training into
// learned_params.yaml, applied by the dynamic estimation. The plant's torque constants are
// set here and never given to armd but as the plant's: the ratio comes from the run's data.
struct ScaleCase {
  const char* name;
  double km_nm_per_a[2];  // the true motors'; the controller's data sheet is 0.0855 (config/base.yaml)
  int seed;
};

std::string plantOf(const ScaleCase& c) {
  char set[160];
  std::snprintf(set, sizeof set, " --set sim.torque_constant_nm_per_a=[%.6g,%.6g] --set sim.seed=%d",
                c.km_nm_per_a[0], c.km_nm_per_a[1], c.seed);
  return std::string("config/plants/rig_like.yaml") + set;
}

struct ScaleRun {
  YAML::Node identified, friction, learned, calibrated, uncalibrated;
};

ScaleRun runScaleWorkflow(const ScaleCase& c, const TempDir& dir) {
  ScaleRun out;
  const std::string plant = plantOf(c);
  if (!run("--config config/identify_friction.yaml --config config/experiments/identify_pushes.yaml --config " + plant,
           dir / "idf")
           .IsMap()) {
    return out;
  }
  const auto id = runArmdBinary("identify " + dir / "idf" + " --presliding");
  EXPECT_EQ(id.exit_code, 0) << id.output;
  std::printf("%s: armd identify:\n%s\n", c.name, id.output.substr(id.output.find("torque scale")).c_str());
  out.identified = YAML::LoadFile(dir / "idf/identified.json");
  out.friction = YAML::LoadFile(dir / "idf/friction.yaml");
  if (!run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train")
           .IsMap()) {
    return out;
  }
  out.learned = YAML::LoadFile(dir / "train/learned_params.yaml");
  const std::string dynamic = "--config config/estimate_dynamic.yaml --config " + plant +
                              " --config config/experiments/estimate_dynamic_pushes.yaml --set params.load=" +
                              dir / "train/learned_params.yaml";
  out.calibrated = run(dynamic, dir / "calibrated");
  // Beside it, the same model uncalibrated: the configuration's own scale (1, 1) wins.
  out.uncalibrated = run(dynamic + " --set estimator.torque_scale=[1,1]", dir / "uncalibrated");
  return out;
}

// Each axis's RMS against the simulated truth, main and observer.
void printRms(const char* what, const YAML::Node& summary) {
  const YAML::Node t = summary["force_estimate"]["truth"];
  std::printf("  %-13s main RMS %.3f / %.3f / %.3f N, observer RMS %.3f / %.3f / %.3f N\n", what,
              at(t["main"]["rms_n"], 0), at(t["main"]["rms_n"], 1), at(t["main"]["rms_n"], 2),
              at(t["shadow"]["rms_n"], 0), at(t["shadow"]["rms_n"], 1), at(t["shadow"]["rms_n"], 2));
}

// +10 / -8 % (seed 1) and -7 / +9 % (seed 2) off the data sheet. Measured (this test's
// runs, 2026-12-22): the ratio 1.10008 +- 0.00114 / 0.92025 +- 0.00076 (R^2 0.9998 /
// 0.9999) and 0.92962 +- 0.00111 / 1.09016 +- 0.00077 against the truth 1.1 / 0.92 and
// 0.93 / 1.09. Dynamic estimation against the truth, main RMS per axis, calibrated
// (uncalibrated): 0.944 / 0.795 / 1.023 N (0.967 / 0.953 / 1.016) and 0.875 / 0.864 /
// 0.850 N (1.139 / 1.076 / 1.128); while pushed 0.934 / 0.839 / 1.060 (1.070 / 1.126 /
// 1.146) and 0.904 / 0.854 / 0.938 (1.382 / 1.334 / 1.414). The free-motion error, 0.76 to
// 0.99 N, is the model's and the scale does not touch it: the 0.8 N must is a known miss
// (KnownMiss_ below); these hold today's numbers.
struct ScaleLimits {
  double rms_n;         // calibrated, every axis, main and observer: today's worst + ~0.03 N
  double pushed_rms_n;  // calibrated, while pushed
};
constexpr ScaleCase kScaleCases[] = {{"+10/-8 %, seed 1", {0.09405, 0.07866}, 1},
                                     {"-7/+9 %, seed 2", {0.079515, 0.093195}, 2}};
constexpr ScaleLimits kTodaysScaleLimits[] = {{1.05, 1.09}, {0.90, 0.97}};

void checkScaleRun(const ScaleCase& c, const ScaleRun& r, double rms_limit_n, double pushed_limit_n) {
  ASSERT_TRUE(r.identified.IsMap() && r.calibrated.IsMap() && r.uncalibrated.IsMap()) << c.name;
  const YAML::Node scale = r.identified["torque_scale"];
  ASSERT_TRUE(scale["calibrated"].as<bool>()) << c.name << ": " << scale["reason"];
  for (int j = 0; j < 2; ++j) {
    const double truth = c.km_nm_per_a[j] / 0.0855;
    EXPECT_NEAR(at(scale["truth"], j), truth, 1e-12) << c.name;
    EXPECT_NEAR(at(scale["ratio"], j), truth, 0.01 * truth) << c.name << " joint " << j + 1;
    EXPECT_GT(at(scale["std_error"], j), 0.0);
    EXPECT_LT(at(scale["std_error"], j), 0.005 * truth) << c.name << " joint " << j + 1;
    EXPECT_GT(at(scale["r_squared"], j), 0.99) << c.name << " joint " << j + 1;
    // Saved beside the friction parameters, carried by the training.
    EXPECT_NEAR(at(r.friction["estimator"]["torque_scale"], j), at(scale["ratio"], j), 1e-6);
    EXPECT_EQ(at(r.learned["torque_scale"], j), at(r.friction["estimator"]["torque_scale"], j));
  }
  EXPECT_TRUE(r.calibrated["torque_scale"]["calibrated"].as<bool>());
  EXPECT_NE(r.calibrated["torque_scale"]["source"].as<std::string>().find("learned_params.yaml"), std::string::npos);
  EXPECT_EQ(r.uncalibrated["torque_scale"]["source"].as<std::string>(), "--set");
  std::printf("%s:\n", c.name);
  printRms("calibrated", r.calibrated);
  printRms("uncalibrated", r.uncalibrated);
  const YAML::Node cal = r.calibrated["force_estimate"]["truth"], unc = r.uncalibrated["force_estimate"]["truth"];
  for (const char* e : {"main", "shadow"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(at(cal[e]["rms_n"], k), rms_limit_n) << c.name << " " << e << " axis " << k;
      if (pushed_limit_n > 0.0) {  // the scale's own effect: while pushed, below the uncalibrated
        EXPECT_LE(at(cal[e]["nonzero_force_rms_n"], k), pushed_limit_n) << c.name << " " << e << " axis " << k;
        EXPECT_LT(at(cal[e]["nonzero_force_rms_n"], k), at(unc[e]["nonzero_force_rms_n"], k))
            << c.name << " " << e << " axis " << k;
      }
    }
  }
  EXPECT_EQ(r.calibrated["collision"]["count"].as<int>(), 0) << c.name;
}

TEST(FrictionWorkflow, TheTorqueScaleIsCalibratedAgainstTheJr3OnMotorsOffTheDataSheet) {
  TempDir dir;
  checkScaleRun(kScaleCases[0], runScaleWorkflow(kScaleCases[0], dir), kTodaysScaleLimits[0].rms_n,
                kTodaysScaleLimits[0].pushed_rms_n);
}

TEST(FrictionWorkflow, TheTorqueScaleIsCalibratedWithTheOtherSignsAndSeed) {
  TempDir dir;
  checkScaleRun(kScaleCases[1], runScaleWorkflow(kScaleCases[1], dir), kTodaysScaleLimits[1].rms_n,
                kTodaysScaleLimits[1].pushed_rms_n);
}

// The issue's must: the calibrated dynamic RMS within 0.8 N on every axis, on both cases
// (today 1.023 N on z and 0.875 N on x at the worst: the free-motion error).
TEST(FrictionWorkflow, KnownMiss_TheCalibratedDynamicEstimateIsWithinPoint8N) {
  for (const ScaleCase& c : kScaleCases) {
    TempDir dir;
    checkScaleRun(c, runScaleWorkflow(c, dir), 0.8, 0.0);
  }
}

// Without the pushes (the rig-like plant's own run, no JR3 force in jr3_pushes), identify
// says why on stderr and writes no scale into the overlay.
TEST(FrictionWorkflow, WithoutPushesTheScaleIsUncalibratedAndSaysSo) {
  TempDir dir;
  const std::string plant = "config/plants/rig_like.yaml";
  // Shortened (the range 20 s, the sweeps one 100 s period): the scale's part needs no more.
  ASSERT_TRUE(run("--config config/identify_friction.yaml --config " + plant +
                      " --set trajectory.phases.1.duration_s=20 --set trajectory.phases.3.duration_s=100"
                      " --set trajectory.phases.3.joint2.0.frequency_hz=0.01",
                  dir / "idf")
                  .IsMap());
  const auto id = runArmdBinary("identify " + dir / "idf" + " --presliding");
  EXPECT_EQ(id.exit_code, 0) << id.output;
  EXPECT_NE(id.output.find("armd identify: the torque scale is uncalibrated: "), std::string::npos) << id.output;
  EXPECT_NE(id.output.find("no pushes to fit"), std::string::npos) << id.output;
  const YAML::Node identified = YAML::LoadFile(dir / "idf/identified.json");
  EXPECT_FALSE(identified["torque_scale"]["calibrated"].as<bool>());
  const YAML::Node friction = YAML::LoadFile(dir / "idf/friction.yaml");
  EXPECT_FALSE(friction["estimator"].IsDefined());  // the estimators' side: test_cli.cpp (TorqueScale*)

  // A jr3_pushes phase whose motion is not periodic has no baseline: refused, exit 2,
  // naming the file and the phase, before any fit.
  YAML::Node config = YAML::LoadFile(dir / "idf/effective_config.yaml");
  YAML::Node phases = config["trajectory"]["phases"];
  int pushes = -1;
  for (std::size_t p = 0; p < phases.size(); ++p)
    if (phases[p]["name"].as<std::string>() == "jr3_pushes") pushes = static_cast<int>(p);
  ASSERT_GE(pushes, 0);
  phases[pushes]["joint2"][0]["frequency_hz"] = 0.033;
  std::ofstream(dir / "idf/effective_config.yaml") << YAML::Dump(config) << "\n";
  const auto refused = runArmdBinary("identify " + dir / "idf");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("effective_config.yaml: trajectory.phases." + std::to_string(pushes) + " (jr3_pushes)"),
            std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("not periodic"), std::string::npos) << refused.output;
}

}  // namespace
}  // namespace armd
