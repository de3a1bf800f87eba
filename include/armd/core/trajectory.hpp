// Trajectory phases (SPEC 9): move-to, sums of sinusoids, hold.
//
// A sinusoid phase of joint i is q_i(t) = origin_i + sum_k A_k (1 - cos(2 pi f_k t)), the
// form of (4-1), (4-4) and (4-9); it starts at its origin with zero velocity.
// A move-to moves one joint at a time with constant acceleration +a then -a
// (0.1 rad/s^2 by default), so velocity never jumps; then it settles for settle_s.
#pragma once

#include <array>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/types.hpp"

namespace armd {

constexpr int kMaxPhases = 16;
constexpr double kUntilStopped = 1e300;  // a hold phase's duration: until the run is stopped
constexpr int kMaxSinusoidTerms = 8;

// kBrake: operator overrides only; kLine: a collision's retreat (a straight joint-space line
// to target_rad, bang-bang at accel_rad_s2 along it, then settle_s).
enum class PhaseType { kMoveTo, kSinusoids, kHold, kBrake, kLine };

struct SinusoidTerm {
  double amplitude_rad = 0.0;
  double frequency_hz = 0.0;
};

struct PhaseSpec {
  PhaseType type = PhaseType::kHold;
  ControlMode mode = ControlMode::kTest;  // gains; adaptation on only if kTrain and not a move-to
  double duration_s = 0.0;                // sinusoids, hold; a move-to's follows from its distance
  Vec2 target_rad = Vec2::Zero();         // move_to, hold (if has_target)
  bool has_target = false;                // hold: false = hold where the previous phase ended
  double accel_rad_s2 = 0.1;              // move_to
  double settle_s = 0.5;                  // move_to: hold at the target afterwards
  Vec2 origin_rad = Vec2::Zero();         // sinusoids (if has_origin)
  bool has_origin = false;                // sinusoids: false = start where the previous phase ended
  std::array<std::array<SinusoidTerm, kMaxSinusoidTerms>, kJoints> terms{};
  std::array<int, kJoints> term_count{{0, 0}};
  Vec2 brake_velocity = Vec2::Zero();     // kBrake: velocity at its start; decelerates at accel_rad_s2
  bool validate = false;                  // sinusoids: the frozen model is scored along it, no adaptation

  bool adapts() const { return mode == ControlMode::kTrain && type != PhaseType::kMoveTo && !validate; }
};

struct PhasePlan {
  std::array<PhaseSpec, kMaxPhases> phases{};
  int count = 0;
};

// Where a brake from (q, dq) at `decel` [rad/s^2] on each joint comes to rest.
Vec2 brakeEndPosition(const Vec2& q, const Vec2& dq, double decel);

// Desired state of a sinusoid phase at time t since the phase began.
DesiredState sampleSinusoids(const PhaseSpec& phase, double t_s);

// Duration of a move-to from `start` [s], including the settle time.
double moveToDuration(const PhaseSpec& phase, const Vec2& start);

// Desired state of a move-to from `start` at time t since the phase began.
DesiredState sampleMoveTo(const PhaseSpec& phase, const Vec2& start, double t_s);

// The plan's duration [s] run from `start`: each move-to from where the previous phase
// ends (kUntilStopped or more if a hold lasts until stopped).
double plannedDuration(const PhasePlan& plan, const Vec2& start);

// A line from `start` to phase.target_rad: its duration including settle_s, and its state.
double lineDuration(const PhaseSpec& phase, const Vec2& start);
DesiredState sampleLine(const PhaseSpec& phase, const Vec2& start, double t_s);

constexpr int kOverridePhase = -2;  // TrajectorySample::phase while an operator override runs

struct TrajectorySample {
  DesiredState desired;
  int phase = -1;          // index into the plan; -1 once the plan is finished; kOverridePhase
  const PhaseSpec* spec = nullptr;  // the phase being run (plan or override)
  bool phase_started = false;
};

// Steps through a PhasePlan in time. No allocation; all calls after start() are noexcept.
class TrajectoryGenerator {
 public:
  void configure(const PhasePlan& plan) { plan_ = plan; }

  // Begins the plan at time t0 with the arm at `measured_q`.
  void start(double t0_s, const Vec2& measured_q) noexcept;

  // Jumps to phase `index` at time t, starting from position `from_q` with zero velocity.
  void enterPhase(int index, double t_s, const Vec2& from_q) noexcept;

  TrajectorySample sample(double t_s) noexcept;

  // Operator override (issue 5): from time t, brake from the current nominal (q, dq) to
  // rest at `decel`, then run `then` if given (a sinusoid without an origin runs about
  // where the brake stopped), then hold where it ended (test gains) until the run ends.
  // Replaces the rest of the plan; the desired position and velocity stay continuous.
  void startOverride(double t_s, const DesiredState& from, double decel, const PhaseSpec* then) noexcept;
  bool overrideActive() const { return override_active_; }

  const PhasePlan& plan() const { return plan_; }
  double phaseStartTime() const { return phase_start_s_; }
  double currentPhaseDuration() const { return current_duration_s_; }

 private:
  DesiredState evaluate(const PhaseSpec& phase, double t_in_phase) const noexcept;

  PhasePlan plan_;
  void enterOverride(const PhaseSpec& phase, double t_s, const Vec2& from_q) noexcept;

  bool override_active_ = false;
  PhaseSpec override_;
  PhaseSpec override_next_;
  bool has_override_next_ = false;
  int phase_ = -1;
  double phase_start_s_ = 0.0;
  double current_duration_s_ = 0.0;
  Vec2 phase_from_q_ = Vec2::Zero();
  DesiredState last_;
};

}  // namespace armd
