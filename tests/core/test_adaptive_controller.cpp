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
  h.configure(HingeSettings{true, 2000.0, 0.002, 0.02});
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
  step.configure(coulomb);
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
  off.configure(HingeSettings{});
  off.set(1.0, 1.0);
  EXPECT_EQ(off.evaluate(0.01), 0.0);  // disabled by default
}

}  // namespace
}  // namespace armd
