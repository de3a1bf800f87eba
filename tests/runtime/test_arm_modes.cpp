// The mode machine in the control cycle (issue 27), on the idealised plant in virtual
// time: commands that arrive during a reflex leave it alone, and the comply reaction is
// bounded in drift and in time. The numbers measured are in the comments.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "../support/sim_cycle_rig.hpp"

namespace armd {
namespace {

const char* kImpact =
    "sim.external_force.pushes=[{start_s: 612, direction: [0.396, 0.682, 0.615], peak_n: 20, rise_s: 0.02, hold_s: "
    "0.2}]";

struct ModeRig : test::SimCycleRig {
  Vec2 last_q = Vec2::Zero();
  explicit ModeRig(std::vector<std::string> sets) : SimCycleRig("config/sim_collision.yaml", withImpact(sets)) {}
  static std::vector<std::string> withImpact(std::vector<std::string> sets) {
    sets.insert(sets.begin(), kImpact);
    return sets;
  }
  // Steps until simulated time t; the status of the last step (kRunning unless it stopped).
  CycleStatus runUntil(double t) {
    CycleStatus status = CycleStatus::kRunning;
    while (hal->timeS() < t && status == CycleStatus::kRunning) {
      status = cycle->step();
      ControlRecord r;
      while (control_queue.tryPop(r)) last_q = Vec2(r.q[0], r.q[1]);
      ParamsRecord p;
      while (params_queue.tryPop(p)) {
      }
    }
    return status;
  }
  Vec2 q() const {  // the plant's true joint angles
    Vec2 q_true = Vec2::Zero();
    hal->truePosition(q_true);
    return q_true;
  }
};

// The race of issue 27: a hold during a retreat swapped the reflex's brake for the
// operator's and aborted the retreat. Now hold, retrain, estimate and recover are refused
// while it moves, and the arm ends exactly where it ends without them.
TEST(ArmModes, CommandsDuringAReflexLeaveItAlone) {
  for (const char* reaction : {"retreat", "stop"}) {
    const std::string set = std::string("collision.reaction=") + reaction;
    ModeRig quiet({set});
    ASSERT_EQ(quiet.runUntil(614.0), CycleStatus::kRunning) << quiet.cycle->stats().fault_what;
    ModeRig pressed({set});
    ASSERT_EQ(pressed.runUntil(612.02), CycleStatus::kRunning);  // detected at 612.008 s
    const ArmMode moving = std::string(reaction) == "retreat" ? ArmMode::kRetreating : ArmMode::kStopping;
    ASSERT_EQ(pressed.cycle->mode(), moving) << reaction;
    for (OperatorCommand c :
         {OperatorCommand::kHold, OperatorCommand::kRetrain, OperatorCommand::kEstimate, OperatorCommand::kRecover}) {
      const CommandVerdict v = pressed.cycle->applyCommand(c);
      EXPECT_FALSE(v.admitted) << reaction << " x " << operatorCommandName(c);
      EXPECT_NE(std::string(v.reason).find("moving the arm"), std::string::npos) << v.reason;
      EXPECT_EQ(pressed.cycle->mode(), moving);
      pressed.runUntil(pressed.hal->timeS() + 0.01);  // one each 10 ms, through the reaction
    }
    EXPECT_TRUE(pressed.cycle->applyCommand(OperatorCommand::kSaveParams).admitted);
    ASSERT_EQ(pressed.runUntil(614.0), CycleStatus::kRunning);
    EXPECT_EQ(pressed.cycle->mode(), ArmMode::kLatched) << reaction;
    EXPECT_EQ(quiet.cycle->mode(), ArmMode::kLatched);
    EXPECT_EQ((pressed.q() - quiet.q()).cwiseAbs().maxCoeff(), 0.0) << reaction << ": the commands moved the arm";
    // Latched: still refused, with the reason to recover; recover leads to a hold.
    const CommandVerdict hold = pressed.cycle->applyCommand(OperatorCommand::kHold);
    EXPECT_FALSE(hold.admitted);
    EXPECT_NE(std::string(hold.reason).find("recover first"), std::string::npos) << hold.reason;
    EXPECT_TRUE(pressed.cycle->applyCommand(OperatorCommand::kRecover).admitted);
    EXPECT_EQ(pressed.cycle->mode(), ArmMode::kRecovering);
    ASSERT_EQ(pressed.runUntil(616.0), CycleStatus::kRunning);
    EXPECT_EQ(pressed.cycle->mode(), ArmMode::kHold) << "detection re-armed after 1 s of quiet";
  }
}

// With the gravity terms learned 14 % low (a rig-like sweep's a9 error), comply sinks: the
// tracking stop cannot see it (e = 0 by construction). The drift bound stops it.
TEST(ArmModes, ComplyStopsAtItsDriftBoundWhenTheModelSinks) {
  const auto sinking = [](const std::vector<std::string>& sets) {
    auto rig = std::make_unique<ModeRig>(sets);
    EXPECT_EQ(rig->runUntil(611.0), CycleStatus::kRunning);
    Vec9 a = rig->cycle->controller().aHat();
    a[7] *= 0.86;
    a[8] *= 0.86;
    rig->cycle->controller().setAHat(a);
    return rig;
  };
  // Without a bound to speak of, the arm sinks far: past 0.3 rad or into the soft limit.
  {
    auto free_fall = sinking({"collision.reaction=comply", "collision.comply.max_drift_rad=3.2"});
    ASSERT_EQ(free_fall->runUntil(612.02), CycleStatus::kRunning);
    ASSERT_EQ(free_fall->cycle->mode(), ArmMode::kComplying);
    const Vec2 start = free_fall->q();
    const CycleStatus end = free_fall->runUntil(622.0);
    const double drift = (free_fall->q() - start).cwiseAbs().maxCoeff();
    EXPECT_TRUE(end == CycleStatus::kSafetyStop || drift > 0.3) << "drift " << drift;  // 0.504 rad in 10 s
  }
  auto rig = sinking({"collision.reaction=comply", "collision.comply.max_drift_rad=0.1"});
  ASSERT_EQ(rig->runUntil(612.02), CycleStatus::kRunning);
  ASSERT_EQ(rig->cycle->mode(), ArmMode::kComplying);
  const Vec2 start = rig->q();
  ASSERT_EQ(rig->runUntil(622.0), CycleStatus::kRunning) << rig->cycle->stats().fault_what;
  EXPECT_STREQ(rig->cycle->stats().comply_end_reason, "collision.comply.max_drift_rad");
  EXPECT_EQ(rig->cycle->mode(), ArmMode::kLatched);
  const double drift = (rig->q() - start).cwiseAbs().maxCoeff();
  EXPECT_GT(drift, 0.1);
  EXPECT_LT(drift, 0.13) << "braked at 2 rad/s^2";  // 0.128 rad: the bound at 612.33 s, then the brake
  const Vec2 held = rig->q();
  ASSERT_EQ(rig->runUntil(624.0), CycleStatus::kRunning);
  EXPECT_LT((rig->q() - held).cwiseAbs().maxCoeff(), 2e-3) << "held under position control";  // 1 urad
  EXPECT_TRUE(rig->cycle->applyCommand(OperatorCommand::kRecover).admitted);
}

TEST(ArmModes, ComplyStopsAtItsTimeBound) {
  ModeRig rig({"collision.reaction=comply", "collision.comply.max_time_s=2"});
  ASSERT_EQ(rig.runUntil(612.02), CycleStatus::kRunning);
  ASSERT_EQ(rig.cycle->mode(), ArmMode::kComplying);
  const double began_s = rig.cycle->stats().collision_events[rig.cycle->stats().collision_event_count - 1].t_s;
  ASSERT_EQ(rig.runUntil(616.0), CycleStatus::kRunning);
  EXPECT_STREQ(rig.cycle->stats().comply_end_reason, "collision.comply.max_time_s");
  EXPECT_NEAR(rig.cycle->stats().comply_end_t_s - began_s, 2.0, 1e-3);  // 2.0003 s
  EXPECT_EQ(rig.cycle->mode(), ArmMode::kLatched);
}

}  // namespace
}  // namespace armd
