#include <gtest/gtest.h>

#include <cmath>

#include "armd/core/admittance.hpp"

namespace armd {
namespace {

constexpr double kDt = 1.0 / 3000.0;

DesiredState at(const Vec2& q) {
  DesiredState d;
  d.q = q;
  return d;
}

AdmittanceSettings stepSettings() {
  AdmittanceSettings s;
  s.ramp_s = 0.0;  // a true step, for the analytic comparison
  return s;
}

TEST(Admittance, DeflectionFollowsTheAnalyticMassSpringDamper) {
  Admittance a;
  ASSERT_TRUE(a.configure(stepSettings()));
  const DesiredState nominal = at(Vec2(0.0, -M_PI));
  a.reset(nominal);
  const double m = 100, c = 2000, k = 200, f = 6.0;
  const double disc = std::sqrt(c * c - 4 * m * k);
  const double s1 = (-c + disc) / (2 * m), s2 = (-c - disc) / (2 * m);
  double worst = 0.0;
  for (int n = 1; n <= 30 * 3000; ++n) {
    const AdmittanceOutput out = a.update(nominal, Vec3(0.0, f, 0.0), true, kDt);
    const double t = n * kDt;
    // Step response of m x'' + c x' + k x = f from rest.
    const double x = f / k * (1.0 + (s2 * std::exp(s1 * t) - s1 * std::exp(s2 * t)) / (s1 - s2));
    worst = std::max(worst, std::abs(out.deflection_m[1] - x));
    ASSERT_NEAR(out.deflection_m[0], 0.0, 1e-15);
  }
  EXPECT_LT(worst, 1e-6);  // m, against a 3 cm deflection (trapezoidal truncation ~2e-7)
  double slow, fast;
  admittanceTimeConstants(m, c, k, &slow, &fast);
  EXPECT_NEAR(slow, 9.95, 0.01);  // "about 10 s" for the defaults
  EXPECT_NEAR(fast, 0.0503, 0.001);
}

// The deflection integrator is the trapezoidal rule: second order. A smooth push on a fast
// axis (m = 1 kg, c = 30 N s/m, k = 200 N/m) against a fine RK4 reference: halving dt
// divides the error by about 4 (explicit Euler, or averaging only the force, gives 2).
TEST(Admittance, DeflectionIntegratorIsSecondOrder) {
  const double m = 1.0, c = 30.0, k = 200.0, f_peak = 2.0, rise_s = 0.1, end_s = 0.3;
  auto force = [&](double t) { return t < rise_s ? f_peak * std::pow(std::sin(0.5 * M_PI * t / rise_s), 2) : f_peak; };
  // Reference: RK4 at 1 us.
  double x = 0.0, v = 0.0;
  const double h_ref = 1e-6;
  auto accel = [&](double t, double xx, double vv) { return (force(t) - c * vv - k * xx) / m; };
  for (double t = 0.0; t < end_s - 0.5 * h_ref; t += h_ref) {
    const double k1x = v, k1v = accel(t, x, v);
    const double k2x = v + 0.5 * h_ref * k1v, k2v = accel(t + 0.5 * h_ref, x + 0.5 * h_ref * k1x, v + 0.5 * h_ref * k1v);
    const double k3x = v + 0.5 * h_ref * k2v, k3v = accel(t + 0.5 * h_ref, x + 0.5 * h_ref * k2x, v + 0.5 * h_ref * k2v);
    const double k4x = v + h_ref * k3v, k4v = accel(t + h_ref, x + h_ref * k3x, v + h_ref * k3v);
    x += h_ref / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h_ref / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  auto error = [&](double dt) {
    AdmittanceSettings s = stepSettings();
    s.mass_kg = Vec3::Constant(m);
    s.damping_ns_m = Vec3::Constant(c);
    s.stiffness_n_m = Vec3::Constant(k);
    s.max_speed_m_s = 10.0;
    s.max_joint_speed_rad_s = 100.0;
    s.max_joint_accel_rad_s2 = 1e6;
    Admittance a;
    EXPECT_TRUE(a.configure(s));
    const DesiredState nominal = at(Vec2(0.0, -M_PI));
    a.reset(nominal);
    AdmittanceOutput out;
    const int steps = static_cast<int>(std::lround(end_s / dt));
    for (int n = 1; n <= steps; ++n) out = a.update(nominal, Vec3(0.0, force(n * dt), 0.0), true, dt);
    EXPECT_FALSE(out.clamped);
    return std::abs(out.deflection_m[1] - x);
  };
  const double e1 = error(1e-3), e2 = error(5e-4), e3 = error(2.5e-4);
  EXPECT_GT(x, 0.008);  // 8.4 mm: the push did deflect it
  EXPECT_LT(e1, 1e-5 * x * 100);
  EXPECT_NEAR(e1 / e2, 4.0, 0.4) << e1 << " " << e2;
  EXPECT_NEAR(e2 / e3, 4.0, 0.4) << e2 << " " << e3;
}

TEST(Admittance, StepNumberIsDtTimesTheFastestMode) {
  EXPECT_NEAR(admittanceStepNumber(100.0, 2000.0, 0.0, 1.0 / 3000), 2000.0 / 100 / 3000, 1e-15);  // dt c / m
  // Defaults: fast mode 1 / 0.0503 s = 19.9 /s -> 0.0066 at 3 kHz.
  EXPECT_NEAR(admittanceStepNumber(100.0, 2000.0, 200.0, 1.0 / 3000), 1.0 / 0.05025 / 3000, 1e-4);
  // Underdamped: |s| = sqrt(k / m).
  EXPECT_NEAR(admittanceStepNumber(1.0, 0.0, 400.0, 0.01), 0.2, 1e-12);
  // The step number governs the discrete pole z = (1 - n/2) / (1 + n/2) of the fast mode:
  // c/m = 6000 /s at 3 kHz is n = 2, z = 0 -- the config refuses n >= 1 (z <= 1/3).
  AdmittanceSettings s = stepSettings();
  s.mass_kg = Vec3::Constant(1.0);
  s.damping_ns_m = Vec3::Constant(6000.0);
  s.stiffness_n_m = Vec3::Zero();
  s.max_speed_m_s = 100.0;
  Admittance a;
  ASSERT_TRUE(a.configure(s));
  const DesiredState nominal = at(Vec2(0.0, -M_PI));
  a.reset(nominal);
  a.update(nominal, Vec3(0.0, 6.0, 0.0), true, kDt);
  const double v1 = a.update(nominal, Vec3(0.0, 6.0, 0.0), true, kDt).deflection_rate_m_s[1];
  // v -> f / c = 1 mm/s; with z = 0 the implicit step lands on it at once, no overshoot.
  EXPECT_NEAR(v1, 6.0 / 6000.0, 1e-9);
}

TEST(Admittance, InverseKinematicsRoundTripAndNoDriftWithoutForce) {
  Admittance a;
  ASSERT_TRUE(a.configure(stepSettings()));
  const LinkLengths links;
  // A moving nominal (4-9 like) and no force: q_d stays on it for a minute.
  DesiredState nominal;
  double worst = 0.0;
  for (int n = 0; n < 60 * 3000; ++n) {
    const double t = n * kDt, w = 2 * M_PI * 0.05;
    nominal.q = Vec2(-0.6 + 0.4 * (1 - std::cos(w * t)), -M_PI + 0.4 * (1 - std::cos(w * t)));
    nominal.dq = Vec2::Constant(0.4 * w * std::sin(w * t));
    nominal.ddq = Vec2::Constant(0.4 * w * w * std::cos(w * t));
    if (n == 0) a.reset(nominal);
    const AdmittanceOutput out = a.update(nominal, Vec3::Zero(), true, kDt);
    worst = std::max(worst, (out.desired.q - nominal.q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9);
  // With a held deflection in the arm's range, p(q_d) lands on x_n + deflection.
  const DesiredState still = at(Vec2(0.1, -2.9));
  a.reset(still);
  AdmittanceOutput out;
  for (int n = 0; n < 100 * 3000; ++n) out = a.update(still, Vec3(0.0, 4.0, 0.0), true, kDt);
  const Vec3 reached = forwardKinematics(links, out.desired.q) - forwardKinematics(links, still.q);
  const Mat32 j = translationalJacobian(links, out.desired.q);
  // What is left between target and reach is orthogonal to the arm's directions.
  EXPECT_LT((j.transpose() * (out.deflection_m - reached)).norm(), 1e-6);
  EXPECT_NEAR(out.deflection_m[1], 4.0 / 200.0, 1e-4);
}

TEST(Admittance, ClampsDeflectionSpeedAndJointLimitsWithoutWindUp) {
  AdmittanceSettings s = stepSettings();
  s.max_deflection_m = 0.05;
  s.max_speed_m_s = 0.02;
  Admittance a;
  ASSERT_TRUE(a.configure(s));
  const DesiredState nominal = at(Vec2(0.0, -M_PI));
  a.reset(nominal);
  AdmittanceOutput out;
  bool clamped = false;
  for (int n = 0; n < 20 * 3000; ++n) {
    out = a.update(nominal, Vec3(0.0, 40.0, 0.0), true, kDt);  // F/k = 0.2 m: beyond the limit
    ASSERT_LE(out.deflection_m.norm(), 0.05 + 1e-12);
    ASSERT_LE(out.deflection_rate_m_s.norm(), 0.02 + 1e-12);
    clamped = clamped || out.clamped;
  }
  EXPECT_TRUE(clamped);
  EXPECT_NEAR(out.deflection_m.norm(), 0.05, 1e-9);

  // Joint limit: nominal 0.1 rad inside the pitch limit, a force pushing joint 1 out.
  AdmittanceSettings lim = stepSettings();
  lim.soft_limit_rad = Vec2(0.3, 15.0);
  lim.soft_limit_margin_rad = 0.05;
  Admittance b;
  ASSERT_TRUE(b.configure(lim));
  const DesiredState near_limit = at(Vec2(0.15, -M_PI));
  b.reset(near_limit);
  const Vec3 push = -30.0 * translationalJacobian(LinkLengths{}, near_limit.q).col(0).normalized();
  Vec2 prev_dq = Vec2::Zero();
  for (int n = 0; n < 30 * 3000; ++n) {
    out = b.update(near_limit, push, true, kDt);
    ASSERT_LE(std::abs(out.desired.q[0]), 0.25 + 1e-12);
    // It brakes into the limit: no velocity step, bounded acceleration.
    ASSERT_LE(std::abs(out.desired.dq[0] - prev_dq[0]), 3e-3) << n;  // was a 0.26 rad/s step at the limit
    ASSERT_LE(std::abs(out.desired.ddq[0]), 2.0 + 1e-9);
    prev_dq = out.desired.dq;
  }
  EXPECT_NEAR(std::abs(out.desired.q[0]), 0.25, 1e-3);
  // Released: q_d starts back at once, no accumulated deflection to unwind first.
  out = b.update(near_limit, Vec3::Zero(), true, kDt);
  for (int n = 0; n < 3000; ++n) out = b.update(near_limit, Vec3::Zero(), true, kDt);
  EXPECT_LT(std::abs(out.desired.q[0]), 0.25 - 1e-3);
}

TEST(Admittance, SwitchingOnAndChangingParametersIsBumpless) {
  Admittance a;
  AdmittanceSettings s;  // with the default 0.5 s force ramp
  ASSERT_TRUE(a.configure(s));
  const DesiredState nominal = at(Vec2(0.0, -M_PI));
  a.reset(nominal);
  // Inactive: the nominal passes through exactly.
  AdmittanceOutput out = a.update(nominal, Vec3(0.0, 20.0, 0.0), false, kDt);
  EXPECT_EQ(out.desired.q, nominal.q);
  // Switched on under a standing 20 N: the first step moves q_d by almost nothing.
  out = a.update(nominal, Vec3(0.0, 20.0, 0.0), true, kDt);
  EXPECT_LT((out.desired.q - nominal.q).norm(), 1e-9);
  Vec2 prev = out.desired.q;
  double worst_step = 0.0;
  for (int n = 0; n < 10 * 3000; ++n) {
    if (n == 5 * 3000) a.setParameters(Vec3::Constant(50), Vec3::Constant(500), Vec3::Constant(800));
    out = a.update(nominal, Vec3(0.0, 20.0, 0.0), true, kDt);
    worst_step = std::max(worst_step, (out.desired.q - prev).norm());
    prev = out.desired.q;
  }
  // Never more than max_joint_speed_rad_s per cycle, also at the parameter switch.
  EXPECT_LE(worst_step, 0.5 * kDt * std::sqrt(2.0) + 1e-12);
  // Switched off: relaxes through the dynamics, no jump back.
  const Vec2 before = out.desired.q;
  out = a.update(nominal, Vec3::Zero(), false, kDt);
  EXPECT_LT((out.desired.q - before).norm(), 1e-4);
  EXPECT_TRUE(a.engaged());
}

TEST(Admittance, StaysFiniteThroughTheSingularity) {
  Admittance a;
  ASSERT_TRUE(a.configure(stepSettings()));
  const DesiredState singular = at(Vec2(0.2, -M_PI / 2));
  a.reset(singular);
  for (int n = 0; n < 3 * 3000; ++n) {
    const AdmittanceOutput out = a.update(singular, Vec3(10.0, 10.0, 10.0), true, kDt);
    ASSERT_TRUE(out.desired.q.allFinite());
    ASSERT_TRUE(out.desired.dq.allFinite());
    ASSERT_TRUE(out.desired.ddq.allFinite());
    ASSERT_LE(out.desired.dq.cwiseAbs().maxCoeff(), 0.5 + 1e-12);  // max_joint_speed_rad_s
  }
}

}  // namespace
}  // namespace armd
