// What the arm is doing, in one place (issue 27): the plan's phase, an operator's hold,
// retrain or estimate, a collision reaction, a latched collision and its recovery, the end
// of the run. Every transition happens here, and every operator command is admitted or
// refused here, with a reason, against the mode of the cycle that applies it -- never
// against a status record the supervisor read earlier. docs/modes.md is the table.
//
// Pure and allocation-free: the control cycle feeds it what happened (the plan's phase,
// a collision, the override at rest, detection re-armed, a comply bound) and carries out
// the ModeAction of each admitted command (it owns the trajectory, the detector and the
// logs). Unit-tested without any I/O (tests/runtime/test_mode_machine.cpp).
#pragma once

#include <cstdint>

#include "armd/core/trajectory.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/records.hpp"

namespace armd {

enum class ArmMode : std::int32_t {
  kStarting = 0,  // before the first cycle
  kPlanTrain,     // following the plan: a phase that adapts
  kPlanTest,      // ... a phase that does not (test sinusoids, hold, validation)
  kPlanMoveTo,    // ... a move-to
  kHold,          // operator hold: the nominal braked to rest, then held; adaptation off
  kRetrain,       // operator retrain: the training phase from where the brake stops
  kEstimate,      // operator estimate: the motion continues, test gains, adaptation off
  kStopping,      // collision reaction stop: braking to rest
  kRetreating,    // collision reaction retreat: back along the path
  kComplying,     // collision reaction comply: the learned model only, no position loop
  kLatched,       // a reaction ended at rest; the collision stays latched until recover
  kRecovering,    // recovered: holding until detection re-arms (collision.rearm_after_s of quiet)
  kStopped,       // the run ends: the plan finished, its time is up, or an operator stop
  kFault,         // a safety stop or a hardware fault ended the run
};
constexpr int kArmModes = 14;
const char* armModeName(ArmMode mode);

// What the cycle does for an admitted command.
enum class ModeAction : std::int32_t {
  kNone,               // nothing to do (the mode changed, or nothing needed changing)
  kBrakeToHold,        // brake the nominal to rest at safety.brake_decel_rad_s2, then hold
  kStartRetrain,       // brake the nominal, then the training phase from there
  kSaveParams,         // a learned-parameter snapshot to the logger
  kEndRun,             // finish at the next step
  kRecover,            // unlatch the detector (it re-arms after arm_after_s of quiet)
  kRecoverFromComply,  // ... and brake the measured motion to rest, then hold there
};

// What the cycle knows when a command arrives (only retrain needs it).
struct CommandContext {
  bool plan_trains = false;   // the plan has a training phase (planTrainingPhase)
  bool retrain_fits = false;  // run from where the brake would stop, it stays inside the soft limits
};

// The machine's answer to one command.
struct CommandVerdict {
  bool admitted = false;
  ModeAction action = ModeAction::kNone;
  ArmMode next = ArmMode::kStarting;  // the mode after it
  const char* reason = "";            // why it was refused, or what it did
  explicit operator bool() const { return admitted; }
};

// The command's name as `armd ctl` takes it ("save-params"), "none" for kNone.
const char* operatorCommandName(OperatorCommand command);

// The same command, now tagged so that the supervisor matches each reply to its request.
struct CommandRequest {
  std::uint32_t sequence = 0;
  OperatorCommand command = OperatorCommand::kNone;
};
struct CommandReply {
  std::uint32_t sequence = 0;
  OperatorCommand command = OperatorCommand::kNone;
  std::int32_t admitted = 0;
  ArmMode mode = ArmMode::kStarting;  // after the command
  const char* reason = "";            // a string literal of the machine's
};

class ModeMachine {
 public:
  // The whole table: `command` in `mode`. Pure; the unit test enumerates it.
  static CommandVerdict decide(ArmMode mode, OperatorCommand command, const CommandContext& context) noexcept;

  void reset() noexcept;
  ArmMode mode() const noexcept { return mode_; }

  // An operator command: decide() against the mode now, and the transition if admitted.
  CommandVerdict command(OperatorCommand command, const CommandContext& context) noexcept;

  // What the cycle saw this cycle. Each is ignored in the modes it does not apply to.
  void followPlan(const PhaseSpec& phase) noexcept;     // kStarting and the plan modes follow the phase's kind
  void collision(CollisionReaction reaction) noexcept;  // a reaction begins (kNone: nothing changes)
  void overrideAtRest() noexcept;                       // the override reached its final hold
  void detectionArmed() noexcept;                       // collision detection is armed again
  void complyLimit(const char* why) noexcept;           // a comply bound: stop (brake to rest), then latched
  void finished() noexcept;                             // the plan ended, the time is up, or a stop was carried out
  void fault() noexcept;

  // What the stages ask of it.
  // The phase's own gains and adaptation (plan modes, retrain); else test gains, none.
  bool followsPhaseMode() const noexcept;
  bool onPlan() const noexcept;  // following the plan (validation scoring, the test hold's dither)
  bool complying() const noexcept { return mode_ == ArmMode::kComplying; }
  // A reaction is running or its collision is latched (in virtual time its hold ends the
  // run when the plan would have ended).
  bool reactionHolds() const noexcept;
  // The reaction running or latched (kNone otherwise), for the status.
  CollisionReaction reaction() const noexcept;
  bool stopRequested() const noexcept { return stop_requested_; }  // an operator stop
  bool ended() const noexcept { return mode_ == ArmMode::kStopped || mode_ == ArmMode::kFault; }
  const char* complyEndReason() const noexcept { return comply_end_; }  // "" unless a comply bound stopped it

 private:
  ArmMode mode_ = ArmMode::kStarting;
  CollisionReaction latched_reaction_ = CollisionReaction::kNone;
  bool stop_requested_ = false;
  const char* comply_end_ = "";
};

// The plan's training phase (the first adapting sinusoid phase), -1 if it has none: what
// retrain runs. One definition for the cycle, the supervisor and summary.json.
int planTrainingPhase(const PhasePlan& plan) noexcept;

}  // namespace armd
