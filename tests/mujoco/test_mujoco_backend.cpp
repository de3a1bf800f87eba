// The MuJoCo backend behind the HAL (issue 12): the shared sensor path on MuJoCo's joint
// angles, pushes through xfrc_applied, the wall as a MuJoCo contact of the configured
// stiffness, the JR3 from the MJCF sensors, faults, and configuration errors.
#include <gtest/gtest.h>

#include <cmath>

#include "armd/core/arm_model.hpp"
#include "armd/core/counter_unwrap.hpp"
#include "armd/core/fts_processing.hpp"
#include "armd/runtime/config.hpp"
#include "mujoco/mujoco_backend.hpp"
#include "mujoco/mujoco_config.hpp"
#include "sim/sim_backend.hpp"

namespace armd::mujoco {
namespace {

std::string source(const std::string& rel) { return std::string(ARMD_SOURCE_DIR) + "/" + rel; }

MujocoSettings baseSettings() {
  MujocoSettings s;
  s.model_path = source("config/mujoco/pitch_roll.xml");
  s.initial_q_rad = Vec2(-0.4, -2.6);
  s.sensors.initial_count[0] = 0xFFFF00;  // rolls over early
  return s;
}

// Volts for a joint torque through the drive constants the sensor path uses.
Vec2 volts(const sim::SensorPathSettings& s, const Vec2& torque_nm) {
  Vec2 v;
  for (int i = 0; i < kJoints; ++i) v[i] = torque_nm[i] / (s.true_km_nm_per_a[i] * s.drive[i].gear * s.drive[i].command_a_per_v);
  return v;
}

// Holds the arm at q0 with a joint PD plus gravity compensation on the model's truth
// (ground-truth state: this is a test rig, not the controller). Returns after `cycles`.
void holdArm(MujocoBackend& hal, const Vec2& q0, const Vec9& a, int cycles, double kp = 400.0, double kd = 30.0) {
  for (int n = 0; n < cycles; ++n) {
    const Vec2 torque = gravityTorque(a, hal.q()) - kp * (hal.q() - q0) - kd * hal.dq();
    ASSERT_TRUE(hal.write(volts(MujocoSettings().sensors, torque)).ok);
  }
}

TEST(MujocoBackend, EncodersAreTheSharedSensorPathOnMujocosJointAngles) {
  const MujocoSettings s = baseSettings();
  MujocoBackend hal(s);
  CounterUnwrapper unwrap[2];
  RawInputs in;
  ASSERT_TRUE(hal.read(in).ok);
  EXPECT_EQ(in.counter[0], 0xFFFF00u);
  unwrap[0].reset(in.counter[0]);
  unwrap[1].reset(in.counter[1]);
  for (int n = 0; n < 3000; ++n) {
    ASSERT_TRUE(hal.write(Vec2::Zero()).ok);  // the arm falls under gravity
    ASSERT_TRUE(hal.read(in).ok);
    for (int i = 0; i < 2; ++i) {
      const double res = s.sensors.drive[i].radPerCount();
      const double q = s.initial_q_rad[i] + unwrap[i].update(in.counter[i]) * res;
      const double err = hal.q()[i] - q;
      ASSERT_GE(err, -1e-12);  // floor quantisation: true angle within one count above
      ASSERT_LT(err, res + 1e-12);
    }
  }
  EXPECT_GT(std::abs(hal.q()[0] - s.initial_q_rad[0]), 0.01);
  EXPECT_NEAR(hal.timeS(), 1.0, 1e-9);
}

TEST(MujocoBackend, TorqueReachesTheJointsThroughDacAndDrive) {
  MujocoSettings s = baseSettings();
  MujocoBackend hal(s);
  ASSERT_TRUE(hal.write(Vec2(1.0, -2.0)).ok);
  const double dac_v = sim::quantize(1.0, s.sensors.dac);
  EXPECT_NEAR(hal.appliedTorque()[0], dac_v * 0.5 * 0.0855 * 161.0, 1e-12);
  EXPECT_NEAR(hal.data()->qfrc_applied[hal.layout().pitch_dof], hal.appliedTorque()[0], 1e-12);
}

// A push held at the tool point of an arm held still: the hand's force reaches MuJoCo as
// xfrc_applied at the tool point (the joints feel J^T f) and the JR3 chain gives it back.
TEST(MujocoBackend, PushAtTheToolPointAndTheJr3SeeTheSameForce) {
  MujocoSettings s = baseSettings();
  s.sensors.fts_enabled = true;
  sim::Push p;
  p.start_s = 0.0;
  p.direction = Vec3(0.3, -0.5, 0.8).normalized();
  p.peak_n = 25.0;
  p.rise_s = 0.2;
  p.hold_s = 10.0;
  s.pushes = {p};
  s.friction_off = true;  // at rest, dry friction could hold any torque below 0.25 N m
  MujocoBackend hal(s);
  const Vec9 a = hal.layout().parameters.a;
  holdArm(hal, s.initial_q_rad, a, 6000);  // 2 s: the push is at its peak, the arm at rest
  Vec3 f_true;
  ASSERT_TRUE(hal.trueExternalForce(f_true));
  EXPECT_NEAR((f_true - 25.0 * p.direction).norm(), 0.0, 1e-9);
  EXPECT_LT(hal.dq().norm(), 1e-3);
  // The joints feel J^T f: at rest, the held torque balances gravity and the push.
  const Mat32 j = translationalJacobian(hal.layout().links, hal.q());
  const Vec2 residual = hal.appliedTorque() + j.transpose() * f_true - gravityTorque(a, hal.q());
  EXPECT_LT(residual.norm(), 0.05);  // DAC steps of 0.034 N m
  RawInputs in;
  ASSERT_TRUE(hal.read(in).ok);
  ASSERT_TRUE(in.fts_valid);
  FtsSettings chain = s.sensors.fts_truth;
  chain.threshold_n = 0.0;
  const FtsForces f = processFts(chain, in.fts_raw, hal.q(), j);
  EXPECT_LT((f.world_n - f_true).norm(), 0.05) << f.world_n.transpose() << " vs " << f_true.transpose();
}

// The wall: a MuJoCo contact whose force, at rest, is the configured stiffness times the
// tool point's penetration, seen by the JR3 and as the true external force.
TEST(MujocoBackend, WallContactHasTheConfiguredStiffness) {
  for (const double stiffness : {5e4, 2e4}) {
    MujocoSettings s = baseSettings();
    s.sensors.fts_enabled = true;
    MujocoBackend probe(s);
    const Vec3 p0(probe.data()->site_xpos[3 * probe.layout().tool_site], probe.data()->site_xpos[3 * probe.layout().tool_site + 1],
                  probe.data()->site_xpos[3 * probe.layout().tool_site + 2]);
    s.wall.enabled = true;
    s.wall.normal = Vec3(1.0, 0.0, 0.5).normalized();
    s.wall.point_m = p0 + 0.02 * s.wall.normal;  // the PD's target is 20 mm behind the wall
    s.wall.stiffness_n_m = stiffness;
    s.wall.damping_ns_m = 100.0;
    s.friction_off = true;  // at rest with dry friction the PD's balance is anywhere in its band
    MujocoBackend hal(s);
    const Vec9 a = hal.layout().parameters.a;
    holdArm(hal, s.initial_q_rad, a, 9000, 4000.0, 60.0);
    ASSERT_LT(hal.dq().norm(), 1e-4) << hal.dq().transpose() << " penetration " << hal.wallPenetration();
    const double penetration = hal.wallPenetration();
    ASSERT_GT(penetration, 1e-4);
    const Vec3 wall = hal.wallForce();
    EXPECT_NEAR(wall.normalized().dot(s.wall.normal), 1.0, 1e-9);  // pushes out, along the normal
    const double k_measured = wall.norm() / penetration;
    std::printf("wall %.0f N/m: penetration %.3f mm, force %.2f N, stiffness %.0f N/m\n", stiffness,
                1e3 * penetration, wall.norm(), k_measured);
    EXPECT_NEAR(k_measured / stiffness, 1.0, 0.01);
    Vec3 f_true;
    hal.trueExternalForce(f_true);
    EXPECT_LT((f_true - wall).norm(), 1e-12);
    RawInputs in;
    ASSERT_TRUE(hal.read(in).ok);
    FtsSettings chain = s.sensors.fts_truth;
    chain.threshold_n = 0.0;
    const FtsForces f = processFts(chain, in.fts_raw, hal.q(), translationalJacobian(hal.layout().links, hal.q()));
    EXPECT_LT((f.world_n - wall).norm(), 0.01 * wall.norm());
  }
}

TEST(MujocoBackend, WallIsOnlyThereFromItsStartTime) {
  MujocoSettings s = baseSettings();
  MujocoBackend probe(s);
  const Vec3 p0(probe.data()->site_xpos[3 * probe.layout().tool_site], probe.data()->site_xpos[3 * probe.layout().tool_site + 1],
                probe.data()->site_xpos[3 * probe.layout().tool_site + 2]);
  s.wall.enabled = true;
  s.wall.normal = Vec3(0.0, 0.0, 1.0);
  s.wall.point_m = p0 + Vec3(0.0, 0.0, 0.005);
  s.wall.active_from_s = 0.5;
  MujocoBackend hal(s);
  const Vec9 a = hal.layout().parameters.a;
  holdArm(hal, s.initial_q_rad, a, 1400);
  EXPECT_EQ(hal.wallForce().norm(), 0.0);
  holdArm(hal, s.initial_q_rad, a, 300);
  EXPECT_GT(hal.wallForce().norm(), 1.0);
}

// The two plants side by side, friction off, the plant given the model's a_true:
// the same volts and the same push must move them the same way. This holds the sim
// backend's plant (its H, C, g, J^T f, RK4) against MuJoCo's, not just armd's model.
TEST(MujocoBackend, SimPlantWithTheModelsTruthMovesLikeMujoco) {
  MujocoSettings m = baseSettings();
  m.friction_off = true;
  sim::Push p;
  p.start_s = 0.2;
  p.direction = Vec3(0.5, -0.3, 0.8).normalized();
  p.peak_n = 15.0;
  p.rise_s = 0.2;
  p.hold_s = 0.5;
  m.pushes = {p};
  MujocoBackend mj(m);
  sim::SimSettings s;
  static_cast<sim::SensorPathSettings&>(s) = m.sensors;
  s.plant.a_true = mj.layout().parameters.a;
  s.plant.links = mj.layout().links;
  s.plant.initial_q_rad = m.initial_q_rad;
  for (auto& f : s.plant.friction) f.kind = sim::FrictionModel::Kind::kNone;
  s.pushes = m.pushes;
  sim::SimBackend sb(s);
  double worst = 0.0;
  for (int n = 0; n < 4500; ++n) {  // 1.5 s: the arm swings ~1 rad under gravity and the drive
    const double t = n / 3000.0;
    const Vec2 v(2.0 * std::sin(2 * M_PI * 0.7 * t), 1.5 * std::cos(2 * M_PI * 1.1 * t));
    ASSERT_TRUE(mj.write(v).ok);
    ASSERT_TRUE(sb.write(v).ok);
    worst = std::max(worst, (mj.q() - sb.plant().q()).cwiseAbs().maxCoeff());
  }
  std::printf("sim (A-16) plant vs MuJoCo over 1.5 s: worst |q difference| %.3g rad, moved %.3f rad\n", worst,
              (mj.q() - m.initial_q_rad).norm());
  EXPECT_GT((mj.q() - m.initial_q_rad).norm(), 0.3);
  EXPECT_LT(worst, 1e-6);
}

TEST(MujocoBackend, InjectedFaultsAreTheSimulatedBackendsFaults) {
  MujocoSettings s = baseSettings();
  s.sensors.fault_count = 2;
  s.sensors.faults[0].kind = sim::SimFault::Kind::kWriteError;
  s.sensors.faults[0].time_s = 0.0105;
  s.sensors.faults[1].kind = sim::SimFault::Kind::kNanCurrent;
  s.sensors.faults[1].time_s = 0.0;
  s.sensors.faults[1].joint = 1;
  MujocoBackend hal(s);
  RawInputs in;
  ASSERT_TRUE(hal.read(in).ok);
  EXPECT_TRUE(std::isnan(in.monitor_volts[1]));
  EXPECT_FALSE(std::isnan(in.monitor_volts[0]));
  int writes = 0;
  while (hal.write(Vec2::Zero()).ok) ++writes;
  EXPECT_EQ(writes, 32);  // the writes at t = 0 .. 31/3000 s < 10.5 ms
}

TEST(MujocoBackend, DivergedSimulationIsAFailedWriteNotASilentReset) {
  MujocoSettings s = baseSettings();
  s.sensors.dac.range_v = 1e13;  // lets an absurd command through: qacc beyond MuJoCo's 1e10
  s.sensors.dac.bits = 24;
  MujocoBackend hal(s);
  ASSERT_TRUE(hal.write(Vec2::Zero()).ok);
  const HalResult r = hal.write(Vec2(1e300, 0.0));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.what).find("diverged"), std::string::npos);
}

TEST(MujocoBackend, StalledReadMovesTheArmOnUnderTheHeldCommand) {
  MujocoSettings s = baseSettings();
  s.sensors.fault_count = 1;
  s.sensors.faults[0].kind = sim::SimFault::Kind::kStall;
  s.sensors.faults[0].time_s = 0.005;
  s.sensors.faults[0].duration_s = 0.01;
  MujocoBackend hal(s);
  RawInputs in;
  for (int n = 0; n < 20; ++n) {
    ASSERT_TRUE(hal.read(in).ok);
    ASSERT_TRUE(hal.write(Vec2(1.0, 0.0)).ok);
  }
  EXPECT_NEAR(hal.timeS(), (20 + 30) / 3000.0, 1e-12);  // 30 periods more, once
  EXPECT_NEAR(in.sample_time_s[0], (19 + 30) / 3000.0, 1e-12);
}

LoadedConfig load(const std::vector<std::string>& overrides, const std::string& file = "config/mujoco_train.yaml") {
  LoadedConfig loaded;
  loadConfig(source(file), overrides, &loaded);
  return loaded;
}

std::string configError(const std::vector<std::string>& overrides) {
  try {
    LoadedConfig loaded = load(overrides);
    readMujocoSettings(mujocoSection(loaded), simSection(loaded), loaded.config);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(MujocoConfig, ShippedConfigReadsAndBadOnesAreRefusedNamingTheKey) {
  const std::string model = "mujoco.model=" + source("config/mujoco/pitch_roll.xml");
  LoadedConfig loaded = load({model});
  const MujocoPlant plant = readMujocoSettings(mujocoSection(loaded), simSection(loaded), loaded.config);
  EXPECT_NEAR(plant.layout.parameters.a[0], 1.0244454, 1e-8);
  EXPECT_EQ(plant.settings.sensors.initial_count[0], 16770000u);

  EXPECT_NE(configError({"mujoco.model=/nonexistent.xml"}).find("mujoco.model"), std::string::npos);
  EXPECT_NE(configError({"mujoco.model=/nonexistent.xml"}).find("/nonexistent.xml"), std::string::npos);
  EXPECT_NE(configError({model, "sim.a_true=[1,0,1,0,0,0,0,-3,0.2]"}).find("sim.a_true"), std::string::npos);
  EXPECT_NE(configError({model, "sim.fts.end_effector_weight_n=5"}).find("sim.fts.end_effector_weight_n"),
            std::string::npos);
  EXPECT_NEAR(plant.jr3_load_kg, 0.433, 1e-8);  // top plate + bar: 4.2434 N at g = 9.8
  EXPECT_NE(configError({model, "arm.link_lengths_m=[0.2,0.259]"}).find("L1 = 0.194"), std::string::npos);
  EXPECT_NE(configError({model, "mujoco.friction=maybe"}).find("mujoco.friction"), std::string::npos);
  EXPECT_NE(configError({model, "mujoco.colour=red"}).find("mujoco.colour"), std::string::npos);
}

}  // namespace
}  // namespace armd::mujoco
