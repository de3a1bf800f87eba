#include <cmath>
#include <gtest/gtest.h>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/arm_model.hpp"
#include "armd/core/hinge_friction.hpp"

namespace armd {
namespace {

TEST(Deadzone, RemovesPhiAroundZeroIncludingTheNegativeBranch) {
  const double phi = 0.001;
  EXPECT_DOUBLE_EQ(deadzone(0.0005, phi), 0.0);
  EXPECT_DOUBLE_EQ(deadzone(-0.0009, phi), 0.0);
  EXPECT_NEAR(deadzone(0.003, phi), 0.002, 1e-15);
  EXPECT_NEAR(deadzone(-0.003, phi), -0.002, 1e-15);  // printed without this branch
  EXPECT_DOUBLE_EQ(deadzone(0.001, phi), 0.0);
}

ControllerSettings settings() {
  ControllerSettings s;
  s.rbf[0] = RbfLattice{10.5, -20, 20};
  s.rbf[1] = RbfLattice{10.5, -20, 20};
  return s;
}

TEST(AdaptiveController, TorqueIsYaPlusFrictionMinusKdS) {
  AdaptiveController c;
  ASSERT_TRUE(c.configure(settings()));
  c.setAHat(nominalParameters());
  c.rbf(0).setCoefficient(25, 0.4);  // node k = 5 of joint 1
  JointState st;
  st.q = Vec2(0.2, -3.0);
  st.dq = Vec2(5.0 / 10.5, -0.1);
  st.dt_s = Vec2(1e-3, 1e-3);
  DesiredState d;
  d.q = Vec2(0.21, -2.99);
  d.dq = Vec2(0.5, -0.12);
  d.ddq = Vec2(0.3, 0.1);
  const ControlOutput out = c.update(st, d, ControlMode::kTrain, false);
  const Vec2 lambda(5000.0 / 300.0, 5000.0 / 300.0);
  const Vec2 e = st.q - d.q, de = st.dq - d.dq;
  const Vec2 s = de + lambda.cwiseProduct(e);
  const Vec2 dq_r = d.dq - lambda.cwiseProduct(e), ddq_r = d.ddq - lambda.cwiseProduct(de);
  const Vec2 expected = regressorControl(st.q, st.dq, dq_r, ddq_r) * nominalParameters() + Vec2(0.4, 0.0) -
                        Vec2(300.0, 300.0).cwiseProduct(s);
  EXPECT_LT((out.torque_nm - expected).norm(), 1e-9);
  // Equivalent PD form of the old code: model torque - Kp e - Kd de.
  const Vec2 pd = regressorControl(st.q, st.dq, dq_r, ddq_r) * nominalParameters() + Vec2(0.4, 0.0) -
                  Vec2(5000, 5000).cwiseProduct(e) - Vec2(300, 300).cwiseProduct(de);
  EXPECT_LT((out.torque_nm - pd).norm(), 1e-9);
  EXPECT_EQ(c.aHat(), nominalParameters());  // not adapting
}

TEST(AdaptiveController, AdaptationFollowsMinusGammaYtSDeltaWithEachJointsDt) {
  AdaptiveController c;
  ControllerSettings s = settings();
  ASSERT_TRUE(c.configure(s));
  JointState st;
  st.q = Vec2(0.3, -2.5);
  st.dq = Vec2(0.2, 0.1);
  st.dt_s = Vec2(1e-3, 2e-3);
  DesiredState d;
  d.q = st.q - Vec2(0.01, -0.02);
  d.dq = st.dq;
  d.ddq = Vec2(0.5, -0.4);
  const ControlOutput out = c.update(st, d, ControlMode::kTrain, true);
  const Vec2 lambda = s.train.kp.cwiseQuotient(s.train.kd);
  const Vec2 e = st.q - d.q;
  const Mat29 y = regressorControl(st.q, st.dq, d.dq - lambda.cwiseProduct(e), d.ddq);
  // First trapezoidal step from zero: a = dt_i / 2 * (-Gamma y_i^T s_delta_i), summed over rows.
  Vec9 expected = Vec9::Zero();
  for (int i = 0; i < 2; ++i) {
    expected += 0.5 * st.dt_s[i] * (-s.gamma.cwiseProduct(y.row(i).transpose()) * out.s_delta[i]);
  }
  EXPECT_LT((c.aHat() - expected).norm(), 1e-12);
  EXPECT_NE(out.s_delta[0], 0.0);
  // Test mode gains change Lambda and Kd.
  const ControlOutput test_out = c.update(st, d, ControlMode::kTest, false);
  EXPECT_NEAR(test_out.s[0], 320000.0 / 1700.0 * e[0], 1e-9);
}

TEST(AdaptiveController, OneDofModeKeepsTheHeldJointOutOfAdaptation) {
  AdaptiveController c;
  ControllerSettings s = settings();
  s.dof = DofMode::kPitchOnly;
  ASSERT_TRUE(c.configure(s));
  JointState st;
  st.q = Vec2(0.3, -3.0);
  st.dq = Vec2(0.2, 0.3);
  st.dt_s = Vec2(1e-3, 1e-3);
  DesiredState d;
  d.q = Vec2(0.25, -3.05);
  const ControlOutput out = c.update(st, d, ControlMode::kTrain, true);
  EXPECT_EQ(out.s_delta[1], 0.0);
  EXPECT_NE(out.s_delta[0], 0.0);
  EXPECT_EQ(c.aHat()[2], 0.0);  // a3 is driven only by joint 2's s_delta
  for (int n = 0; n < c.rbf(1).nodeCount(); ++n) EXPECT_EQ(c.rbf(1).coefficient(n), 0.0);
}

TEST(AdaptiveController, RejectsNonPositiveGains) {
  AdaptiveController c;
  ControllerSettings s = settings();
  s.test.kd[1] = 0.0;
  EXPECT_FALSE(c.configure(s));
}

TEST(AdaptiveController, ModelTorqueIsTheFeedbackFreeLawAlongTheDesiredMotion) {
  AdaptiveController c;
  ControllerSettings s = settings();
  s.hinge = HingeSettings{true, 2000.0, 0.002, 0.02};
  ASSERT_TRUE(c.configure(s));
  c.setAHat(nominalParameters());
  c.rbf(0).setCoefficient(25, 0.4);  // node k = 5 of joint 1: v = 5 / 10.5 rad/s
  c.hinge(1).set(0.7, -0.6);
  DesiredState d;
  d.q = Vec2(0.3, -2.9);
  d.dq = Vec2(5.0 / 10.5, -0.01);  // joint 1 on its node, joint 2 in the hinge band
  d.ddq = Vec2(0.2, -0.4);
  const Vec2 expected = regressorEstimation(d.q, d.dq, d.ddq) * nominalParameters() + Vec2(0.4, -0.6);
  EXPECT_LT((c.modelTorque(d) - expected).norm(), 1e-12);
  // On the desired motion with zero error, the control law (2-48) gives exactly this.
  JointState state;
  state.q = d.q;
  state.dq = d.dq;
  state.dt_s = Vec2::Constant(1.0 / 3000.0);
  const ControlOutput out = c.update(state, d, ControlMode::kTest, false);
  EXPECT_LT((out.torque_nm - c.modelTorque(d)).norm(), 1e-12);
}

TEST(HingeFriction, ActsOnlyInItsBandAndLearnsTrapezoidally) {
  HingeFriction h;
  h.configure(HingeSettings{true, 2000.0, 0.002, 0.02}, 0);
  h.set(0.5, -0.4);
  EXPECT_EQ(h.evaluate(0.01), 0.5);
  EXPECT_EQ(h.evaluate(-0.01), -0.4);
  EXPECT_EQ(h.evaluate(0.001), 0.0);
  EXPECT_EQ(h.evaluate(0.05), 0.0);
  h.set(0.0, 0.0);
  h.adapt(0.01, 0.001, 1e-3);
  EXPECT_NEAR(h.positive(), 0.5 * 1e-3 * (-2000.0 * 0.001), 1e-15);
  h.adapt(0.01, 0.001, 1e-3);
  EXPECT_NEAR(h.positive(), 1.5e-3 * (-2000.0 * 0.001), 1e-15);  // dt/2 r + dt/2 (r + r)
  EXPECT_EQ(h.negative(), 0.0);
  HingeFriction step;
  HingeSettings coulomb{true, 2000.0, 0.002, 0.02};
  coulomb.coulomb_step = true;  // the same terms, on above the band as well
  step.configure(coulomb, 0);
  step.set(0.5, -0.4);
  EXPECT_EQ(step.evaluate(0.01), 0.5);
  EXPECT_EQ(step.evaluate(0.8), 0.5);
  EXPECT_EQ(step.evaluate(-3.0), -0.4);
  EXPECT_EQ(step.evaluate(0.001), 0.0);   // below the band: still off
  EXPECT_EQ(step.evaluate(-0.0015), 0.0);
  step.set(0.0, 0.0);
  step.adapt(-0.5, 0.001, 1e-3);  // learns above the band too
  EXPECT_NEAR(step.negative(), 0.5 * 1e-3 * (-2000.0 * 0.001), 1e-15);
  HingeFriction off;
  off.configure(HingeSettings{}, 0);
  off.set(1.0, 1.0);
  EXPECT_EQ(off.evaluate(0.01), 0.0);  // disabled by default
}


// The Dahl direction state (issue 28): exact over any monotone displacement, so one step of
// 3 x_p and 300 steps of x_p / 100 agree to rounding; a one-count flicker barely moves it.
TEST(DirectionState, IsExactOverMonotoneDisplacementAndDampsAFlicker) {
  const double xp = 2e-5;
  DirectionState one, many;
  one.advance(0.0, xp);
  many.advance(0.0, xp);
  one.advance(3.0 * xp, xp);
  for (int k = 1; k <= 300; ++k) many.advance(3.0 * xp * k / 300.0, xp);
  EXPECT_NEAR(one.value(), 1.0 - std::exp(-3.0), 1e-12);
  EXPECT_NEAR(many.value(), one.value(), 1e-12);
  // Back by 6 x_p: from h = 1 - e^-3 to -1 + (h + 1) e^-6.
  one.advance(-3.0 * xp, xp);
  EXPECT_NEAR(one.value(), -1.0 + (2.0 - std::exp(-3.0)) * std::exp(-6.0), 1e-12);
  // Saturated, then one encoder count (1.75 urad) back and forth: |dh| <= 2 (1 - e^-c/xp).
  DirectionState d;
  d.advance(0.0, xp);
  d.advance(1e-3, xp);
  EXPECT_NEAR(d.value(), 1.0, 1e-15);
  const double count = 1.75e-6;
  d.advance(1e-3 - count, xp);
  EXPECT_GT(d.value(), 1.0 - 2.0 * (1.0 - std::exp(-count / xp)) - 1e-12);
  EXPECT_GT(d.value(), 0.8);
  const double back = d.value();
  d.advance(1e-3, xp);  // and forward again: 1 + (h - 1) e^-c/xp
  EXPECT_NEAR(d.value(), 1.0 + (back - 1.0) * std::exp(-count / xp), 1e-12);
  DirectionState still;  // no motion: h stays where it was (friction held at rest)
  still.reset(-0.4);
  still.advance(0.2, xp);
  still.advance(0.2, xp);
  EXPECT_EQ(still.value(), -0.4);
}

TEST(HingeFriction, WithPreslidingFollowsThePathAndLearnsByItsWeights) {
  HingeSettings s{true, 2000.0, 0.002, 0.02};
  s.presliding_rad[1] = 1e-4;
  HingeFriction h;
  h.configure(s, 1);
  ASSERT_TRUE(h.followsPath());
  h.set(5.0, -4.0);
  h.advance(0.0);
  h.advance(0.01);  // slid forward: h = 1
  EXPECT_NEAR(h.evaluate(0.0), 5.0, 1e-12);    // held at rest: the velocity does not matter
  EXPECT_NEAR(h.evaluate(-0.3), 5.0, 1e-12);
  EXPECT_EQ(h.steadyState(-0.3), -4.0);        // the static curve: h = sgn v
  h.advance(0.01 - 1e-4);                      // back by x_p: h = -1 + 2 e^-1
  const double hv = -1.0 + 2.0 * std::exp(-1.0);
  EXPECT_NEAR(h.direction(), hv, 1e-12);
  EXPECT_NEAR(h.evaluate(0.0), -4.0 * -hv, 1e-12);  // hv = -0.26: on B-, at |h|
  h.advance(0.01 - 1e-3);                           // 9 x_p further back
  EXPECT_NEAR(h.evaluate(0.0), -4.0 * (1.0 - (1.0 + hv) * std::exp(-9.0)), 1e-12);
  // dB/dt = -gamma w s_delta, w = max(h, 0) for B+, max(-h, 0) for B-, trapezoidal.
  h.set(0.0, 0.0);
  h.resetIntegrator();
  h.adaptAt(0.5, 0.001, 1e-3);
  EXPECT_NEAR(h.positive(), 0.5 * 1e-3 * (-2000.0 * 0.5 * 0.001), 1e-15);
  EXPECT_EQ(h.negative(), 0.0);
  h.adaptAt(-1.0, 0.001, 1e-3);
  EXPECT_NEAR(h.positive(), 1e-3 * (-2000.0 * 0.5 * 0.001), 1e-15);  // only its previous half
  EXPECT_NEAR(h.negative(), 0.5 * 1e-3 * (-2000.0 * 0.001), 1e-15);
  HingeFriction joint0;  // joint 1 has no presliding distance: the velocity step
  joint0.configure(s, 0);
  EXPECT_FALSE(joint0.followsPath());
}

// With feedforward: desired the law feeds forward the hinge term of the desired path; the
// estimators' learnedFriction is of the measured path. A stuck joint whose desired motion reverses: the law's friction
// turns with the desired motion, the estimators' stays with the joint.
TEST(AdaptiveController, WithDesiredFeedforwardTheLawFollowsTheDesiredPathAndTheEstimatorsTheMeasured) {
  ControllerSettings s;
  s.hinge = HingeSettings{true, 2000.0, 0.002, 0.02};
  s.hinge.presliding_rad[0] = s.hinge.presliding_rad[1] = 1e-5;
  s.hinge.desired_path_feedforward = true;
  AdaptiveController c;
  ASSERT_TRUE(c.configure(s));
  c.hinge(0).set(6.0, -6.0);
  JointState state;
  state.dt_s = Vec2::Constant(1.0 / 3000.0);
  DesiredState d;
  // Both paths forward by 1 mrad.
  d.dq = Vec2(0.01, 0.0);  // the desired path moves (at rest the law keeps the velocity step)
  for (double q : {0.0, 1e-3}) {
    state.q = d.q = Vec2(q, 0.0);
    c.advanceFrictionState(state.q);
    c.update(state, d, ControlMode::kTest, false);
  }
  EXPECT_NEAR(c.learnedFriction(0, 0.0), 6.0, 1e-9);
  // The desired motion turns back by 0.1 mrad; the joint stays (stuck).
  d.q = Vec2(0.9e-3, 0.0);
  d.dq = Vec2(-0.01, 0.0);
  c.advanceFrictionState(state.q);
  const ControlOutput out = c.update(state, d, ControlMode::kTest, false);
  EXPECT_NEAR(out.friction_nm[0], -6.0 * (1.0 - 2.0 * std::exp(-10.0)), 1e-6);  // the law: turned
  EXPECT_NEAR(c.learnedFriction(0, 0.0), 6.0, 1e-9);                            // the estimators: held
  // The desired path comes to rest: the law feeds forward what the estimators subtract.
  d.dq = Vec2::Zero();
  EXPECT_EQ(c.update(state, d, ControlMode::kTest, false).friction_nm[0], c.learnedFriction(0, 0.0));
}

// The dither keeps a joint sliding that a velocity-only model cannot hold still; a joint
// whose hinge terms follow the path gets none (issue 28: on the LuGre plant with the
// identified model the stationary estimate is the same with and without it).
TEST(AdaptiveController, TheDitherLeavesOutAJointThatFollowsThePath) {
  ControllerSettings s;
  s.hinge = HingeSettings{true, 2000.0, 0.002, 0.02};
  s.hinge.presliding_rad[1] = 1e-4;  // joint 2 follows the path, joint 1 keeps the velocity step
  s.dither.amplitude_nm = Vec2(1.0, 1.0);
  s.dither.hinge_fraction = 1.0;
  s.dither.frequency_hz = 200.0;
  AdaptiveController c;
  ASSERT_TRUE(c.configure(s));
  c.hinge(0).set(6.0, -7.0);
  c.hinge(1).set(4.0, -3.0);
  const double t_s = 1.0 / 800.0;  // a quarter period: sin = 1
  const Vec2 dither = c.ditherTorque(t_s);
  EXPECT_NEAR(dither[0], 1.0 + 7.0, 1e-12);  // amplitude + hinge_fraction max(|B+|, |B-|)
  EXPECT_EQ(dither[1], 0.0);
}

}  // namespace
}  // namespace armd
