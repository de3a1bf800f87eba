// The mode machine (issue 27): every (mode, command) pair against the table of
// docs/modes.md, the transitions the cycle drives, and the races the old flags lost.
#include "armd/runtime/mode_machine.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace armd {
namespace {

constexpr OperatorCommand kCommands[] = {OperatorCommand::kHold,     OperatorCommand::kRetrain,
                                         OperatorCommand::kEstimate, OperatorCommand::kSaveParams,
                                         OperatorCommand::kStop,     OperatorCommand::kRecover};

// The table, one row per mode, one letter per command in kCommands' order:
// A admitted, R refused.
struct Row {
  ArmMode mode;
  const char* verdicts;  // hold retrain estimate save-params stop recover
};
constexpr Row kTable[] = {
    {ArmMode::kStarting, "RRRRAR"},   {ArmMode::kPlanTrain, "AAAAAR"}, {ArmMode::kPlanTest, "AAAAAR"},
    {ArmMode::kPlanMoveTo, "AAAAAR"}, {ArmMode::kHold, "RARAAR"},      {ArmMode::kRetrain, "AAAAAR"},
    {ArmMode::kEstimate, "AARAAR"},   {ArmMode::kStopping, "RRRAAR"},  {ArmMode::kRetreating, "RRRAAR"},
    {ArmMode::kComplying, "RRRAAA"},  {ArmMode::kLatched, "RRRAAA"},   {ArmMode::kRecovering, "RRRAAR"},
    {ArmMode::kStopped, "RRRRAR"},    {ArmMode::kFault, "RRRRAR"},
};
static_assert(sizeof(kTable) / sizeof(kTable[0]) == kArmModes);

CommandContext canRetrain() { return CommandContext{true, true}; }

TEST(ModeMachine, EveryModeAndCommandIsAdmittedOrRefusedAsTheTableSays) {
  int pairs = 0;
  for (const Row& row : kTable) {
    for (int c = 0; c < 6; ++c) {
      const CommandVerdict v = ModeMachine::decide(row.mode, kCommands[c], canRetrain());
      const bool admitted = row.verdicts[c] == 'A';
      EXPECT_EQ(v.admitted, admitted) << armModeName(row.mode) << " x " << operatorCommandName(kCommands[c]) << ": "
                                      << v.reason;
      EXPECT_GT(std::strlen(v.reason), 10u) << "every verdict says why";  // armd ctl prints it
      if (!v.admitted) {
        EXPECT_EQ(v.next, row.mode) << "a refusal changes nothing";
        EXPECT_EQ(v.action, ModeAction::kNone);
      }
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, kArmModes * 6);
}

TEST(ModeMachine, AdmittedCommandsLeadWhereTheTableSays) {
  const auto next = [](ArmMode m, OperatorCommand c) { return ModeMachine::decide(m, c, canRetrain()).next; };
  for (ArmMode m :
       {ArmMode::kPlanTrain, ArmMode::kPlanTest, ArmMode::kPlanMoveTo, ArmMode::kRetrain, ArmMode::kEstimate}) {
    EXPECT_EQ(next(m, OperatorCommand::kHold), ArmMode::kHold) << armModeName(m);
    EXPECT_EQ(next(m, OperatorCommand::kRetrain), ArmMode::kRetrain) << armModeName(m);
    EXPECT_EQ(next(m, OperatorCommand::kStop), ArmMode::kStopped) << armModeName(m);
    EXPECT_EQ(next(m, OperatorCommand::kSaveParams), m) << armModeName(m);
  }
  EXPECT_EQ(next(ArmMode::kPlanTrain, OperatorCommand::kEstimate), ArmMode::kEstimate);
  EXPECT_EQ(next(ArmMode::kHold, OperatorCommand::kRetrain), ArmMode::kRetrain);
  EXPECT_EQ(next(ArmMode::kLatched, OperatorCommand::kRecover), ArmMode::kRecovering);
  EXPECT_EQ(ModeMachine::decide(ArmMode::kLatched, OperatorCommand::kRecover, {}).action, ModeAction::kRecover);
  EXPECT_EQ(ModeMachine::decide(ArmMode::kComplying, OperatorCommand::kRecover, {}).action,
            ModeAction::kRecoverFromComply);
  EXPECT_EQ(ModeMachine::decide(ArmMode::kHold, OperatorCommand::kRetrain, canRetrain()).action,
            ModeAction::kStartRetrain);
  EXPECT_EQ(ModeMachine::decide(ArmMode::kPlanTest, OperatorCommand::kHold, {}).action, ModeAction::kBrakeToHold);
}

TEST(ModeMachine, RetrainNeedsATrainingPhaseThatFitsAndSaysWhichIsMissing) {
  const CommandVerdict none = ModeMachine::decide(ArmMode::kHold, OperatorCommand::kRetrain, {false, true});
  EXPECT_FALSE(none.admitted);
  EXPECT_NE(std::string(none.reason).find("no training phase"), std::string::npos) << none.reason;
  const CommandVerdict outside = ModeMachine::decide(ArmMode::kHold, OperatorCommand::kRetrain, {true, false});
  EXPECT_FALSE(outside.admitted);
  EXPECT_NE(std::string(outside.reason).find("soft limit"), std::string::npos) << outside.reason;
}

// The race the flags lost: a hold during a reflex swapped its brake for the operator's and
// aborted a retreat. Now every command arriving during each reaction keeps the reaction.
TEST(ModeMachine, NoCommandButStopAndSaveInterruptsAReaction) {
  for (CollisionReaction r : {CollisionReaction::kStop, CollisionReaction::kRetreat, CollisionReaction::kComply}) {
    for (OperatorCommand c : {OperatorCommand::kHold, OperatorCommand::kRetrain, OperatorCommand::kEstimate}) {
      ModeMachine m;
      PhaseSpec test;  // a hold phase, test gains
      m.followPlan(test);
      m.collision(r);
      const ArmMode reacting = m.mode();
      const CommandVerdict v = m.command(c, canRetrain());
      EXPECT_FALSE(v.admitted) << collisionReactionName(r) << " x " << operatorCommandName(c);
      EXPECT_EQ(m.mode(), reacting);
      EXPECT_EQ(m.reaction(), r);
    }
  }
}

TEST(ModeMachine, AReactionRunsToRestThenLatchesUntilRecoverThenHoldsUntilArmed) {
  ModeMachine m;
  PhaseSpec train;
  train.type = PhaseType::kSinusoids;
  train.mode = ControlMode::kTrain;
  m.followPlan(train);
  EXPECT_EQ(m.mode(), ArmMode::kPlanTrain);
  EXPECT_TRUE(m.followsPhaseMode());
  m.collision(CollisionReaction::kRetreat);
  EXPECT_EQ(m.mode(), ArmMode::kRetreating);
  EXPECT_FALSE(m.followsPhaseMode()) << "test gains, adaptation off";
  m.followPlan(train);  // the plan does not take the arm back
  EXPECT_EQ(m.mode(), ArmMode::kRetreating);
  EXPECT_FALSE(m.command(OperatorCommand::kRecover, {}).admitted) << "still moving";
  m.overrideAtRest();
  EXPECT_EQ(m.mode(), ArmMode::kLatched);
  EXPECT_TRUE(m.reactionHolds());
  m.detectionArmed();  // cannot happen while latched, and changes nothing
  EXPECT_EQ(m.mode(), ArmMode::kLatched);
  EXPECT_TRUE(m.command(OperatorCommand::kRecover, {}).admitted);
  EXPECT_EQ(m.mode(), ArmMode::kRecovering);
  EXPECT_EQ(m.reaction(), CollisionReaction::kNone);
  EXPECT_FALSE(m.command(OperatorCommand::kRetrain, canRetrain()).admitted) << "not before detection re-arms";
  m.detectionArmed();
  EXPECT_EQ(m.mode(), ArmMode::kHold);
  EXPECT_TRUE(m.command(OperatorCommand::kRetrain, canRetrain()).admitted);
  EXPECT_EQ(m.mode(), ArmMode::kRetrain);
  EXPECT_TRUE(m.followsPhaseMode());
  m.overrideAtRest();  // the retrain's motion ended: it holds there
  EXPECT_EQ(m.mode(), ArmMode::kHold);
}

TEST(ModeMachine, AComplyBoundStopsTheArmAndLatchesWithItsReason) {
  ModeMachine m;
  m.followPlan(PhaseSpec{});
  m.collision(CollisionReaction::kComply);
  EXPECT_TRUE(m.complying());
  m.complyLimit("collision.comply.max_drift_rad");
  EXPECT_EQ(m.mode(), ArmMode::kStopping);
  EXPECT_FALSE(m.complying());
  EXPECT_STREQ(m.complyEndReason(), "collision.comply.max_drift_rad");
  m.overrideAtRest();
  EXPECT_EQ(m.mode(), ArmMode::kLatched);
  m.complyLimit("again");  // only while complying
  EXPECT_EQ(m.mode(), ArmMode::kLatched);
}

TEST(ModeMachine, TheEndIsFinalAndStopIsAlwaysAdmitted) {
  ModeMachine m;
  EXPECT_TRUE(m.command(OperatorCommand::kStop, {}).admitted) << "even before the first cycle";
  EXPECT_TRUE(m.stopRequested());
  m.finished();
  EXPECT_EQ(m.mode(), ArmMode::kStopped);
  m.collision(CollisionReaction::kStop);
  m.followPlan(PhaseSpec{});
  EXPECT_EQ(m.mode(), ArmMode::kStopped);
  ModeMachine f;
  f.followPlan(PhaseSpec{});
  f.fault();
  f.finished();
  EXPECT_EQ(f.mode(), ArmMode::kFault) << "a fault is not overwritten by the end of the run";
}

TEST(ModeMachine, ThePlanModeFollowsThePhaseKind) {
  ModeMachine m;
  PhaseSpec move;
  move.type = PhaseType::kMoveTo;
  move.mode = ControlMode::kTrain;  // train gains, but a move-to never adapts
  m.followPlan(move);
  EXPECT_EQ(m.mode(), ArmMode::kPlanMoveTo);
  PhaseSpec validation;
  validation.type = PhaseType::kSinusoids;
  validation.mode = ControlMode::kTrain;
  validation.validate = true;
  m.followPlan(validation);
  EXPECT_EQ(m.mode(), ArmMode::kPlanTest);
  EXPECT_TRUE(m.command(OperatorCommand::kEstimate, {}).admitted);
  m.followPlan(move);  // estimate stays over the plan's phases
  EXPECT_EQ(m.mode(), ArmMode::kEstimate);
  EXPECT_FALSE(m.followsPhaseMode());
}

TEST(ModeMachine, TheTrainingPhaseIsTheFirstAdaptingSinusoid) {
  PhasePlan plan;
  plan.count = 3;
  plan.phases[0].type = PhaseType::kMoveTo;
  plan.phases[0].mode = ControlMode::kTrain;
  plan.phases[1].type = PhaseType::kSinusoids;
  plan.phases[1].mode = ControlMode::kTrain;
  plan.phases[1].validate = true;
  plan.phases[2].type = PhaseType::kSinusoids;
  plan.phases[2].mode = ControlMode::kTrain;
  EXPECT_EQ(planTrainingPhase(plan), 2);
  plan.count = 2;
  EXPECT_EQ(planTrainingPhase(plan), -1);
}

}  // namespace
}  // namespace armd
