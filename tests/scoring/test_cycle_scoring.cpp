// The cycle scorer (issue 20): what used to be scored inside the control cycle, from the
// per-cycle records on the logger side.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "armd/core/arm_model.hpp"
#include "armd/core/kinematics.hpp"
#include "armd/runtime/config.hpp"
#include "armd/scoring/cycle_scoring.hpp"
#include "armd/scoring/training_scoring.hpp"

namespace armd {
namespace {

Config scoringConfig() {
  LoadedConfig loaded;
  loadConfig(std::string(ARMD_SOURCE_DIR) + "/config/sim_train.yaml", {}, &loaded);
  return loaded.config;
}

CycleScoreRecord emptyRecord(double t_s) {
  CycleScoreRecord r{};
  r.t_s = t_s;
  r.validation_phase = -1;
  r.new_event = -1;
  return r;
}

ParamsRecord modelOf(const Vec9& a, int validation_phase = 3) {
  ParamsRecord p{};
  p.validation_phase = validation_phase;
  for (int k = 0; k < kParams; ++k) p.a_hat[k] = a[k];
  return p;
}

// Along a validation phase, a command equal to the frozen model's torque scores 0 %, and
// a command 10 % above it scores 10 / 110 of the command's RMS (the low-passed sums too,
// once the filter has settled).
TEST(CycleScorer, ValidationScoresTheCommandAgainstTheFrozenModel) {
  const Config cfg = scoringConfig();
  for (const double excess : {0.0, 0.1}) {
    CycleScorer scorer;
    std::string error;
    ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
    SpscQueue<ParamsRecord> models(4);
    const Vec9 a = nominalParameters();
    ASSERT_TRUE(models.tryPush(modelOf(a)));
    AdaptiveController reference;  // the same model, to compute the commands
    ASSERT_TRUE(reference.configure(cfg.controller));
    reference.setAHat(a);
    const int phase = 3;
    const int n = 30000;
    for (int k = 0; k < n; ++k) {
      const double t = k / 3000.0;
      CycleScoreRecord r = emptyRecord(t);
      r.validation_phase = phase;
      DesiredState d;
      d.q = Vec2(-1.1 + 0.5 * std::sin(t), -3.1 + 0.4 * std::cos(0.7 * t));
      d.dq = Vec2(0.5 * std::cos(t), -0.28 * std::sin(0.7 * t));
      d.ddq = Vec2(-0.5 * std::sin(t), -0.196 * std::cos(0.7 * t));
      const Vec2 tau = (1.0 + excess) * reference.modelTorque(d);
      for (int i = 0; i < kJoints; ++i) {
        r.q_nominal[i] = d.q[i];
        r.dq_nominal[i] = d.dq[i];
        r.ddq_nominal[i] = d.ddq[i];
        r.tau_cmd_nm[i] = tau[i];
      }
      scorer.add(r, models);
    }
    const CycleScores& s = scorer.scores();
    EXPECT_FALSE(s.validation_model_missing);
    EXPECT_EQ(s.validation_samples[phase], static_cast<std::uint64_t>(n));
    EXPECT_EQ(s.validation_samples[phase - 1], 0u);
    for (int i = 0; i < kJoints; ++i) {
      const double pct = 100.0 * std::sqrt(s.validation_error_sq_sum[phase][i] / s.validation_command_sq_sum[phase][i]);
      EXPECT_NEAR(pct, 100.0 * excess / (1.0 + excess), 1e-9) << "joint " << i + 1;
      const double lp = 100.0 * std::sqrt(s.validation_error_lowpass_sq_sum[phase][i] /
                                          s.validation_command_lowpass_sq_sum[phase][i]);
      EXPECT_NEAR(lp, 100.0 * excess / (1.0 + excess), 0.05) << "joint " << i + 1;  // 20 Hz low-pass of a 0.16 Hz motion
    }
  }
}

// Without its model (a dropped push) a validation phase is not scored, and says so.
TEST(CycleScorer, AValidationPhaseWithoutItsModelIsNotScored) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);  // empty: the push was dropped
  CycleScoreRecord r = emptyRecord(1.0);
  r.validation_phase = 2;
  scorer.add(r, models);
  EXPECT_TRUE(scorer.scores().validation_model_missing);
  EXPECT_EQ(scorer.scores().validation_samples[2], 0u);
}

// Records dropped (issue 27): the phase-1 validation's records all lost, and the first
// records of phase 4 too. Phase 4 is still scored against its own model, never phase 1's.
TEST(CycleScorer, DroppedRecordsNeverLeaveAStaleValidationModel) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(kMaxPhases);
  Vec9 stale = nominalParameters();
  stale *= 2.0;
  ASSERT_TRUE(models.tryPush(modelOf(stale, 1)));
  ASSERT_TRUE(models.tryPush(modelOf(nominalParameters(), 4)));
  AdaptiveController reference;
  ASSERT_TRUE(reference.configure(cfg.controller));
  reference.setAHat(nominalParameters());
  for (int k = 100; k < 3000; ++k) {  // cycles 0..99 of phase 4 dropped
    CycleScoreRecord r = emptyRecord(k / 3000.0);
    r.validation_phase = 4;
    DesiredState d;
    d.q = Vec2(-1.1 + 0.1 * k / 3000.0, -3.1);
    d.dq = Vec2(0.1, 0.0);
    const Vec2 tau = reference.modelTorque(d);
    for (int i = 0; i < kJoints; ++i) {
      r.q_nominal[i] = d.q[i];
      r.dq_nominal[i] = d.dq[i];
      r.ddq_nominal[i] = 0.0;
      r.tau_cmd_nm[i] = tau[i];
    }
    scorer.add(r, models);
  }
  const CycleScores& s = scorer.scores();
  EXPECT_FALSE(s.validation_model_missing);
  EXPECT_EQ(s.validation_samples[4], 2900u);
  for (int i = 0; i < kJoints; ++i) EXPECT_LT(s.validation_error_sq_sum[4][i], 1e-18 * 2900) << "scored against phase 1's model";
}

// The reversal window (issue 28 item 5), on a validation phase of 10 s at 3 kHz whose
// nominal is q0 + A (1 − cos 2πft) per joint: joint 1 at 0.5 Hz reverses at t = 1 … 9 s
// (9), joint 2 at 0.3 Hz at t = 5/3 … 25/3 s (5); both start at rest (not a reversal).
// The command is the frozen model's torque plus an error of its own near each reversal
// and a larger one elsewhere: the window RMS is the near error exactly (nothing leaks in),
// over 601 cycles per reversal (±300 about the first cycle past the crossing).
struct ReversalCase {
  double amplitude_rad, frequency_hz, near_error_nm, far_error_nm;
};

double nearestReversalS(double t_s, double frequency_hz) {  // dq = A w sin(wt): zero every 1/(2f)
  const double half_period_s = 0.5 / frequency_hz;
  return half_period_s * std::round(t_s / half_period_s);
}

TEST(CycleScorer, ReversalWindowScoresOnlyTheErrorNearEachReversal) {
  const Config cfg = scoringConfig();
  ASSERT_EQ(cfg.run.rate_hz, 3000.0);
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);
  ASSERT_TRUE(models.tryPush(modelOf(nominalParameters(), 2)));
  AdaptiveController reference;
  ASSERT_TRUE(reference.configure(cfg.controller));
  reference.setAHat(nominalParameters());
  const ReversalCase cases[kJoints] = {{0.3, 0.5, 0.7, 5.0}, {0.2, 0.3, -0.4, 3.0}};
  const double kTwoPi = 6.283185307179586;
  const double margin_s = ReversalWindow::kWindowS + 2.0 / 3000.0;  // the crossing lies between two cycles
  double command_sq_in_windows[kJoints] = {0, 0};
  int last_sign[kJoints] = {0, 0}, reversal_cycle[kJoints] = {-1000000, -1000000};
  std::vector<double> commands[kJoints];
  const int n = 30000;
  for (int k = 0; k < n; ++k) {
    const double t = k / 3000.0;
    CycleScoreRecord r = emptyRecord(t);
    r.validation_phase = 2;
    DesiredState d;
    for (int i = 0; i < kJoints; ++i) {
      const double w = kTwoPi * cases[i].frequency_hz, a = cases[i].amplitude_rad;
      d.q[i] = (i == 0 ? -1.1 : -3.1) + a * (1.0 - std::cos(w * t));
      d.dq[i] = a * w * std::sin(w * t);
      d.ddq[i] = a * w * w * std::cos(w * t);
    }
    const Vec2 model_nm = reference.modelTorque(d);
    for (int i = 0; i < kJoints; ++i) {
      const bool near = std::abs(t - nearestReversalS(t, cases[i].frequency_hz)) <= margin_s && t > 0.5;
      r.q_nominal[i] = d.q[i];
      r.dq_nominal[i] = d.dq[i];
      r.ddq_nominal[i] = d.ddq[i];
      r.tau_cmd_nm[i] = model_nm[i] + (near ? cases[i].near_error_nm : cases[i].far_error_nm);
      commands[i].push_back(r.tau_cmd_nm[i]);
      const int sign = d.dq[i] > 0.0 ? 1 : (d.dq[i] < 0.0 ? -1 : 0);
      if (sign != 0 && last_sign[i] != 0 && sign != last_sign[i]) {  // the first cycle past a crossing
        for (int j = std::max(k - 300, reversal_cycle[i] + 301); j < k; ++j) {
          command_sq_in_windows[i] += commands[i][j] * commands[i][j];
        }
        reversal_cycle[i] = k;
      }
      if (k - reversal_cycle[i] <= 300) command_sq_in_windows[i] += r.tau_cmd_nm[i] * r.tau_cmd_nm[i];
      if (sign != 0) last_sign[i] = sign;
    }
    scorer.add(r, models);
  }
  const std::uint64_t expected_reversals[kJoints] = {9, 5};
  for (int i = 0; i < kJoints; ++i) {
    const ReversalWindowSums& w = scorer.scores().reversal_window[2][i];
    EXPECT_EQ(w.reversals, expected_reversals[i]) << "joint " << i + 1;
    EXPECT_EQ(w.samples, 601u * expected_reversals[i]) << "joint " << i + 1;
    const double rms_nm = torqueRmsErrorNm(w.error_sq_sum, w.samples);
    EXPECT_NEAR(rms_nm, std::abs(cases[i].near_error_nm), 1e-9) << "joint " << i + 1;
    EXPECT_NEAR(w.command_sq_sum, command_sq_in_windows[i], 1e-9 * command_sq_in_windows[i]) << "joint " << i + 1;
    EXPECT_NEAR(torqueRmsErrorPct(w.error_sq_sum, w.command_sq_sum),
                100.0 * std::abs(cases[i].near_error_nm) * std::sqrt(w.samples / command_sq_in_windows[i]), 1e-6);
    EXPECT_EQ(scorer.scores().reversal_window[1][i].samples, 0u);
  }
}

// No reversal, so no window: joint 1 a half period from rest to rest (the last cycle's
// velocity flipped to −1e-17, as rounding may leave it), joint 2 a move, a rest of 0.5 s
// (longer than the window: a stop and a start) and a move back. The RMS is unknown (NaN,
// null in summary.json), never 0.
TEST(CycleScorer, APhaseWithoutReversalsHasNoWindowAndNoRms) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);
  ASSERT_TRUE(models.tryPush(modelOf(nominalParameters(), 1)));
  const double kTwoPi = 6.283185307179586;
  const int n = 6001;  // 0 … 2 s
  for (int k = 0; k < n; ++k) {
    const double t = k / 3000.0;
    CycleScoreRecord r = emptyRecord(t);
    r.validation_phase = 1;
    r.dq_nominal[0] = k == n - 1 ? -1e-17 : 0.2 * kTwoPi * 0.25 * std::sin(kTwoPi * 0.25 * t);  // zero at t = 2 s
    r.ddq_nominal[0] = 0.2 * kTwoPi * kTwoPi * 0.0625 * std::cos(kTwoPi * 0.25 * t);
    r.dq_nominal[1] = t < 0.7 ? 0.05 : (t < 1.2 ? 0.0 : -0.05);
    r.q_nominal[1] = -3.1;
    r.tau_cmd_nm[0] = r.tau_cmd_nm[1] = 1.0;
    scorer.add(r, models);
  }
  for (int i = 0; i < kJoints; ++i) {
    const ReversalWindowSums& w = scorer.scores().reversal_window[1][i];
    EXPECT_EQ(w.reversals, 0u) << "joint " << i + 1;
    EXPECT_EQ(w.samples, 0u) << "joint " << i + 1;
    EXPECT_TRUE(std::isnan(torqueRmsErrorNm(w.error_sq_sum, w.samples))) << "joint " << i + 1;
    EXPECT_TRUE(std::isnan(torqueRmsErrorPct(w.error_sq_sum, w.command_sq_sum))) << "joint " << i + 1;
  }
  EXPECT_EQ(scorer.scores().validation_samples[1], static_cast<std::uint64_t>(n));  // the phase itself was scored
}

// A rest shorter than the window between two motions the other way is a reversal, at the
// first cycle past it; the window's samples are each summed once.
TEST(CycleScorer, AShortRestBetweenOppositeMotionsIsAReversal) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);
  ASSERT_TRUE(models.tryPush(modelOf(nominalParameters(), 1)));
  for (int k = 0; k < 6000; ++k) {  // +0.05 rad/s to 1.0 s, rest 0.06 s, then −0.05 rad/s
    const double t = k / 3000.0;
    CycleScoreRecord r = emptyRecord(t);
    r.validation_phase = 1;
    r.dq_nominal[0] = k < 3000 ? 0.05 : (k < 3180 ? 0.0 : -0.05);
    r.q_nominal[1] = -3.1;
    scorer.add(r, models);
  }
  const ReversalWindowSums& w = scorer.scores().reversal_window[1][0];
  EXPECT_EQ(w.reversals, 1u);
  EXPECT_EQ(w.samples, 601u);  // cycles 2880 … 3480 about the crossing at cycle 3180
  EXPECT_EQ(scorer.scores().reversal_window[1][1].reversals, 0u);
}

// The true contact: its onset is the first cycle above 1 mN, an event's latency is
// measured from it, its peak is the largest |f_true|; without truth (the rig) no onset.
TEST(CycleScorer, TrueContactOnsetAndPeakForEachEvent) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);
  for (int k = 0; k < 3000; ++k) {
    const double t = k / 3000.0;
    CycleScoreRecord r = emptyRecord(t);
    r.has_truth = 1;
    const double f = t >= 0.5 && t < 0.7 ? 1000.0 * (t - 0.5) : 0.0;  // a ramp to 200 N, then release
    r.f_true_n[0] = 0.6 * f;
    r.f_true_n[2] = 0.8 * f;
    if (k == 1524) r.new_event = 0;  // detected 8 ms after the onset
    if (k == 2700) r.new_event = 1;  // a detection with no true contact
    scorer.add(r, models);
  }
  const CycleScores& s = scorer.scores();
  const double onset = 1501 / 3000.0;  // the first cycle with |f| > 1 mN
  EXPECT_NEAR(s.collision_onset_s[0], onset, 1e-12);
  EXPECT_TRUE(std::isnan(s.collision_onset_s[1]));
  EXPECT_NEAR(s.true_force_peak_n, 1000.0 * (2099 / 3000.0 - 0.5), 1e-9);
  EXPECT_EQ(s.records, 3000u);
}

// The headroom: the detection signal's largest magnitude while quiet, nominal and raised
// apart; cycles inside an event (not quiet) do not count.
TEST(CycleScorer, DetectionHeadroomOnlyWhileQuiet) {
  const Config cfg = scoringConfig();
  CycleScorer scorer;
  std::string error;
  ASSERT_TRUE(scorer.configure(cfg, &error)) << error;
  SpscQueue<ParamsRecord> models(4);
  CycleScoreRecord r = emptyRecord(1.0);
  r.detection_quiet = 1;
  r.tau_detect_nm[0] = -0.3;
  r.tau_detect_nm[1] = 0.1;
  r.f_detect_norm_n = 1.2;
  scorer.add(r, models);
  r.raised[1] = 1;
  r.tau_detect_nm[1] = 0.25;
  r.f_detect_norm_n = 2.0;
  scorer.add(r, models);
  r.detection_quiet = 0;  // inside an event
  r.tau_detect_nm[0] = 5.0;
  r.f_detect_norm_n = 30.0;
  scorer.add(r, models);
  const CycleScores& s = scorer.scores();
  EXPECT_DOUBLE_EQ(s.quiet_max_joint_nm[0][0], 0.3);
  EXPECT_DOUBLE_EQ(s.quiet_max_joint_nm[0][1], 0.1);
  EXPECT_DOUBLE_EQ(s.quiet_max_joint_nm[1][1], 0.25);
  EXPECT_DOUBLE_EQ(s.quiet_max_cartesian_n[0], 1.2);
  EXPECT_DOUBLE_EQ(s.quiet_max_cartesian_n[1], 2.0);
}

// The logger side's task space: the reference is the truth projected by (3-6) at the
// record's q, and the compliance displacement is p(q) - p(q_n) by (3-1).
TEST(CycleScorer, RecordsAreCompletedFromTheirJointSpace) {
  Config cfg = scoringConfig();
  cfg.estimator.reference = ForceReference::kSimTruth;
  EstimateRecord e{};
  e.q[0] = -0.9;
  e.q[1] = -2.8;
  e.f_true_n[0] = 3.0;
  e.f_true_n[1] = -1.0;
  e.f_true_n[2] = 2.0;
  completeEstimateRecord(cfg, &e);
  const Mat32 j = translationalJacobian(cfg.arm.links, Vec2(e.q[0], e.q[1]));
  const Vec3 expected = projectOntoJointSpace(j, Vec3(3.0, -1.0, 2.0), cfg.estimator.post.pinv_min_singular_m,
                                              cfg.estimator.post.pinv_damping_m);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(e.f_reference_n[k], expected[k]);
    EXPECT_EQ(e.f_truth_n[k], expected[k]);
  }
  cfg.estimator.reference = ForceReference::kSensor;
  e.f_sensor_n[1] = 7.0;
  completeEstimateRecord(cfg, &e);
  EXPECT_EQ(e.f_reference_n[1], 7.0);
  EXPECT_EQ(e.f_truth_n[1], expected[1]);  // the truth is kept beside a sensor reference

  ComplianceRecord c{};
  c.q[0] = -1.0;
  c.q[1] = -3.0;
  c.q_nominal[0] = -1.01;
  c.q_nominal[1] = -3.0;
  completeComplianceRecord(cfg, &c);
  const Vec3 disp = forwardKinematics(cfg.arm.links, Vec2(-1.0, -3.0)) - forwardKinematics(cfg.arm.links, Vec2(-1.01, -3.0));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(c.displacement_m[k], disp[k]);
  EXPECT_GT(disp.norm(), 1e-3);  // 0.01 rad on the pitch joint moves the tool millimetres
}

}  // namespace
}  // namespace armd
