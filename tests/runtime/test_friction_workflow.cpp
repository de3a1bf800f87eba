// Friction near zero velocity (issue 28, docs/friction.md), as the operator runs it:
//   armd --config config/identify_friction.yaml --config PLANT --log-dir D/idf
//   armd identify D/idf --presliding                     # writes D/idf/friction.yaml
//   armd --config config/train.yaml --config PLANT --config D/idf/friction.yaml --log-dir D/train
//   armd --config config/estimate_dynamic.yaml --config PLANT ... --set params.load=D/train/learned_params.yaml
// On the LuGre plant (config/plants/rig_like_lugre.yaml, presliding) the identification
// resolves a presliding distance, and the rig's own configs then meet the issue's lines
// with the reversal hold out of the way (it is off for joints whose friction follows the
// path). On the rig-like Stribeck plant (no presliding) it resolves none, and the workflow
// is today's. Each number in a comment is this test's own run.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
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
  const YAML::Node friction = identifyFriction(plant, dir);
  ASSERT_TRUE(friction.IsMap());
  const YAML::Node hinge = friction["controller"]["hinge"];
  for (int i = 0; i < 2; ++i) {  // the plant's f_c / sigma_0 is 1e-4 rad; identified 5e-5 / 1e-4
    EXPECT_GE(at(hinge["presliding_rad"], i), 2e-5) << "joint " << i + 1;
    EXPECT_LE(at(hinge["presliding_rad"], i), 2e-4) << "joint " << i + 1;
  }
  EXPECT_EQ(hinge["feedforward"].as<std::string>(), "desired");

  // Training: a1 / a3 / a8 / a9 -5.8 / +2.0 / -2.4 / -6.9 % (today a9 -23.8 %); friction over
  // the whole visited range 8.8 / 12.0 % of peak (today 82.6 / 89.1 %); the reversal window
  // 0.66 / 0.34 N m; validation unfiltered 7.3 / 12.5 % (today 12.5 / 21.1 %).
  const YAML::Node train =
      run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train");
  ASSERT_TRUE(train.IsMap());
  EXPECT_EQ(train["exit_reason"].as<std::string>(), "completed");
  for (const char* a : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(train["significant_error_controller_units_pct"][a].as<double>()), 10.0) << a;
  }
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
  const YAML::Node friction = identifyFriction(plant, dir);
  ASSERT_TRUE(friction.IsMap());
  const YAML::Node hinge = friction["controller"]["hinge"];
  for (int i = 0; i < 2; ++i) {  // identified 1e-4 / 5e-5 rad
    EXPECT_GE(at(hinge["presliding_rad"], i), 2e-5) << "joint " << i + 1;
    EXPECT_LE(at(hinge["presliding_rad"], i), 2e-4) << "joint " << i + 1;
  }
  // Training: -4.95 / -0.29 / -1.84 / -5.85 %; friction 9.3 / 19.5 % of peak; validation
  // unfiltered 6.9 / 11.2 % (joint 2 a known miss of the 10 %); reversal window 0.61 / 0.51 N m.
  const YAML::Node train =
      run("--config config/train.yaml --config " + plant + " --config " + dir / "idf/friction.yaml", dir / "train");
  ASSERT_TRUE(train.IsMap());
  EXPECT_EQ(train["exit_reason"].as<std::string>(), "completed");
  for (const char* a : {"a1", "a3", "a8", "a9"}) {
    EXPECT_LE(std::abs(train["significant_error_controller_units_pct"][a].as<double>()), 10.0) << a;
  }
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

}  // namespace
}  // namespace armd
