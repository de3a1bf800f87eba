// armd's model of the arm against MuJoCo's, on config/mujoco/pitch_roll.xml with friction
// off: inverse dynamics, inertia, gravity, tool-point kinematics, Jacobian and the JR3
// frame at random states (issue 12); and with friction on, that the joints' frictionloss
// opposes the velocity (issue 28). Nothing here is armd's own plant.
#include <gtest/gtest.h>

#include <initializer_list>
#include <tuple>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "armd/core/arm_model.hpp"
#include "armd/core/fts_processing.hpp"
#include "armd/core/kinematics.hpp"
#include "armd/runtime/yaml_reader.hpp"
#include "mujoco/mujoco_arm.hpp"
#include "mujoco/mujoco_backend.hpp"
#include "../support/test_util.hpp"

namespace armd::mujoco {
namespace {

constexpr int kStates = 2000;
constexpr double kRelTol = 1e-9;

std::string modelPath() { return std::string(ARMD_SOURCE_DIR) + "/config/mujoco/pitch_roll.xml"; }

struct Rig {
  ModelPtr model = loadModel(modelPath());
  ArmLayout arm = describeArm(model.get(), modelPath());
  DataPtr data{mj_makeData(model.get())};
  Rig() {
    for (int i = 0; i < model->nv; ++i) model->dof_damping[i] = model->dof_frictionloss[i] = 0.0;  // friction off
  }
  void set(const Vec2& q, const Vec2& dq, const Vec2& ddq) {
    mjData* d = data.get();
    d->qpos[arm.pitch_dof] = q[0];
    d->qpos[arm.roll_dof] = q[1];
    d->qvel[arm.pitch_dof] = dq[0];
    d->qvel[arm.roll_dof] = dq[1];
    d->qacc[arm.pitch_dof] = ddq[0];
    d->qacc[arm.roll_dof] = ddq[1];
  }
  Vec2 dofs(const mjtNum* v) const { return Vec2(v[arm.pitch_dof], v[arm.roll_dof]); }
};

struct RandomStates {
  std::mt19937_64 rng{12};
  std::uniform_real_distribution<double> angle{-M_PI, M_PI}, speed{-3.0, 3.0}, accel{-30.0, 30.0};
  Vec2 q() { return Vec2(angle(rng), angle(rng)); }
  Vec2 dq() { return Vec2(speed(rng), speed(rng)); }
  Vec2 ddq() { return Vec2(accel(rng), accel(rng)); }
};

// |x - y| relative to `scale` (the size of the terms that make up the quantity).
double rel(double diff, double scale) { return std::abs(diff) / std::max(scale, 1e-300); }

TEST(MujocoModel, ShippedModelMapsToTheThesisParameters) {
  Rig rig;
  const Vec9& a = rig.arm.parameters.a;
  EXPECT_NEAR(rig.arm.links.l1_m, 0.194, 1e-12);
  EXPECT_NEAR(rig.arm.links.l2_m, 0.259, 1e-12);
  // (A-14) + (A-15) with the gears of Table A.2 (161, 160): docs/mujoco.md.
  const double expected[kParams] = {0.055 + 0.9694454, 0.004, 0.005 + 0.95744, 0.003, -0.008,
                                    0.003, 0.004, -3.1040912, 0.21911232};
  // To 1e-8: link 1 and the hand body weigh 1e-9 kg each (MuJoCo's minimum for a body).
  for (int k = 0; k < kParams; ++k) EXPECT_NEAR(a[k], expected[k], 1e-8) << "a" << k + 1;
  EXPECT_LT(rig.arm.parameters.outside_family, 1e-12);
  EXPECT_DOUBLE_EQ(rig.arm.damping_nm_s_rad[0], 0.25);
  EXPECT_DOUBLE_EQ(rig.arm.frictionloss_nm[1], 0.25);
}

TEST(MujocoModel, InverseDynamicsMatchesTheRegressorAtRandomStates) {
  Rig rig;
  RandomStates rnd;
  const Vec9& a = rig.arm.parameters.a;
  double worst_inverse = 0.0, worst_rne = 0.0;
  mjtNum rne[2];
  for (int n = 0; n < kStates; ++n) {
    const Vec2 q = rnd.q(), dq = rnd.dq(), ddq = rnd.ddq();
    rig.set(q, dq, ddq);
    mj_inverse(rig.model.get(), rig.data.get());  // M(q) ddq + c(q, dq), armature included
    const Vec2 tau_mujoco = rig.dofs(rig.data->qfrc_inverse);
    mj_rne(rig.model.get(), rig.data.get(), 1, rne);  // the same by Newton-Euler, without armature
    const Mat29 y = regressorEstimation(q, dq, ddq);
    const Vec2 tau_armd = y * a;  // (A-16)/(A-17)
    for (int i = 0; i < kJoints; ++i) {
      const double scale = (y.row(i).transpose().cwiseProduct(a)).cwiseAbs().sum();  // sum of |terms|
      worst_inverse = std::max(worst_inverse, rel(tau_mujoco[i] - tau_armd[i], scale));
      const double armature = rig.arm.bodies.armature_kg_m2[i] * ddq[i];
      worst_rne = std::max(worst_rne, rel(rne[i == 0 ? rig.arm.pitch_dof : rig.arm.roll_dof] + armature - tau_armd[i], scale));
    }
  }
  RecordProperty("worst_relative_error_mj_inverse", std::to_string(worst_inverse));
  RecordProperty("worst_relative_error_mj_rne", std::to_string(worst_rne));
  std::printf("inverse dynamics at %d states: worst relative error mj_inverse %.3g, mj_rne %.3g\n", kStates,
              worst_inverse, worst_rne);
  EXPECT_LE(worst_inverse, kRelTol);
  EXPECT_LE(worst_rne, kRelTol);
}

TEST(MujocoModel, InertiaGravityAndCoriolisMatchTermByTerm) {
  Rig rig;
  RandomStates rnd;
  const Vec9& a = rig.arm.parameters.a;
  const mjModel* m = rig.model.get();
  mjData* d = rig.data.get();
  double worst_h = 0.0, worst_g = 0.0, worst_c = 0.0;
  mjtNum full[4];
  for (int n = 0; n < kStates; ++n) {
    const Vec2 q = rnd.q(), dq = rnd.dq();
    rig.set(q, Vec2::Zero(), Vec2::Zero());
    mj_forward(m, d);
    const Vec2 g_mujoco = rig.dofs(d->qfrc_bias);  // at rest: gravity only
    const Vec2 g_armd = gravityTorque(a, q);
    const double g_scale = std::abs(a[7]) + std::abs(a[8]);
    for (int i = 0; i < kJoints; ++i) worst_g = std::max(worst_g, rel(g_mujoco[i] - g_armd[i], g_scale));
    mj_fullM(m, full, d->qM);
    const Mat22 h = inertiaMatrix(a, q);
    for (int i = 0; i < kJoints; ++i)
      for (int j = 0; j < kJoints; ++j) {
        const int r = i == 0 ? rig.arm.pitch_dof : rig.arm.roll_dof, c = j == 0 ? rig.arm.pitch_dof : rig.arm.roll_dof;
        worst_h = std::max(worst_h, rel(full[2 * r + c] - h(i, j), a[0] + std::abs(a[1]) + std::abs(a[3])));
      }
    rig.set(q, dq, Vec2::Zero());
    mj_forward(m, d);
    const Vec2 c_mujoco = rig.dofs(d->qfrc_bias) - g_mujoco;  // C(q, dq) dq
    const Vec2 c_armd = coriolisTorque(a, q, dq);
    const Vec2 c_christoffel = coriolisMatrixChristoffel(a, q, dq) * dq;
    const double c_scale = (std::abs(a[4]) + std::abs(a[5]) + std::abs(a[6])) * dq.squaredNorm();
    for (int i = 0; i < kJoints; ++i) {
      worst_c = std::max({worst_c, rel(c_mujoco[i] - c_armd[i], c_scale), rel(c_mujoco[i] - c_christoffel[i], c_scale)});
    }
  }
  std::printf("inertia %.3g, gravity %.3g, Coriolis %.3g worst relative error at %d states\n", worst_h, worst_g,
              worst_c, kStates);
  EXPECT_LE(worst_h, kRelTol);
  EXPECT_LE(worst_g, kRelTol);
  EXPECT_LE(worst_c, kRelTol);
}

// Issue 28 ("Elsewhere"): MuJoCo's frictionloss is a soft constraint on the acceleration;
// its force opposes qacc_unconstrained + b qvel, b = 2 / (dmax timeconst), not qvel alone.
// The rig's test gains make a ~250 Hz command ripple of ~25 N m RMS (on either plant); at
// MuJoCo's default solref (0.02 s, b = 105/s) a 10-30 N m swing then turned the friction
// along the motion up to 0.1-0.3 rad/s, and along (4-9) the joints felt 0.03-0.08 of the
// 0.25 N m on average: a 0.2 N m residual (0.8 N on y) that no model of friction can
// follow. A Coulomb friction opposes the velocity; the ripple's own velocity swing
// (~0.02 rad/s) reverses it only below that. Held here at the control rate's step
// (armd sets timestep = 1 / (rate_hz substeps)): for |qvel| >= 0.01 rad/s and an extra
// torque of up to 30 N m either way the friction is -frictionloss sign(qvel), and at the
// default solref it is not (so this test can tell the two).
TEST(MujocoModel, FrictionlossOpposesTheVelocityUnderTheTestGainsRipple) {
  ModelPtr model = loadModel(modelPath());
  const ArmLayout arm = describeArm(model.get(), modelPath());
  mjModel* m = model.get();
  m->opt.integrator = mjINT_RK4;
  m->opt.timestep = 1.0 / 3000.0;  // the rig configs' run.rate_hz, sim.substeps 1
  m->opt.disableflags |= mjDSBL_CONTACT;
  DataPtr data{mj_makeData(m)};
  mjData* d = data.get();
  const int dofs[kJoints] = {arm.pitch_dof, arm.roll_dof};
  // Friction of joint `j` at velocity v with `extra` N m on top of what cancels the bias.
  auto friction = [&](int j, double v, double extra) {
    mj_resetData(m, d);
    d->qpos[arm.pitch_dof] = -0.6;  // the (4-9) test's origin
    d->qpos[arm.roll_dof] = -M_PI + 0.3;
    d->qvel[dofs[j]] = v;
    mj_forward(m, d);
    for (int k = 0; k < m->nv; ++k) d->qfrc_applied[k] = d->qfrc_bias[k];
    d->qfrc_applied[dofs[j]] += extra;
    mj_forward(m, d);
    return d->qfrc_constraint[dofs[j]];
  };
  int wrong_way = 0, cases = 0;
  for (int j = 0; j < kJoints; ++j) {
    const double fl = arm.frictionloss_nm[j];
    ASSERT_GT(fl, 0.0);
    for (double v : {0.01, 0.02, 0.05, 0.1, 0.2, 0.3}) {
      for (double sign : {1.0, -1.0}) {
        for (double extra : {-30.0, -10.0, -3.0, 0.0, 3.0, 10.0, 30.0}) {
          const double f = friction(j, sign * v, extra);
          EXPECT_NEAR(f, -sign * fl, 1e-9 * fl) << "joint " << j + 1 << " v " << sign * v << " extra " << extra;
          ++cases;
        }
      }
    }
    // MuJoCo's default solref and solimp (what the file had before): many the wrong way.
    const mjtNum solref[mjNREF] = {0.02, 1.0}, solimp[mjNIMP] = {0.9, 0.95, 0.001, 0.5, 2.0};
    for (int k = 0; k < mjNREF; ++k) m->dof_solref[mjNREF * dofs[j] + k] = solref[k];
    for (int k = 0; k < mjNIMP; ++k) m->dof_solimp[mjNIMP * dofs[j] + k] = solimp[k];
    for (double v : {0.01, 0.02, 0.05, 0.1, 0.2, 0.3}) {
      for (double extra : {-30.0, -10.0}) wrong_way += friction(j, v, extra) > 0.0 ? 1 : 0;
    }
  }
  EXPECT_EQ(cases, 2 * 6 * 2 * 7);
  // At 0.02 s, per joint: along the motion at 0.01-0.05 rad/s under -10 N m, 0.01-0.2 rad/s
  // under -30 N m (8 of the 12).
  EXPECT_EQ(wrong_way, 16);
}

TEST(MujocoModel, ToolPointKinematicsJacobianAndSensorFrameMatch) {
  Rig rig;
  RandomStates rnd;
  const mjModel* m = rig.model.get();
  mjData* d = rig.data.get();
  double worst_p = 0.0, worst_j = 0.0, worst_r = 0.0;
  mjtNum jacp[3 * 2], jacr[3 * 2];
  const double scale = rig.arm.links.l1_m + rig.arm.links.l2_m;
  for (int n = 0; n < kStates; ++n) {
    const Vec2 q = rnd.q();
    rig.set(q, Vec2::Zero(), Vec2::Zero());
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const Vec3 p = forwardKinematics(rig.arm.links, q);  // (3-1)
    for (int k = 0; k < 3; ++k) worst_p = std::max(worst_p, rel(d->site_xpos[3 * rig.arm.tool_site + k] - p[k], scale));
    mj_jacSite(m, d, jacp, jacr, rig.arm.tool_site);
    const Mat32 j = translationalJacobian(rig.arm.links, q);  // (3-2), corrected
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < kJoints; ++i) {
        const int dof = i == 0 ? rig.arm.pitch_dof : rig.arm.roll_dof;
        worst_j = std::max(worst_j, rel(jacp[2 * k + dof] - j(k, i), scale));
      }
    const Mat33 r = sensorToWorld(q);  // (3-7)
    for (int k = 0; k < 9; ++k) worst_r = std::max(worst_r, std::abs(d->site_xmat[9 * rig.arm.jr3_site + k] - r(k / 3, k % 3)));
  }
  std::printf("tool point %.3g, Jacobian %.3g, JR3 frame %.3g worst relative error at %d states\n", worst_p, worst_j,
              worst_r, kStates);
  EXPECT_LE(worst_p, kRelTol);
  EXPECT_LE(worst_j, kRelTol);
  EXPECT_LE(worst_r, kRelTol);
}

// The static JR3: arm held still by joint torques against gravity and a push at the tool
// point. MuJoCo's sensor, through the JR3 chain, must read what armd's simulated JR3 reads
// (simulatedFtsReading: offsets, handedness, weight of the tool) and processFts must give
// the push back.
TEST(MujocoModel, StaticJr3ReadingMatchesArmdsSensorChain) {
  Rig rig;
  RandomStates rnd;
  const mjModel* m = rig.model.get();
  mjData* d = rig.data.get();
  FtsSettings jr3;  // the defaults: flip y, offsets, tool weight 4.2434 N
  jr3.threshold_n = 0.0;
  std::uniform_real_distribution<double> force(-40.0, 40.0);
  mjtNum jacp[6];
  double worst = 0.0;
  for (int n = 0; n < 200; ++n) {
    const Vec2 q(rnd.q()[0] * 0.4, rnd.q()[1]);
    const Vec3 push(force(rnd.rng), force(rnd.rng), force(rnd.rng));
    rig.set(q, Vec2::Zero(), Vec2::Zero());
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const int b = rig.arm.tool_body;
    const Vec3 arm(d->site_xpos[3 * rig.arm.tool_site] - d->xipos[3 * b], d->site_xpos[3 * rig.arm.tool_site + 1] - d->xipos[3 * b + 1],
                   d->site_xpos[3 * rig.arm.tool_site + 2] - d->xipos[3 * b + 2]);
    const Vec3 moment = arm.cross(push);
    for (int k = 0; k < 3; ++k) {
      d->xfrc_applied[6 * b + k] = push[k];
      d->xfrc_applied[6 * b + 3 + k] = moment[k];
    }
    mj_jacSite(m, d, jacp, nullptr, rig.arm.tool_site);
    mj_forward(m, d);  // bias at rest = gravity
    for (int i = 0; i < kJoints; ++i) {
      double jt_f = 0.0;
      for (int k = 0; k < 3; ++k) jt_f += jacp[2 * k + i] * push[k];
      d->qfrc_applied[i] = d->qfrc_bias[i] - jt_f;  // hold the arm still
    }
    mj_forward(m, d);
    ASSERT_LT(std::abs(d->qacc[0]) + std::abs(d->qacc[1]), 1e-9);
    const Vec3 on_sensor(-d->sensordata[rig.arm.jr3_force_adr], -d->sensordata[rig.arm.jr3_force_adr + 1],
                         -d->sensordata[rig.arm.jr3_force_adr + 2]);
    const Wrench mujoco_reading = jr3Reading(jr3, on_sensor, Vec3::Zero());
    const Wrench armd_reading = simulatedFtsReading(jr3, push, q);
    worst = std::max(worst, (mujoco_reading.force_n - armd_reading.force_n).norm());
    const FtsForces back = processFts(jr3, mujoco_reading, q, translationalJacobian(rig.arm.links, q));
    ASSERT_LT((back.world_n - push).norm(), 1e-6) << "at q = " << q.transpose();
  }
  std::printf("static JR3: MuJoCo vs armd's simulated reading, worst %.3g N\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// Issue 18: models that cannot exist are refused when the configuration is read (before:
// a mass of -1.896, 0 or nan was simulated as 0 and a negative armature passed --check).
TEST(MujocoModel, ModelsThatCannotExistAreRefused) {
  test::TempDir dir;
  const std::string shipped = test::readFile(test::sourcePath("config/mujoco/pitch_roll.xml"));
  const auto edited = [&](const std::string& from, const std::string& to) {
    std::string text = shipped;
    const auto pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return text.replace(pos, from.size(), to);
  };
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"mass=\"1.896\"", "mass=\"-1.896\"", "body 'roll_link' has a mass of"},
      {"mass=\"1.896\"", "mass=\"0\"", "body 'roll_link' has a mass of 0 kg"},
      {"mass=\"1.896\"", "mass=\"nan\"", "body 'roll_link' has a mass of"},
      {"mass=\"1.896\"", "mass=\"1e30\"", "body 'roll_link' has a mass of 1e+30 kg"},
      {"armature=\"0.95744\"", "armature=\"-0.95744\"", "has armature -0.95744"},
      {"damping=\"0.25\"", "damping=\"-0.25\"", "has damping -0.25"},
      {"frictionloss=\"0.25\"", "frictionloss=\"-0.25\"", "has frictionloss -0.25"},
  };
  for (const auto& [from, to, message] : cases) {
    test::writeFile(dir / "arm.xml", edited(from, to));
    std::string error;
    try {
      const ModelPtr model = loadModel(dir / "arm.xml");
      describeArm(model.get(), dir / "arm.xml");
    } catch (const ConfigError& e) {
      error = e.what();
    }
    EXPECT_NE(error.find(dir / "arm.xml: "), std::string::npos) << to << ": " << error;
    EXPECT_NE(error.find(message), std::string::npos) << to << ": " << error;
  }
  test::writeFile(dir / "arm.xml", shipped);  // and the shipped one passes
  const ModelPtr model = loadModel(dir / "arm.xml");
  EXPECT_NO_THROW(describeArm(model.get(), dir / "arm.xml"));
}

TEST(MujocoModel, BadModelsAreRejectedNamingTheFile) {
  EXPECT_THROW(loadModel("/nonexistent/arm.xml"), ConfigError);
  try {
    loadModel("/nonexistent/arm.xml");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.xml"), std::string::npos);
  }
}

}  // namespace
}  // namespace armd::mujoco
