#include "armd/runtime/mode_machine.hpp"

namespace armd {

namespace {

bool isPlan(ArmMode m) { return m == ArmMode::kPlanTrain || m == ArmMode::kPlanTest || m == ArmMode::kPlanMoveTo; }

bool isReaction(ArmMode m) { return m == ArmMode::kStopping || m == ArmMode::kRetreating || m == ArmMode::kComplying; }

CommandVerdict admit(ModeAction action, ArmMode next, const char* what) { return {true, action, next, what}; }
CommandVerdict refuse(ArmMode now, const char* why) { return {false, ModeAction::kNone, now, why}; }

// Refusals shared by several commands: before the first cycle, after the end, while a
// reaction runs or a collision is latched.
bool refusedByState(ArmMode m, CommandVerdict* out) {
  switch (m) {
    case ArmMode::kStarting:
      *out = refuse(m, "not running yet, try again");
      return true;
    case ArmMode::kStopped:
    case ArmMode::kFault:
      *out = refuse(m, "the run has ended");
      return true;
    case ArmMode::kStopping:
    case ArmMode::kRetreating:
      *out = refuse(m, "a collision reaction is moving the arm; once it is at rest, recover first (armd ctl recover)");
      return true;
    case ArmMode::kComplying:
      *out = refuse(m, "the arm is complying after a collision; recover first (armd ctl recover)");
      return true;
    case ArmMode::kLatched:
      *out = refuse(m, "a collision is latched; recover first (armd ctl recover)");
      return true;
    default:
      return false;
  }
}

CommandVerdict decideHold(ArmMode m) {
  CommandVerdict v;
  if (refusedByState(m, &v)) return v;
  if (m == ArmMode::kHold || m == ArmMode::kRecovering) return refuse(m, "already holding");
  return admit(ModeAction::kBrakeToHold, ArmMode::kHold, "braking to rest, then holding; adaptation off");
}

CommandVerdict decideRetrain(ArmMode m, const CommandContext& c) {
  CommandVerdict v;
  if (refusedByState(m, &v)) return v;
  if (m == ArmMode::kRecovering) {
    return refuse(m, "collision detection re-arms after collision.rearm_after_s of quiet; try again then");
  }
  if (!c.plan_trains) return refuse(m, "the configuration has no training phase");
  if (!c.retrain_fits) {
    return refuse(m, "the training trajectory from the current pose would cross a soft limit; move first");
  }
  return admit(ModeAction::kStartRetrain, ArmMode::kRetrain, "braking to rest, then the training phase from there");
}

CommandVerdict decideEstimate(ArmMode m) {
  CommandVerdict v;
  if (refusedByState(m, &v)) return v;
  if (m == ArmMode::kEstimate) return refuse(m, "already estimating");
  if (m == ArmMode::kHold || m == ArmMode::kRecovering) return refuse(m, "holding: adaptation is already off");
  return admit(ModeAction::kNone, ArmMode::kEstimate, "adaptation off, test gains; the motion continues");
}

CommandVerdict decideSaveParams(ArmMode m) {
  if (m == ArmMode::kStarting) return refuse(m, "not running yet, try again");
  if (m == ArmMode::kStopped || m == ArmMode::kFault) return refuse(m, "the run has ended");
  return admit(ModeAction::kSaveParams, m, "a learned-parameter snapshot is on its way to the logger");
}

CommandVerdict decideStop(ArmMode m) {  // admitted in every mode: the operator can always end the run
  if (m == ArmMode::kStopped || m == ArmMode::kFault) return admit(ModeAction::kNone, m, "the run is already ending");
  return admit(ModeAction::kEndRun, ArmMode::kStopped, "ending the run at the next cycle");
}

CommandVerdict decideRecover(ArmMode m) {
  if (m == ArmMode::kLatched) {
    return admit(ModeAction::kRecover, ArmMode::kRecovering, "unlatched; holding until detection re-arms");
  }
  if (m == ArmMode::kComplying) {
    return admit(ModeAction::kRecoverFromComply, ArmMode::kRecovering,
                 "unlatched; braking the arm's motion to rest, then holding there until detection re-arms");
  }
  if (m == ArmMode::kStopping || m == ArmMode::kRetreating) {
    return refuse(m, "the reaction is still moving the arm; recover once it is at rest");
  }
  if (m == ArmMode::kStarting) return refuse(m, "not running yet, try again");
  if (m == ArmMode::kStopped || m == ArmMode::kFault) return refuse(m, "the run has ended");
  return refuse(m, "no collision to recover from");
}

}  // namespace

const char* armModeName(ArmMode mode) {
  switch (mode) {
    case ArmMode::kStarting:
      return "starting";
    case ArmMode::kPlanTrain:
      return "plan_train";
    case ArmMode::kPlanTest:
      return "plan_test";
    case ArmMode::kPlanMoveTo:
      return "plan_move_to";
    case ArmMode::kHold:
      return "hold";
    case ArmMode::kRetrain:
      return "retrain";
    case ArmMode::kEstimate:
      return "estimate";
    case ArmMode::kStopping:
      return "stopping";
    case ArmMode::kRetreating:
      return "retreating";
    case ArmMode::kComplying:
      return "complying";
    case ArmMode::kLatched:
      return "latched";
    case ArmMode::kRecovering:
      return "recovering";
    case ArmMode::kStopped:
      return "stopped";
    case ArmMode::kFault:
      return "fault";
  }
  return "unknown";
}

const char* operatorCommandName(OperatorCommand command) {
  switch (command) {
    case OperatorCommand::kHold:
      return "hold";
    case OperatorCommand::kRetrain:
      return "retrain";
    case OperatorCommand::kEstimate:
      return "estimate";
    case OperatorCommand::kSaveParams:
      return "save-params";
    case OperatorCommand::kStop:
      return "stop";
    case OperatorCommand::kRecover:
      return "recover";
    case OperatorCommand::kNone:
      break;
  }
  return "none";
}

CommandVerdict ModeMachine::decide(ArmMode mode, OperatorCommand command, const CommandContext& context) noexcept {
  switch (command) {
    case OperatorCommand::kHold:
      return decideHold(mode);
    case OperatorCommand::kRetrain:
      return decideRetrain(mode, context);
    case OperatorCommand::kEstimate:
      return decideEstimate(mode);
    case OperatorCommand::kSaveParams:
      return decideSaveParams(mode);
    case OperatorCommand::kStop:
      return decideStop(mode);
    case OperatorCommand::kRecover:
      return decideRecover(mode);
    case OperatorCommand::kNone:
      break;
  }
  return refuse(mode, "unknown command");
}

void ModeMachine::reset() noexcept { *this = ModeMachine{}; }

CommandVerdict ModeMachine::command(OperatorCommand command, const CommandContext& context) noexcept {
  const CommandVerdict v = decide(mode_, command, context);
  if (!v.admitted) return v;
  if (v.action == ModeAction::kEndRun) stop_requested_ = true;
  if (v.action == ModeAction::kRecover || v.action == ModeAction::kRecoverFromComply) {
    latched_reaction_ = CollisionReaction::kNone;
  }
  mode_ = v.next;
  return v;
}

void ModeMachine::followPlan(const PhaseSpec& phase) noexcept {
  if (mode_ != ArmMode::kStarting && !isPlan(mode_)) return;
  mode_ = phase.type == PhaseType::kMoveTo ? ArmMode::kPlanMoveTo
          : phase.adapts()                 ? ArmMode::kPlanTrain
                                           : ArmMode::kPlanTest;
}

void ModeMachine::collision(CollisionReaction reaction) noexcept {
  if (ended() || mode_ == ArmMode::kStarting || reaction == CollisionReaction::kNone) return;
  latched_reaction_ = reaction;
  mode_ = reaction == CollisionReaction::kStop      ? ArmMode::kStopping
          : reaction == CollisionReaction::kRetreat ? ArmMode::kRetreating
                                                    : ArmMode::kComplying;
}

void ModeMachine::overrideAtRest() noexcept {
  if (mode_ == ArmMode::kStopping || mode_ == ArmMode::kRetreating) mode_ = ArmMode::kLatched;
  if (mode_ == ArmMode::kRetrain || mode_ == ArmMode::kEstimate) mode_ = ArmMode::kHold;  // its motion is over
}

void ModeMachine::detectionArmed() noexcept {
  if (mode_ == ArmMode::kRecovering) mode_ = ArmMode::kHold;
}

void ModeMachine::complyLimit(const char* why) noexcept {
  if (mode_ != ArmMode::kComplying) return;
  comply_end_ = why;
  mode_ = ArmMode::kStopping;
}

void ModeMachine::finished() noexcept {
  if (mode_ != ArmMode::kFault) mode_ = ArmMode::kStopped;
}

void ModeMachine::fault() noexcept { mode_ = ArmMode::kFault; }

bool ModeMachine::followsPhaseMode() const noexcept {
  return isPlan(mode_) || mode_ == ArmMode::kRetrain || mode_ == ArmMode::kStarting;
}

bool ModeMachine::onPlan() const noexcept { return isPlan(mode_) || mode_ == ArmMode::kStarting; }

bool ModeMachine::reactionHolds() const noexcept { return isReaction(mode_) || mode_ == ArmMode::kLatched; }

CollisionReaction ModeMachine::reaction() const noexcept {
  return reactionHolds() ? latched_reaction_ : CollisionReaction::kNone;
}

int planTrainingPhase(const PhasePlan& plan) noexcept {
  for (int i = 0; i < plan.count; ++i) {
    const PhaseSpec& p = plan.phases[i];
    if (p.adapts() && p.type == PhaseType::kSinusoids) return i;
  }
  return -1;
}

}  // namespace armd
