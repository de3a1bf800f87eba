// The control-law seam (issue 27): both laws behind ControlLaw::update(state, reference),
// and the dither as a command modifier.
#include "armd/core/control_law.hpp"

#include <gtest/gtest.h>

#include "armd/core/arm_model.hpp"

namespace armd {
namespace {

ControllerSettings settings() {
  ControllerSettings s;
  s.rbf[0] = RbfLattice{10.5, -20, 20};
  s.rbf[1] = RbfLattice{10.5, -20, 20};
  return s;
}

RobotState stateAt(const Vec2& q, const Vec2& dq) {
  RobotState st;
  st.joints.q = q;
  st.joints.dq = dq;
  st.joints.dt_s = Vec2(1.0 / 3000, 1.0 / 3000);
  st.angles = JointAngles(q);
  return st;
}

TEST(ControlLaw, TheAdaptiveLawIsTheControllersUpdateAndAdaptsOnlyWhenAsked) {
  AdaptiveController via_law, direct;
  ASSERT_TRUE(via_law.configure(settings()));
  ASSERT_TRUE(direct.configure(settings()));
  AdaptiveLaw law(via_law);
  const RobotState st = stateAt(Vec2(0.2, -3.0), Vec2(0.3, -0.1));
  Reference ref;
  ref.desired.q = Vec2(0.21, -2.99);
  ref.desired.dq = Vec2(0.5, -0.12);
  ref.desired.ddq = Vec2(0.3, 0.1);
  ref.gains = ControlMode::kTrain;
  for (bool adapt : {false, true}) {
    ref.adapt = adapt;
    const ControlOutput a = law.update(st, ref);
    const ControlOutput b = direct.update(st.joints, st.angles, ref.desired, ref.gains, ref.adapt);
    EXPECT_EQ(a.torque_nm, b.torque_nm);
    EXPECT_EQ(a.s, b.s);
    EXPECT_EQ(via_law.aHat(), direct.aHat());
  }
  EXPECT_NE(via_law.aHat(), Vec9::Zero()) << "adapted on the second cycle";
}

TEST(ControlLaw, ComplyIsTheLearnedModelAtTheMeasuredStateLessDamping) {
  AdaptiveController model;
  ASSERT_TRUE(model.configure(settings()));
  model.setAHat(nominalParameters());
  model.rbf(0).setCoefficient(25, 0.4);
  ComplyLaw law(model, 5.0);
  const RobotState st = stateAt(Vec2(-1.0, -3.0), Vec2(0.05, -0.02));
  Reference ref;  // not tracked: whatever it says
  ref.desired.q = Vec2(1.0, 1.0);
  const ControlOutput out = law.update(st, ref);
  DesiredState at;
  at.q = st.joints.q;
  at.dq = st.joints.dq;
  const Vec2 expected = model.modelTorque(at) - 5.0 * st.joints.dq;
  EXPECT_LT((out.torque_nm - expected).norm(), 1e-12);
  EXPECT_EQ(out.e, Vec2::Zero());
  EXPECT_NEAR(out.friction_nm[0], model.learnedFriction(0, 0.05), 1e-15);
}

TEST(ControlLaw, TheDitherGivesWayAtTheCapAndNeverCutsTheControlTorque) {
  ControllerSettings s = settings();
  s.dither.amplitude_nm = Vec2(2.0, 2.0);
  s.dither.frequency_hz = 200.0;
  AdaptiveController c;
  ASSERT_TRUE(c.configure(s));
  const DitherModifier dither(c, Vec2(10.0, 10.0));
  ControlOutput free_cmd;
  free_cmd.torque_nm = Vec2(1.0, -1.0);
  const double t = 1.0 / 800.0;  // a quarter period: the full amplitude
  EXPECT_FALSE(dither.apply(t, &free_cmd));
  EXPECT_NEAR(free_cmd.torque_nm[0], 3.0, 1e-12);
  EXPECT_NEAR(free_cmd.torque_nm[1], 1.0, 1e-12);
  ControlOutput at_cap;
  at_cap.torque_nm = Vec2(9.5, 12.0);
  EXPECT_TRUE(dither.apply(t, &at_cap));
  EXPECT_DOUBLE_EQ(at_cap.torque_nm[0], 10.0);  // clipped to the cap
  EXPECT_DOUBLE_EQ(at_cap.torque_nm[1], 12.0);  // beyond it alone: the control torque kept
}

}  // namespace
}  // namespace armd
