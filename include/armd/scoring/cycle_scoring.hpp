// What a run achieved, computed on the logger side from the records the control cycle
// streams (issue 20): the cycle only controls. Not real-time; never called from the cycle.
//
// - CycleScorer: every cycle's CycleScoreRecord -> the validation of the frozen model
//   (torque RMS error per validation phase, as it is and through the estimator's elliptic
//   low-pass), the true contact's onset and peak (issue 19's latency), and the collision
//   detection's headroom (its signal's largest magnitude while armed outside any event).
//   Also the same unfiltered torque error within ±0.1 s of each velocity reversal of the
//   nominal (ReversalWindow, issue 28 item 5), where a velocity-only friction model is weakest.
// - complete*Record: the task-space and reference fields of the scoring streams, from the
//   joint-space values the cycle recorded: the truth projected by (3-6), p(q) by (3-1).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/sos_filter.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/records.hpp"
#include "armd/runtime/spsc_queue.hpp"

namespace armd {

// One joint's sums within the reversal windows of one validation phase (unfiltered).
struct ReversalWindowSums {
  double error_sq_sum = 0.0;    // Σ (command − model torque)² [N²m²]
  double command_sq_sum = 0.0;  // Σ command² [N²m²]
  std::uint64_t samples = 0;    // cycles inside a window (each counted once where windows overlap)
  std::uint64_t reversals = 0;
};

// Finds one joint's velocity reversals of the nominal and sums the error within ±kWindowS
// of each. A reversal is a sign change of dq_nominal (at the first cycle of the new sign)
// with |dq_nominal| > kVelocityFloorRadS within kWindowS before it (on the old side) and
// within kWindowS after it (on the new side). So a phase starting or ending at rest (or a
// sign flip of rounding there) has none, and neither has a rest longer than kWindowS
// between two motions (a stop and a start). The samples before a reversal come from a
// ring of the last 2·kWindowS of cycles, sized in configure: add() never allocates.
class ReversalWindow {
 public:
  static constexpr double kWindowS = 0.1;             // the window's half-width
  static constexpr double kVelocityFloorRadS = 1e-3;  // moving: |dq_nominal| above this
  void configure(double rate_hz);
  void reset() noexcept;  // a new phase: no history
  void add(double t_s, double dq_nominal_rad_s, double error_nm, double command_nm, ReversalWindowSums* sums) noexcept;

 private:
  struct Sample {
    double t_s, error_nm, command_nm;
  };
  bool reversalConfirmed(double t_s, double dq_nominal_rad_s) noexcept;
  void addSample(const Sample& s, ReversalWindowSums* sums) noexcept;

  std::vector<Sample> ring_;  // the last ring_.size() cycles, oldest at head_ once full
  std::size_t head_ = 0, count_ = 0;
  double tolerance_s_ = 0.0;               // a quarter cycle: cycle times compared with window edges
  int sign_ = 0;                           // sign of the last nonzero dq_nominal
  int direction_ = 0;                      // sign of the last |dq_nominal| > kVelocityFloorRadS (0: none yet)
  double moving_s_ = 0.0;                  // time of that cycle
  double crossing_s_ = 0.0;                // first cycle of the current sign
  double moving_before_crossing_s_ = 0.0;  // moving_s_ when that sign began
  double counted_through_s_ = 0.0;         // the last cycle summed (never twice)
  double window_end_s_ = 0.0;              // cycles up to this time are inside the current window
};

struct CycleScores {
  // Validation phases: the frozen model's torque (AdaptiveController::modelTorque along
  // the nominal) against the command, per phase and joint, as they are and both through
  // estimator.filter (*_lowpass_*).
  double validation_error_sq_sum[kMaxPhases][kJoints] = {};
  double validation_command_sq_sum[kMaxPhases][kJoints] = {};
  double validation_error_lowpass_sq_sum[kMaxPhases][kJoints] = {};
  double validation_command_lowpass_sq_sum[kMaxPhases][kJoints] = {};
  std::uint64_t validation_samples[kMaxPhases] = {};
  // The unfiltered sums within ±0.1 s of each reversal of the nominal (ReversalWindow).
  ReversalWindowSums reversal_window[kMaxPhases][kJoints] = {};
  bool validation_model_missing = false;  // a model the queue dropped: validation not scored
  // The true contact (where the plant knows its external force).
  double true_force_peak_n = 0.0;
  double collision_onset_s[CycleStats::kMaxCollisionEvents] = {};  // NaN: no true contact then
  // Detection headroom, [0] nominal and [1] where the thresholds are raised.
  double quiet_max_joint_nm[2][kJoints] = {};
  double quiet_max_cartesian_n[2] = {};
  std::uint64_t records = 0;
};

class CycleScorer {
 public:
  // Designs the validation low-pass (estimator.filter at run.rate_hz); false with a message.
  bool configure(const Config& config, std::string* error);
  // One cycle, in order. The first record of a validation phase that arrives takes that
  // phase's model from `models` (by its tag, ParamsRecord::validation_phase).
  void add(const CycleScoreRecord& record, SpscQueue<ParamsRecord>& models) noexcept;
  const CycleScores& scores() const { return scores_; }

 private:
  void takeModel(int phase, SpscQueue<ParamsRecord>& models) noexcept;
  void addValidation(const CycleScoreRecord& r) noexcept;
  void addTruth(const CycleScoreRecord& r) noexcept;
  void addDetection(const CycleScoreRecord& r) noexcept;

  CycleScores scores_;
  AdaptiveController model_;  // the frozen model of the current validation phase (its settings: controller.*)
  int model_phase_ = -1;    // the validation phase model_ belongs to
  int missing_phase_ = -1;  // a validation phase whose model never came
  SosFilter error_filter_[kJoints];
  SosFilter command_filter_[kJoints];
  ReversalWindow reversal_window_[kJoints];
  int validation_phase_ = -1;
  bool truth_contact_ = false;
  double truth_onset_s_ = 0.0;
};

// The force a force estimate is scored against (estimator.reference): the simulated truth
// projected by (3-6), the sensor, or zero.
Vec3 referenceForce(const Config& config, const double q[kJoints], const double f_true_n[3],
                    const double f_sensor_n[3]) noexcept;
// The truth projected by (3-6) at q (NaN where the truth is).
Vec3 projectedTruth(const Config& config, const double q[kJoints], const double f_true_n[3]) noexcept;

void completeEstimateRecord(const Config& config, EstimateRecord* record) noexcept;
void completeComplianceRecord(const Config& config, ComplianceRecord* record) noexcept;
void completeControlRecord(const Config& config, ControlRecord* record) noexcept;

}  // namespace armd
