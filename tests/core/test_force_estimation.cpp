#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <random>

#include "armd/core/arm_model.hpp"
#include "armd/core/force_estimation.hpp"
#include "armd/core/fts_processing.hpp"
#include "armd/core/joint_state_estimator.hpp"
#include "armd/core/kinematics.hpp"

namespace armd {
namespace {

const LinkLengths kLinks{0.194, 0.259};
constexpr double kRate = 3000.0;

AdaptiveController knownModel() {
  AdaptiveController c;
  ControllerSettings s;
  EXPECT_TRUE(c.configure(s));
  c.setAHat(nominalParameters());  // perfectly known rigid body, no friction anywhere
  return c;
}

// A force the arm can feel: in the range of J (its two force directions).
Vec3 estimableForce(const Mat32& j) { return j * Vec2(40.0, -25.0); }

TEST(ResidualEstimator, RecoversAConstantForceOnAKnownModel) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec2 q(0.0, -M_PI);
  const Mat32 j = translationalJacobian(kLinks, q);
  const Vec3 f = estimableForce(j);
  ASSERT_GT(f.norm(), 10.0);
  // Holding still against f: tau_actual = g(q) - J^T f.
  const Vec2 tau = gravityTorque(nominalParameters(), q) - j.transpose() * f;
  ResidualEstimator est;
  ASSERT_TRUE(est.configure(EllipticSpec{}, kRate));
  EstimatePostprocessor post;
  post.configure(PostprocessSettings{}, kRate);
  // No force for 0.5 s, then the step: the filter must settle on the exact value.
  for (int n = 0; n < 1500; ++n) est.update(model, q, Vec2::Zero(), Vec2::Zero(), gravityTorque(nominalParameters(), q));
  EstimateStages out;
  for (int n = 0; n < 6000; ++n) {
    out = post.update(est.update(model, q, Vec2::Zero(), Vec2::Zero(), tau), Vec2::Zero(), j);
  }
  EXPECT_LT((out.force_n - f).norm(), 1e-6);
}

TEST(ReversalHold, WindowIsAsymmetricAndNeedsAnAcceleration) {
  ReversalHoldSettings s;  // [0.006, 0.003] rad/s, 0.005 rad/s^2
  EXPECT_FALSE(inReversalWindow(s, 0.001, -0.04));  // off by default
  s.enabled = true;
  // Approaching (speed falling): inside below 0.006 rad/s.
  EXPECT_TRUE(inReversalWindow(s, 0.0055, -0.04));
  EXPECT_TRUE(inReversalWindow(s, -0.0055, 0.04));
  EXPECT_FALSE(inReversalWindow(s, 0.0065, -0.04));
  // Leaving (speed rising): inside only below 0.003 rad/s.
  EXPECT_TRUE(inReversalWindow(s, -0.0025, -0.04));
  EXPECT_FALSE(inReversalWindow(s, -0.0035, -0.04));
  EXPECT_FALSE(inReversalWindow(s, 0.0035, 0.04));
  // A rest (no acceleration) or a slow drift is no reversal.
  EXPECT_FALSE(inReversalWindow(s, 0.0, 0.0));
  EXPECT_FALSE(inReversalWindow(s, 0.001, -0.004));
}

// (4-9)-like reversal at t_r = 1 s with ddq_d = 0.04 rad/s^2 (the window is 0.15 s before
// and 0.075 s after it), a constant external torque, and the error a flipping Coulomb step
// puts into the residual inside the window: the raw residual reads 7 N m too low before
// the reversal and 7 N m too high after it (Figure: the learned step flips on the quantised
// dq while stiction holds the arm). Returns the worst |tau_hat - tau_ext| over 0.5..2 s and
// the estimate at 2.5 s, 0.5 s after the external torque has stepped at t = 2 s.
struct ReversalRun {
  double worst_nm = 0.0;
  double final_nm = 0.0;
};

enum class Estimator { kResidual, kMomentum };

ReversalRun runReversal(const ReversalHoldSettings& hold, Estimator which = Estimator::kResidual) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec2 q(0.0, -M_PI);
  const Vec2 tau_ext(3.0, -2.0);
  ResidualEstimator est;
  EXPECT_TRUE(est.configure(EllipticSpec{}, kRate, hold));
  MomentumObserver obs;
  EXPECT_TRUE(obs.configure(MomentumObserverSettings{}, kRate, hold));
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  ReversalRun out;
  const double accel = 0.04, t_r = 1.0;
  for (int n = 0; n < 7500; ++n) {
    const double t = n / kRate;
    const Vec2 dq_d = Vec2::Constant(accel * (t - t_r));
    const Vec2 ddq_d = Vec2::Constant(accel);
    const Vec2 ext = t < 2.0 ? tau_ext : Vec2(-4.0, 1.0);
    double spurious = 0.0;
    if (std::abs(dq_d[0]) < 0.006 && t < t_r) spurious = -7.0;
    if (std::abs(dq_d[0]) < 0.003 && t >= t_r) spurious = 7.0;
    // Holding still: tau_actual = g - tau_ext; the residual g - tau_actual = tau_ext (+ error).
    const Vec2 tau = gravityTorque(nominalParameters(), q) - ext - Vec2::Constant(spurious);
    const Vec2 r = which == Estimator::kResidual ? est.update(model, q, Vec2::Zero(), Vec2::Zero(), tau, dq_d, ddq_d)
                                                 : obs.update(model, q, Vec2::Zero(), tau, dt, dq_d, ddq_d);
    if (t >= 0.5 && t < 2.0) out.worst_nm = std::max(out.worst_nm, (r - tau_ext).cwiseAbs().maxCoeff());
    if (n == 7499) out.final_nm = r[0];
  }
  return out;
}

TEST(ReversalHold, KeepsThePreReversalEstimateThroughTheWindowAndResumesAfterIt) {
  ReversalHoldSettings hold;
  const ReversalRun off = runReversal(hold);
  hold.enabled = true;
  const ReversalRun on = runReversal(hold);
  EXPECT_GT(off.worst_nm, 5.0);   // the flip reaches the estimate almost whole
  EXPECT_LT(on.worst_nm, 1e-9);   // held: the filter only ever saw tau_ext
  EXPECT_NEAR(on.final_nm, -4.0, 1e-3);  // and it follows a later step again
}

// The observer through the same windows (and a 4.5 ms tail, while the low-pass still
// carries the window's torque): r keeps tau_ext and its integral is re-anchored, so it
// resumes without a transient and follows the later step at 1 / K_O.
TEST(ReversalHold, HoldsTheMomentumObserverThroughTheSameWindow) {
  ReversalHoldSettings hold;
  const ReversalRun off = runReversal(hold, Estimator::kMomentum);
  hold.enabled = true;
  const ReversalRun on = runReversal(hold, Estimator::kMomentum);
  EXPECT_GT(off.worst_nm, 5.0);  // K_O = 150/s follows the 0.15 s flip almost whole
  // What the 100 Hz low-pass still passes of the flip after the hold's tail: 0.08 N m
  // measured (1.9 N m with no tail).
  EXPECT_LT(on.worst_nm, 0.15);
  EXPECT_NEAR(on.final_nm, -4.0, 1e-3);
}

TEST(ReversalHold, EndsAfterMaxSAndNeverHoldsAtRest) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec2 q(0.0, -M_PI);
  ReversalHoldSettings hold;
  hold.enabled = true;
  hold.max_s = 0.2;
  for (const double accel : {0.0, 0.04}) {
    // dq_d = 0 throughout: a rest (accel 0) or a window that never ends (accel > 0, which a
    // trajectory cannot do for long; max_s bounds it). A 5 N m step at 0.1 s.
    ResidualEstimator est;
    ASSERT_TRUE(est.configure(EllipticSpec{}, kRate, hold));
    Vec2 r = Vec2::Zero();
    for (int n = 0; n < 3000; ++n) {
      const double ext = n >= 300 ? 5.0 : 0.0;
      const Vec2 tau = gravityTorque(nominalParameters(), q) - Vec2::Constant(ext);
      r = est.update(model, q, Vec2::Zero(), Vec2::Zero(), tau, Vec2::Zero(), Vec2::Constant(accel));
      if (n == 599) {  // 0.2 s: still held only inside a window
        if (accel > 0.0) {
          EXPECT_TRUE(est.holding(0));
          EXPECT_LT(std::abs(r[0]), 1e-9);
        } else {
          EXPECT_FALSE(est.holding(0));
          EXPECT_NEAR(r[0], 5.0, 0.15);  // followed the step (the filter rings 2 % 0.1 s after it)
        }
      }
    }
    EXPECT_FALSE(est.holding(0));
    EXPECT_NEAR(r[0], 5.0, 1e-3) << "accel " << accel;
  }
}

TEST(MomentumObserver, RecoversAConstantForceWithItsTimeConstant) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec2 q(0.3, -2.8);
  const Mat32 j = translationalJacobian(kLinks, q);
  const Vec3 f = estimableForce(j);
  const Vec2 tau = gravityTorque(nominalParameters(), q) - j.transpose() * f;
  MomentumObserver obs;
  MomentumObserverSettings s;
  s.gain_per_s = Vec2(150.0, 150.0);
  ASSERT_TRUE(obs.configure(s, kRate));
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  obs.reset(model, q, Vec2::Zero());
  // After one time constant (1/K_O = 6.7 ms) r has covered 1 - 1/e of the step.
  Vec2 r;
  for (int n = 0; n < 20; ++n) r = obs.update(model, q, Vec2::Zero(), tau, dt);
  const Vec2 tau_ext = j.transpose() * f;
  EXPECT_NEAR(r[0] / tau_ext[0], 1.0 - std::exp(-1.0), 0.01);
  for (int n = 0; n < 6000; ++n) r = obs.update(model, q, Vec2::Zero(), tau, dt);
  EXPECT_LT((transposePseudoInverse(j, 1e-6, 0.01).value * r - f).norm(), 1e-6);
}

TEST(MomentumObserver, NeedsNoAccelerationWhileTheArmMoves) {
  // Free motion of the known model under gravity, integrated finely; no external force:
  // the observer must stay near zero although the arm accelerates strongly.
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec9 a = nominalParameters();
  MomentumObserver obs;
  MomentumObserverSettings s;
  s.velocity_cutoff_hz = 1000.0;
  ASSERT_TRUE(obs.configure(s, kRate));
  Vec2 q(0.5, -2.0), dq(0.0, 0.0);
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  obs.reset(model, q, dq);
  double worst = 0.0;
  for (int n = 0; n < 3000; ++n) {
    const Vec2 tau = Vec2(0.5 * std::sin(n * 0.01), -0.3);
    for (int k = 0; k < 10; ++k) {  // semi-implicit Euler at 30 kHz
      const Vec2 ddq = inertiaMatrix(a, q).inverse() * (tau - coriolisTorque(a, q, dq) - gravityTorque(a, q));
      dq += ddq / (10 * kRate);
      q += dq / (10 * kRate);
    }
    const Vec2 r = obs.update(model, q, dq, tau, dt);
    if (n > 100) worst = std::max(worst, r.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(dq.norm(), 1.0);
  EXPECT_LT(worst, 0.05);  // N m, against gravity torques of 3 N m
}

// Torque chatter at the Nyquist rate (what a one-cycle command delay does to the stiff
// test gains) with no external force: the momentum through the 100 Hz velocity filter
// cannot follow it, so an unfiltered torque integral leaks it into r; the torque through
// the same filter does not.
double worstMomentumResidualUnderChatter(bool filter_torque) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec9 a = nominalParameters();
  MomentumObserver obs;
  MomentumObserverSettings s;  // K_O = 150/s, 100 Hz velocity cut-off
  s.filter_torque = filter_torque;
  s.align_torque = false;  // dq here is the exact velocity at the sample, not a difference
  EXPECT_TRUE(obs.configure(s, kRate));
  Vec2 q(0.5, -2.0), dq(0.0, 0.0);
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  obs.reset(model, q, dq);
  double worst = 0.0;
  for (int n = 0; n < 6000; ++n) {
    const double chatter_nm = (n % 2 == 0 ? 1.0 : -1.0) * 3.0;
    const Vec2 tau = gravityTorque(a, q) + Vec2(0.4 * std::sin(n * 0.005) + chatter_nm, -0.5 * chatter_nm);
    for (int k = 0; k < 10; ++k) {  // semi-implicit Euler at 30 kHz
      const Vec2 ddq = inertiaMatrix(a, q).inverse() * (tau - coriolisTorque(a, q, dq) - gravityTorque(a, q));
      dq += ddq / (10 * kRate);
      q += dq / (10 * kRate);
    }
    const Vec2 r = obs.update(model, q, dq, tau, dt);
    if (n > 300) worst = std::max(worst, r.cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(MomentumObserver, TorqueChatterDoesNotLeakWhenTheTorqueIsFilteredLikeTheVelocity) {
  const double filtered = worstMomentumResidualUnderChatter(true);
  const double unfiltered = worstMomentumResidualUnderChatter(false);
  EXPECT_LT(filtered, 0.005);  // N m, against 3 N m of chatter
  EXPECT_GT(unfiltered, 0.05);  // the cause is the mismatch, not the model
}

// The runtime's case: the torque is held over each period (a DAC), and dq is the
// JointStateEstimator's (backward difference of the sampled q, smoothed by alpha = 0.3).
// Chatter at 150 Hz (what the rig-like arm's stiff test gains show at a few counts per
// cycle) then leaks into r unless the torque passes the velocity
// estimator's own filter first (align_torque); a constant external torque is still found.
struct SampledRun {
  double worst_nm = 0.0;  // max |r - tau_ext| after 0.2 s
};

SampledRun runSampledChatter(bool align_torque) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec9 a = nominalParameters();
  MomentumObserverSettings s;
  s.align_torque = align_torque;
  s.velocity_smoothing = 0.3;
  MomentumObserver obs;
  EXPECT_TRUE(obs.configure(s, kRate));
  JointStateSettings js;
  js.velocity_smoothing = 0.3;
  JointStateEstimator joints;
  joints.configure(js);
  Vec2 q(0.5, -2.0), dq(0.0, 0.0);
  const Vec2 tau_ext(1.5, -0.8);
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  joints.reset(q);
  SampledRun out;
  for (int n = 0; n < 6000; ++n) {
    const double chatter_nm = 3.0 * std::sin(2.0 * M_PI * 150.0 * n / kRate);
    // Gravity compensated, a slow swing, the chatter, and an external torque that pushes
    // against a weak damping term so that the arm keeps moving.
    const Vec2 tau = gravityTorque(a, q) + Vec2(0.4 * std::sin(n * 0.005) + chatter_nm, -0.5 * chatter_nm) - 2.0 * dq;
    for (int k = 0; k < 20; ++k) {  // semi-implicit Euler at 60 kHz under the held torque
      const Vec2 ddq =
          inertiaMatrix(a, q).inverse() * (tau + tau_ext - coriolisTorque(a, q, dq) - gravityTorque(a, q));
      dq += ddq / (20 * kRate);
      q += dq / (20 * kRate);
    }
    joints.update(q, dt);  // sampled at the end of the period the torque was held over
    const Vec2 r = obs.update(model, joints.q(), joints.dq(), tau, dt);
    if (n > 600) out.worst_nm = std::max(out.worst_nm, (r - tau_ext).cwiseAbs().maxCoeff());
  }
  return out;
}

TEST(MomentumObserver, HeldTorqueAgainstDifferencedVelocityIsAlignedSampleForSample) {
  const SampledRun aligned = runSampledChatter(true);
  const SampledRun sampled = runSampledChatter(false);
  // N m, against 3 N m of chatter and 1.5 N m of tau_ext. Measured 0.005 and 0.058: what
  // is left aligned is the gravity and Coriolis terms of q, dq sampled at the period's end.
  EXPECT_LT(aligned.worst_nm, 0.01) << aligned.worst_nm;
  EXPECT_GT(sampled.worst_nm, 0.04) << sampled.worst_nm;  // the half-period and alpha lags alignment removes
  EXPECT_GT(sampled.worst_nm, 5.0 * aligned.worst_nm);
}

// A joint creeping at a constant sub-band velocity with no motor torque beyond gravity:
// r settles on the friction the observer assumes there. With the learned Coulomb step
// (B = +-6 N m for |dq| >= 0.002 rad/s) that is 0 just below the band and 6 N m just
// above; with reversal_ramp_rad_s = 0.002 it rises with |dq| and is continuous at the band.
double creepEstimateNm(double velocity_rad_s, double ramp_rad_s) {
  AdaptiveController c;
  ControllerSettings cs;
  cs.hinge.enabled = true;
  cs.hinge.coulomb_step = true;
  cs.hinge.band_low_rad_s = 0.002;
  EXPECT_TRUE(c.configure(cs));
  c.setAHat(nominalParameters());
  c.hinge(0).set(6.0, -6.0);
  const LearnedModel model{&c};
  MomentumObserver obs;
  MomentumObserverSettings s;
  s.reversal_ramp_rad_s = ramp_rad_s;
  EXPECT_TRUE(obs.configure(s, kRate));
  const Vec2 q(0.0, -M_PI), dq(velocity_rad_s, 0.0);  // sub-count creep: q does not change
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  obs.reset(model, q, dq);
  Vec2 r = Vec2::Zero();
  for (int n = 0; n < 3000; ++n) r = obs.update(model, q, dq, gravityTorque(nominalParameters(), q), dt);
  return r[0];
}

TEST(MomentumObserver, ReversalRampMakesTheCoulombStepContinuousAtTheBand) {
  EXPECT_NEAR(creepEstimateNm(0.0019, 0.0), 0.0, 1e-6);
  EXPECT_NEAR(creepEstimateNm(0.0021, 0.0), 6.0, 1e-6);
  EXPECT_NEAR(creepEstimateNm(0.0010, 0.002), 3.0, 1e-6);
  EXPECT_NEAR(creepEstimateNm(0.0019, 0.002), 5.7, 1e-6);
  EXPECT_NEAR(creepEstimateNm(0.0021, 0.002), 6.0, 1e-6);
  EXPECT_NEAR(creepEstimateNm(-0.0010, 0.002), -3.0, 1e-6);
  // A ramp narrower than the band still reaches the full step at its own width.
  EXPECT_NEAR(creepEstimateNm(0.0005, 0.001), 3.0, 1e-6);
  EXPECT_NEAR(creepEstimateNm(0.0015, 0.001), 6.0, 1e-6);
}

// A held joint whose dq flickers between 0 and 0.006 rad/s each cycle (mean 0.003, the
// learned Coulomb step of 6 N m acting from 0.002 rad/s, ramp off), q still, no motor
// torque beyond gravity: r settles on the friction the observer assumes. Of the
// low-passed dq (0.003 rad/s, above the band) that is the whole step; of the measured dq,
// then low-passed, the mean of 0 and 6 N m.
double flickerEstimateNm(FrictionVelocity where, const Vec2& dq_desired = Vec2::Zero()) {
  AdaptiveController c;
  ControllerSettings cs;
  cs.hinge.enabled = true;
  cs.hinge.coulomb_step = true;
  cs.hinge.band_low_rad_s = 0.002;
  EXPECT_TRUE(c.configure(cs));
  c.setAHat(nominalParameters());
  c.hinge(0).set(6.0, -6.0);
  const LearnedModel model{&c};
  MomentumObserver obs;
  MomentumObserverSettings s;
  s.friction_velocity = where;
  EXPECT_TRUE(obs.configure(s, kRate));
  const Vec2 q(0.0, -M_PI);
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  obs.reset(model, q, Vec2(0.003, 0.0));
  Vec2 r = Vec2::Zero();
  for (int n = 0; n < 3000; ++n) {
    const Vec2 dq(n % 2 == 0 ? 0.0 : 0.006, 0.0);
    r = obs.update(model, q, dq, gravityTorque(nominalParameters(), q), dt, dq_desired, Vec2::Zero());
  }
  return r[0];
}

TEST(MomentumObserver, FrictionOfTheMeasuredVelocityIsTheMeanOverAFlicker) {
  EXPECT_NEAR(flickerEstimateNm(FrictionVelocity::kFiltered), 6.0, 0.05);
  EXPECT_NEAR(flickerEstimateNm(FrictionVelocity::kMeasured), 3.0, 0.05);
}

// by_motion (the rig's setting): per joint, the filtered dq while the nominal rests (a
// hold) and the measured dq while it moves, the same flicker either way.
TEST(MomentumObserver, FrictionVelocityByMotionPicksPerJointFromTheNominal) {
  EXPECT_NEAR(flickerEstimateNm(FrictionVelocity::kByMotion), 6.0, 0.05);                     // a hold
  EXPECT_NEAR(flickerEstimateNm(FrictionVelocity::kByMotion, Vec2(0.003, 0.0)), 3.0, 0.05);   // tracking
  EXPECT_NEAR(flickerEstimateNm(FrictionVelocity::kByMotion, Vec2(0.0, 0.003)), 6.0, 0.05);   // joint 2 moves
}

// Issue 17: a real torque that arrives inside a reversal window. Without release_nm the
// hold hides it until the window ends; with it, the never-held residual leaves the band
// and both estimators let go. The window: a reversal at 1 s with ddq_d = 0.04 rad/s^2
// spans 0.85 .. 1.075 s; a 10 N m step on joint 1 at 0.9 s.
struct ReleaseRun {
  double residual_at_1_05 = 0.0;   // inside the window still
  double momentum_at_1_05 = 0.0;
  double residual_half_s = -1.0;   // first time past 5 N m
};

ReleaseRun runRelease(const Vec2& release_nm) {
  const AdaptiveController c = knownModel();
  const LearnedModel model{&c};
  const Vec2 q(0.0, -M_PI);
  ReversalHoldSettings hold;
  hold.enabled = true;
  hold.release_nm = release_nm;
  ResidualEstimator est;
  EXPECT_TRUE(est.configure(EllipticSpec{}, kRate, hold));
  MomentumObserver obs;
  EXPECT_TRUE(obs.configure(MomentumObserverSettings{}, kRate, hold));
  const Vec2 dt = Vec2::Constant(1.0 / kRate);
  ReleaseRun out;
  for (int n = 0; n < 4500; ++n) {
    const double t = n / kRate;
    const Vec2 dq_d = Vec2::Constant(0.04 * (t - 1.0));
    const Vec2 ddq_d = Vec2::Constant(0.04);
    const Vec2 ext(t >= 0.9 ? 10.0 : 0.0, 0.0);
    const Vec2 tau = gravityTorque(nominalParameters(), q) - ext;
    const Vec2 r = est.update(model, q, Vec2::Zero(), Vec2::Zero(), tau, dq_d, ddq_d);
    for (int i = 0; i < kJoints; ++i) {
      if (est.released(i)) obs.releaseHold(i);  // as ControlCycle::estimateForce does
    }
    const Vec2 m = obs.update(model, q, Vec2::Zero(), tau, dt, dq_d, ddq_d);
    if (out.residual_half_s < 0.0 && r[0] > 5.0) out.residual_half_s = t;
    if (n == 3150) {
      out.residual_at_1_05 = r[0];
      out.momentum_at_1_05 = m[0];
    }
  }
  return out;
}

TEST(ReversalHold, ARealTorqueInsideTheWindowReleasesTheHold) {
  const ReleaseRun held = runRelease(Vec2::Zero());
  EXPECT_LT(std::abs(held.residual_at_1_05), 1e-9);  // hidden for the whole window
  EXPECT_LT(std::abs(held.momentum_at_1_05), 1e-9);
  EXPECT_GT(held.residual_half_s, 1.075);            // seen only after it
  const ReleaseRun released = runRelease(Vec2(6.0, 6.0));
  EXPECT_NEAR(released.residual_at_1_05, 10.0, 0.3);
  EXPECT_NEAR(released.momentum_at_1_05, 10.0, 0.3);
  // Past 5 N m 44 ms after the step: the never-held path crosses the 6 N m band (its
  // filter's 18 ms delay and the rise), then the estimate's own filter takes the step.
  EXPECT_GT(released.residual_half_s, 0.93);
  EXPECT_LT(released.residual_half_s, 0.95);
}

// The band must stand above the artifact the hold exists for (runReversal's +-7 N m flip
// of the learned step, with the filter's overshoot): at 10 N m the hold still keeps the
// estimate clean; at 3 N m the artifact itself releases it.
TEST(ReversalHold, ABandAboveTheFrictionArtifactKeepsTheHold) {
  ReversalHoldSettings hold;
  hold.enabled = true;
  hold.release_nm = Vec2(10.0, 10.0);
  EXPECT_LT(runReversal(hold).worst_nm, 1e-9);
  hold.release_nm = Vec2(3.0, 3.0);
  EXPECT_GT(runReversal(hold).worst_nm, 1.0);
}

TEST(Postprocess, ThresholdShrinksByTheVelocityDependentAmount) {
  ThresholdSettings t;
  EXPECT_DOUBLE_EQ(velocityThreshold(t, 0.0), 2.0);
  EXPECT_DOUBLE_EQ(velocityThreshold(t, 0.015), 1.5);
  EXPECT_DOUBLE_EQ(velocityThreshold(t, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(softThreshold(3.0, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(softThreshold(-3.0, 2.0), -1.0);
  EXPECT_DOUBLE_EQ(softThreshold(1.5, 2.0), 0.0);
}

TEST(MovingAverage, EqualsTheDirectMeanOfTheLastWindow) {
  MovingAverage avg;
  avg.configure(300);
  std::mt19937 rng(5);
  std::normal_distribution<double> x(3.0, 2.0);
  std::vector<double> all;
  for (int n = 0; n < 100000; ++n) {
    all.push_back(x(rng) + (n > 50000 ? 1e6 : 0.0));  // a large level change stresses the running sum
    avg.push(all.back());
    if (n % 997 == 0 || n == 50300) {
      const int count = std::min<int>(300, all.size());
      double sum = 0.0;
      for (int k = all.size() - count; k < static_cast<int>(all.size()); ++k) sum += all[k];
      ASSERT_NEAR(avg.mean(), sum / count, 1e-12 * std::max(1.0, std::abs(sum / count))) << n;
    }
  }
  avg.clear();
  avg.push(4.0);
  EXPECT_DOUBLE_EQ(avg.mean(), 4.0);
}

TEST(Postprocess, LowVelocityAverageRestartsWhenEnteringTheRegime) {
  PostprocessSettings s;
  s.average.enabled = true;
  s.average.window_s = 0.01;  // 30 samples
  EstimatePostprocessor post;
  post.configure(s, kRate);
  const Mat32 j = translationalJacobian(kLinks, Vec2(0.0, -M_PI));
  EstimateStages out;
  for (int n = 0; n < 10; ++n) out = post.update(Vec2(1.0, 0.0), Vec2(0.5, 0.5), j);  // fast: passes through
  EXPECT_DOUBLE_EQ(out.averaged_nm[0], 1.0);
  out = post.update(Vec2(3.0, 0.0), Vec2::Zero(), j);  // slow: average of samples since entering
  EXPECT_DOUBLE_EQ(out.averaged_nm[0], 3.0);
  out = post.update(Vec2(5.0, 0.0), Vec2::Zero(), j);
  EXPECT_DOUBLE_EQ(out.averaged_nm[0], 4.0);
  for (int n = 0; n < 100; ++n) out = post.update(Vec2(7.0, 0.0), Vec2::Zero(), j);
  EXPECT_DOUBLE_EQ(out.averaged_nm[0], 7.0);  // only the last 30 samples count
}

TEST(Postprocess, NearTheSingularityTheForceStaysFinite) {
  EstimatePostprocessor post;
  const PostprocessSettings settings;  // sigma_0 = lambda = 0.02 m
  post.configure(settings, kRate);
  const Vec2 tau(2.0, 1.0);
  const double lambda = settings.pinv_damping_m, sigma0 = settings.pinv_min_singular_m;
  // At q2 = +-pi/2 both columns of J point the same way: J = u w^T with w = (l1, +-l2), rank 1,
  // smallest singular value 0, so the damping is at its full lambda and (3-5) gives exactly
  // F = u (w . tau) / (|w|^2 + lambda^2): 6.155 N and 1.227 N here.
  for (double sign : {1.0, -1.0}) {
    const double q2 = sign * M_PI / 2;
    const EstimateStages out = post.update(tau, Vec2::Zero(), translationalJacobian(kLinks, Vec2(0.2, q2)));
    const Vec2 w(kLinks.l1_m, sign * kLinks.l2_m);
    const double exact = std::abs(w.dot(tau)) / (w.squaredNorm() + lambda * lambda);
    EXPECT_TRUE(out.damped);
    EXPECT_NEAR(out.force_n.norm(), exact, 1e-6 * exact) << q2;
  }
  EXPECT_NEAR(std::abs(Vec2(kLinks.l1_m, kLinks.l2_m).dot(tau)) / (0.194 * 0.194 + 0.259 * 0.259 + lambda * lambda),
              6.155, 1e-3);
  // Everywhere near it: with the damping growing as lambda^2 (1 - sigma^2 / sigma0^2), the
  // gain of a singular direction is sigma / (sigma^2 + lambda^2 (1 - sigma^2/sigma0^2)),
  // which for lambda = sigma0 is sigma / sigma0^2 <= 1 / sigma0, reached at the edge of the
  // damped band. So |F| <= |tau| / sigma0 = 112 N (not |tau| / (2 lambda) = 56 N, the bound
  // of a constant damping), and the sweep comes within 1 % of it: the bound is the real one.
  double worst_gain = 0.0;
  for (double q2 = M_PI / 2 - 0.3; q2 <= M_PI / 2 + 0.3; q2 += 2e-5) {
    const Mat32 j = translationalJacobian(kLinks, Vec2(0.2, q2));
    const Mat32 pinv = transposePseudoInverse(j, sigma0, lambda).value;
    const double gain = (pinv.transpose() * pinv).eigenvalues().real().maxCoeff();
    worst_gain = std::max(worst_gain, std::sqrt(gain));
  }
  EXPECT_LE(worst_gain, 1.0 / sigma0 * (1.0 + 1e-9));
  EXPECT_GE(worst_gain, 0.99 / sigma0);
}

TEST(Fts, ChainMapsKnownSensorForcesToTheWorldAtSeveralPoses) {
  FtsSettings s;
  s.threshold_n = 0.0;
  Wrench raw;
  raw.force_n = Vec3(1.0, 2.0, 3.0);
  // q = 0: R = I. World = (1, -2, 3) - (-10, 0.9, -20) + (0, 0, 4.2434) = (11, -2.9, 27.2434).
  FtsForces out = processFts(s, raw, Vec2(0.0, 0.0), translationalJacobian(kLinks, Vec2(0.0, 0.0)));
  EXPECT_LT((out.world_n - Vec3(11.0, -2.9, 27.2434)).norm(), 1e-12);
  // q = (pi/2, 0): R = [[0,0,-1],[0,1,0],[1,0,0]] -> (-23, -2.9, 11 + 4.2434).
  out = processFts(s, raw, Vec2(M_PI / 2, 0.0), translationalJacobian(kLinks, Vec2(M_PI / 2, 0.0)));
  EXPECT_LT((out.world_n - Vec3(-23.0, -2.9, 15.2434)).norm(), 1e-12);
  // q = (0, pi/2): R = [[0,-1,0],[1,0,0],[0,0,1]] -> (2.9, 11, 27.2434).
  out = processFts(s, raw, Vec2(0.0, M_PI / 2), translationalJacobian(kLinks, Vec2(0.0, M_PI / 2)));
  EXPECT_LT((out.world_n - Vec3(2.9, 11.0, 27.2434)).norm(), 1e-12);
  // The simulated sensor is the inverse of the chain, at any pose; projection (3-6) and
  // the 4 N threshold follow.
  s.threshold_n = 4.0;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), force(-30.0, 30.0);
  for (int n = 0; n < 50; ++n) {
    const Vec2 q(angle(rng), angle(rng));
    const Vec3 f(force(rng), force(rng), force(rng));
    const Mat32 j = translationalJacobian(kLinks, q);
    const FtsForces back = processFts(s, simulatedFtsReading(s, f, q), q, j);
    EXPECT_LT((back.world_n - f).norm(), 1e-9);
    const Vec3 projected = projectOntoJointSpace(j, f, s.pinv_min_singular_m, s.pinv_damping_m);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(back.projected_n[k], std::abs(projected[k]) < 4.0 ? 0.0 : projected[k], 1e-9);
    }
  }
}

}  // namespace
}  // namespace armd
