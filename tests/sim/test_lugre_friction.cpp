// LuGre friction of the simulated plant (issue 28) against what Canudas de Wit, Olsson,
// Astrom and Lischinsky (IEEE TAC 40(3), 1995) derive, with the paper's Table I values
// (sigma0 = 1e5, sigma1 = sqrt(1e5), sigma2 = 0.4, Fc = 1, Fs = 1.5, vs = 0.001, unit
// mass; rotary units here). Displacement-driven tests step FrictionModel::bristleStep
// directly; force-driven ones run the Plant with a unit inertia and no gravity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/plant.hpp"

namespace armd::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

FrictionModel tableOne() {
  FrictionModel f;
  f.kind = FrictionModel::Kind::kLugre;
  f.bristle_stiffness_nm_rad = 1e5;
  f.bristle_damping_nm_s_rad = std::sqrt(1e5);
  f.viscous_nm_s_rad = 0.4;
  f.coulomb_nm = 1.0;
  f.static_nm = 1.5;
  f.stribeck_velocity_rad_s = 0.001;
  return f;
}

// g(v) written out here, not taken from the model.
double stribeck(double v) { return 1.0 + 0.5 * std::exp(-(v / 0.001) * (v / 0.001)); }

// Drives the bristle with a prescribed displacement x(t); returns F = sigma0 z + sigma1 dz + sigma2 v.
struct DisplacementDrive {
  FrictionModel f = tableOne();
  double z = 0.0;
  double step(double x_from, double x_to, double h) {
    const double v = (x_to - x_from) / h;
    const BristleStep b = f.bristleStep(z, v, h);
    z = b.z_rad;
    return b.torque_nm + f.viscous_nm_s_rad * v;
  }
};

TEST(Lugre, SteadyStateIsTheStribeckCurvePlusViscous) {  // F_ss(v) = g(v) sign(v) + sigma2 v
  for (double v : {1e-4, 5e-4, 1e-3, 3e-3, 1e-2, 0.1, -1e-4, -1e-3, -0.1}) {
    DisplacementDrive d;
    double f_nm = 0.0;
    for (int n = 0; n < 10000; ++n) f_nm = d.step(v * n * 1e-3, v * (n + 1) * 1e-3, 1e-3);  // 10 s
    const double expected = std::copysign(stribeck(v), v) + 0.4 * v;
    EXPECT_NEAR(f_nm, expected, 1e-9) << v;
    EXPECT_NEAR(d.f.velocityTorque(v), expected, 1e-12) << v;  // what the scores take as truth
  }
}

TEST(Lugre, PreslidingIsASpringOfStiffnessSigma0) {
  // From rest, a slow ramp to 1e-3 Fc / sigma0: dF/dx = sigma0 (1 - sigma0 z / g), the
  // damping terms are constant at constant v and drop out of the difference.
  DisplacementDrive d;
  const double x_end = 1e-3 * 1.0 / 1e5;
  const int steps = 1000;
  std::vector<double> f_nm(steps + 1, 0.0);
  for (int n = 0; n < steps; ++n) f_nm[n + 1] = d.step(x_end * n / steps, x_end * (n + 1) / steps, 1e-3);
  const double stiffness = (f_nm[steps] - f_nm[steps / 10]) / (x_end * 0.9);
  EXPECT_NEAR(stiffness, 1e5, 0.002 * 1e5);
  // And back: a small reversal retraces the same spring (no sliding, no loop width).
  for (int n = steps; n > 0; --n) d.step(x_end * n / steps, x_end * (n - 1) / steps, 1e-3);
  EXPECT_NEAR(d.z, 0.0, 1e-3 * x_end);
}

TEST(Lugre, SlowSinusoidGivesAClosedDissipativeLoopOfWidthTwoFc) {
  // x = A sin(w t), A = 1000 Fc / sigma0, w A = 10 vs: gross sliding between reversals.
  const double amplitude = 0.01, w = 1.0, h = 1e-4;
  const int per_period = static_cast<int>(std::lround(2.0 * kPi / w / h));
  const double dt = 2.0 * kPi / w / per_period;
  DisplacementDrive d;
  std::vector<double> force(3 * per_period), pos(3 * per_period + 1);
  for (int n = 0; n <= 3 * per_period; ++n) pos[n] = amplitude * std::sin(w * n * dt);
  for (int n = 0; n < 3 * per_period; ++n) force[n] = d.step(pos[n], pos[n + 1], dt);
  double mismatch = 0.0, area = 0.0;
  for (int n = 0; n < per_period; ++n) {
    mismatch = std::max(mismatch, std::abs(force[2 * per_period + n] - force[per_period + n]));
    area += force[2 * per_period + n] * (pos[2 * per_period + n + 1] - pos[2 * per_period + n]);  // oint F dx
  }
  EXPECT_LT(mismatch, 1e-6);  // the loop closes: periods 2 and 3 coincide
  // Width at x = 0: the rising branch (v = +wA) minus the falling one (v = -wA).
  const double width = force[2 * per_period] - force[2 * per_period + per_period / 2];
  EXPECT_NEAR(width, 2.0 * (stribeck(w * amplitude) + 0.4 * w * amplitude), 0.002);
  EXPECT_NEAR(width, 2.0, 0.01);  // 2 Fc at large amplitude
  EXPECT_GT(area, 0.0);           // dissipative
  EXPECT_NEAR(area, 4.0 * 1.0 * amplitude, 0.05 * 4.0 * amplitude);  // about 4 Fc A
}

PlantSettings unitInertia(const FrictionModel& joint1, int substeps) {
  PlantSettings p;
  p.a_true = Vec9::Zero();
  p.a_true[0] = 1.0;  // H = diag(a1, a3), no coupling, no gravity
  p.a_true[2] = 1.0;
  p.friction[0] = joint1;
  p.friction[1].kind = FrictionModel::Kind::kNone;
  p.substeps = substeps;
  return p;
}

// Breakaway under an applied torque ramp u = r t from rest: the applied torque when the
// joint leaves the presliding range, |q| > 2 Fs / sigma0 (the bristle alone holds at most
// Fs / sigma0), as in the paper's force-rate experiment.
double breakawayTorque(double rate_nm_s) {
  Plant plant;
  plant.configure(unitInertia(tableOne(), 8));
  const double dt = 1.0 / 3000;
  for (int n = 0; n * dt * rate_nm_s < 5.0; ++n) {
    const double u_nm = rate_nm_s * n * dt;
    plant.step(Vec2(u_nm, 0.0), Vec3::Zero(), dt);
    if (std::abs(plant.q()[0]) > 2.0 * 1.5 / 1e5) return u_nm;
  }
  return std::nan("");
}

TEST(Lugre, BreakawayTorqueRisesWithTheForceRate) {
  // Measured: 1.297 / 1.300 / 1.303 / 1.340 / 1.767 N m at 0.01 / 1 / 10 / 30 / 100 N m/s.
  // Slow ramps creep through the Stribeck dip (g(v) = u has a solution at v < vs), so
  // the slow limit lies between Fc and Fs; fast ones outrun the bristle.
  const double slow = breakawayTorque(1.0), mid = breakawayTorque(30.0), fast = breakawayTorque(100.0);
  EXPECT_GT(slow, 1.0);  // above Fc
  EXPECT_LT(slow, 1.5);  // below Fs
  EXPECT_GT(mid, slow + 0.02);
  EXPECT_GT(fast, mid + 0.2);
}

// A rig-sized joint with a stiff bristle, driven through stick-slip and reversals.
FrictionModel stiffRigJoint() {
  FrictionModel f;
  f.kind = FrictionModel::Kind::kLugre;
  f.bristle_stiffness_nm_rad = 1e6;
  f.bristle_damping_nm_s_rad = 10.0;  // under the dissipation bound sigma2 Fc / (Fs - Fc) = 12.1
  f.viscous_nm_s_rad = 3.3;
  f.coulomb_nm = 5.5;
  f.static_nm = 7.0;
  f.stribeck_velocity_rad_s = 0.02;
  return f;
}

std::vector<double> runStickSlip(double dt, int substeps, double duration_s) {
  Plant plant;
  plant.configure(unitInertia(stiffRigJoint(), substeps));
  std::vector<double> q;
  for (int n = 0; n * dt < duration_s; ++n) {
    const double tau = 9.0 * std::sin(2.0 * kPi * 0.5 * n * dt);  // beyond Fs, reverses every 1 s
    plant.step(Vec2(tau, 0.0), Vec3::Zero(), dt);
    if (!std::isfinite(plant.q()[0]) || std::abs(plant.bristleZ()[0]) > 7.0 / 1e6 * (1 + 1e-9)) return {};
    q.push_back(plant.q()[0]);
  }
  return q;
}

TEST(Lugre, StableAtThePlantSubstepAndATenTimesLargerOne) {
  // 3 kHz x 8 (the rig-like plant) and 300 Hz x 8 against 3 kHz x 80 as the reference.
  const std::vector<double> fine = runStickSlip(1.0 / 3000, 80, 4.0);
  const std::vector<double> plant_step = runStickSlip(1.0 / 3000, 8, 4.0);
  const std::vector<double> coarse = runStickSlip(1.0 / 300, 8, 4.0);
  ASSERT_EQ(fine.size(), 12000u);
  ASSERT_EQ(plant_step.size(), 12000u);  // finite, |z| <= Fs / sigma0 throughout
  ASSERT_EQ(coarse.size(), 1200u);
  double err_plant = 0.0, err_coarse = 0.0, travel = 0.0;
  for (std::size_t n = 0; n < fine.size(); ++n) {
    err_plant = std::max(err_plant, std::abs(plant_step[n] - fine[n]));
    travel = std::max(travel, std::abs(fine[n]));
  }
  for (std::size_t n = 0; n < coarse.size(); ++n) err_coarse = std::max(err_coarse, std::abs(coarse[n] - fine[10 * n + 9]));
  EXPECT_GT(travel, 0.05);  // it really slides
  EXPECT_LT(err_plant, 1e-3 * travel);
  EXPECT_LT(err_coarse, 2e-2 * travel);
}

TEST(Lugre, HeldTorqueBelowBreakawaySettlesOnTheBristleSpring) {
  for (double dt : {1.0 / 3000, 1.0 / 300}) {  // the plant's substep and ten times it
    Plant plant;
    plant.configure(unitInertia(stiffRigJoint(), 8));
    double late_speed = 0.0;
    for (int n = 0; n * dt < 3.0; ++n) {
      plant.step(Vec2(3.0, 0.0), Vec3::Zero(), dt);  // 3 N m < Fc: sticks
      if (n * dt > 2.5) late_speed = std::max(late_speed, std::abs(plant.dq()[0]));
    }
    EXPECT_LT(late_speed, 1e-6) << dt;  // the presliding oscillation has died out
    // At rest sigma0 z carries the torque; q itself keeps the slip of the first swings.
    EXPECT_NEAR(plant.bristleZ()[0], 3.0 / 1e6, 1e-6 * 3.0 / 1e6) << dt;
  }
}

TEST(Lugre, OtherModelsHaveNoBristleState) {
  FrictionModel stribeck;
  stribeck.kind = FrictionModel::Kind::kStribeck;
  Plant plant;
  plant.configure(unitInertia(stribeck, 8));
  for (int n = 0; n < 300; ++n) plant.step(Vec2(1.0, 0.0), Vec3::Zero(), 1.0 / 3000);
  EXPECT_EQ(plant.bristleZ().norm(), 0.0);
  EXPECT_EQ(plant.bristleTorque().norm(), 0.0);
}

}  // namespace
}  // namespace armd::sim
