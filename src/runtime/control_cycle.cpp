#include "armd/runtime/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armd/core/drive_conversion.hpp"

namespace armd {

namespace {

// The dither's cap: kDitherCommandCapFraction of each drive's torque limit [N m].
Vec2 ditherCapNm(const ArmSettings& arm) {
  Vec2 cap_nm;
  for (int i = 0; i < kJoints; ++i) {
    const DriveConstants& d = arm.drive[i];
    cap_nm[i] = kDitherCommandCapFraction * d.output_limit_v * d.km_nm_per_a * d.gear * d.command_a_per_v;
  }
  return cap_nm;
}

}  // namespace

ControlCycle::ControlCycle(const Config& config, Hal& hal, SpscQueue<ControlRecord>& control_log,
                           SpscQueue<ParamsRecord>& params_log)
    : config_(config),
      hal_(hal),
      control_log_(control_log),
      params_log_(params_log),
      adaptive_law_(controller_),
      comply_law_(controller_, config.collision.comply_damping_nm_s_rad),
      dither_(controller_, ditherCapNm(config.arm)),
      unwrap_{CounterUnwrapper(config.arm.counter_bits), CounterUnwrapper(config.arm.counter_bits)} {}

bool ControlCycle::configure(std::string* error) {
  if (!controller_.configure(config_.controller)) {
    *error = "controller settings rejected (gains must be positive, RBF lattice must fit)";
    return false;
  }
  controller_.setAHat(config_.initial_a_hat);
  estimator_.configure(config_.state);
  trajectory_.configure(config_.plan);
  if (!configureEstimators(error)) return false;
  configureStreams();
  configureRetrain();
  if (config_.compliance.enabled && !admittance_.configure(config_.compliance.admittance)) {
    *error = "compliance: admittance settings rejected";
    return false;
  }
  if (!configureCollision(error)) return false;
  // In virtual time a reaction's hold ends the run when the plan would have ended.
  planned_end_s_ = plannedDuration(config_.plan, config_.arm.home_position_rad);
  sample_deadlines_.configure(deadlineLimits(config_.realtime));
  recorder_.configure(static_cast<std::size_t>(std::ceil(kFlightRecorderS * config_.run.rate_hz)));
  return true;
}

// Both force estimators and their post-processing; the validation low-pass checked too.
bool ControlCycle::configureEstimators(std::string* error) {
  const double rate = config_.run.rate_hz;
  const EstimatorSettings& est = config_.estimator;
  if (est.enabled) {
    if (!residual_.configure(est.filter, rate, est.reversal_hold)) {
      *error = "estimator.filter: no elliptic filter with these numbers at run.rate_hz (or estimator.reversal_hold "
               "out of range)";
      return false;
    }
    MomentumObserverSettings momentum = est.momentum;
    momentum.velocity_smoothing = config_.state.velocity_smoothing;  // align_torque matches the dq it is given
    if (!momentum_.configure(momentum, rate, est.reversal_hold)) {
      *error = "estimator.momentum: gain or velocity cut-off out of range for run.rate_hz";
      return false;
    }
    post_main_.configure(est.post, rate);
    post_shadow_.configure(est.post, rate);
    score_every_ = static_cast<std::uint64_t>(std::llround(rate / est.score_rate_hz));
    if (score_every_ < 1) score_every_ = 1;
  }
  SosCoefficients validation_lowpass;  // the scorer's (CycleScorer); checked here before motion
  if (!designEllipticLowpass(est.filter, rate, &validation_lowpass)) {
    *error = "estimator.filter: no elliptic filter with these numbers at run.rate_hz";
    return false;
  }
  return true;
}

// How often each stream is fed, and the saturation monitors' windows, in cycles.
void ControlCycle::configureStreams() {
  const double rate = config_.run.rate_hz;
  validation_phase_ = -1;
  log_every_ = static_cast<std::uint64_t>(std::llround(rate / config_.run.control_log_rate_hz));
  if (log_every_ < 1) log_every_ = 1;
  // The logger's anti-aliasing filter (ControlDecimator) needs every cycle.
  log_every_cycle_ = log_every_ > 1 && config_.run.control_log_decimation == ControlLogDecimation::kFiltered;
  params_every_ = static_cast<std::uint64_t>(std::llround(rate * config_.run.params_log_period_s));
  if (params_every_ < 1) params_every_ = 1;
  max_saturated_cycles_ = static_cast<std::uint64_t>(std::ceil(config_.safety.max_saturated_s * rate));
  const auto window_cycles = static_cast<std::uint64_t>(std::llround(config_.safety.saturation_window_s * rate));
  const auto max_window_cycles = static_cast<std::uint64_t>(
      std::ceil(config_.safety.max_saturated_fraction * static_cast<double>(window_cycles)));
  for (SaturationMonitor& m : saturation_) m.configure(max_saturated_cycles_, window_cycles, max_window_cycles);
  compliance_every_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(rate / 100.0)));
  path_every_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(rate / 200.0)));
}

// The training phase retrain runs, and its excursion about its start (retrainFits).
void ControlCycle::configureRetrain() {
  training_phase_ = planTrainingPhase(config_.plan);
  if (training_phase_ < 0) return;
  PhaseSpec p = config_.plan.phases[training_phase_];
  p.origin_rad.setZero();
  retrain_offset_min_ = retrain_offset_max_ = Vec2::Zero();
  const double span = std::min(p.duration_s, 1200.0);
  for (double t = 0.0; t <= span; t += 0.005) {
    const Vec2 q = sampleSinusoids(p, t).q;
    retrain_offset_min_ = retrain_offset_min_.cwiseMin(q);
    retrain_offset_max_ = retrain_offset_max_.cwiseMax(q);
  }
}

// The detection path: its own, faster observer, never held (issue 19), and the detector.
bool ControlCycle::configureCollision(std::string* error) {
  const CollisionConfig& collision = config_.collision;
  if (!collision.detection.enabled) return true;
  MomentumObserverSettings detect = config_.estimator.momentum;  // its friction and filters ...
  detect.gain_per_s.setConstant(collision.observer_gain_per_s);  // ... its own, faster gain
  detect.velocity_cutoff_hz = collision.observer_velocity_cutoff_hz;
  detect.reversal_hold = false;
  detect.velocity_smoothing = config_.state.velocity_smoothing;
  if (!detect_observer_.configure(detect, config_.run.rate_hz)) {
    *error = "collision.observer_gain_per_s: out of range for run.rate_hz";
    return false;
  }
  if (!collision_.configure(collision.detection, config_.run.rate_hz)) {
    *error = "collision: thresholds must be positive and the collision thresholds not below the contact ones";
    return false;
  }
  return true;
}

void ControlCycle::start() noexcept {
  first_sample_ = true;
  last_nominal_ = DesiredState{};
  last_nominal_.q = config_.arm.home_position_rad;
  modes_.reset();
  validation_phase_ = -1;
  t_s_ = 0.0;
  estimator_.reset(config_.arm.home_position_rad);
  trajectory_.start(0.0, config_.arm.home_position_rad);
  stats_ = CycleStats{};
  sample_deadlines_.reset();
  recorder_.clear();
  steps_ = 0;
  collision_.reset();
  tau_detect_.setZero();
  f_detect_.setZero();
  gated_ = false;
  gate_last_contact_s_ = -1e300;
  path_head_ = path_count_ = 0;
  for (int i = 0; i < kJoints; ++i) {
    // A joint whose friction follows the path (an identified presliding distance, possibly
    // from the loaded model) needs no reversal hold and no raised reversal threshold: its
    // model turns with the joint (the dither leaves it out too, AdaptiveController).
    const bool follows_path = controller_.hinge(i).followsPath();
    residual_.setHoldJoint(i, !follows_path);
    momentum_.setHoldJoint(i, !follows_path);
    collision_.setReversalModelled(i, follows_path);
    saturation_[i].reset();
    stats_.train_dq_d_min[i] = std::numeric_limits<double>::infinity();
    stats_.train_dq_d_max[i] = -std::numeric_limits<double>::infinity();
  }
  recordParams();
}

CycleStatus ControlCycle::fault(std::uint32_t flag, int joint, const char* what, int err,
                                CycleStatus status) noexcept {
  stats_.faults |= flag;
  if (flight_) flight_->fault_flags |= flag;
  stats_.fault_joint = joint;
  stats_.fault_what = what;
  stats_.fault_errno = err;
  modes_.fault();
  safeStop();
  return status;
}

void ControlCycle::safeStop() noexcept { hal_.writeZero(); }

// After an interval 25 % off the period (a late wake-up) and for three cycles after it,
// the smoothed velocity carries the long or short interval and its rawAcceleration() reads
// the arm's own motion, or a single count over a short interval, as a glitch. There the
// raw velocities of the last two intervals h1, h2 are compared instead, (h1 + h2) / 2
// apart, with one count of quantisation on each (issue 30). At a steady period this never
// applies.
bool ControlCycle::plausibleAcrossIrregularIntervals(int i, double q_rad, double dt_s) const noexcept {
  if (cycles_since_irregular_ > 3) return false;
  const double h1 = last_dt_s_[i];
  const double count_rad = config_.arm.drive[i].radPerCount();
  const double accel = ((q_rad - estimator_.q()[i]) / dt_s - last_raw_velocity_rad_s_[i]) / (0.5 * (h1 + dt_s));
  const double quantisation = (count_rad / h1 + count_rad / dt_s) / (0.5 * (h1 + dt_s));
  return std::abs(accel) <= config_.state.glitch_accel_limit_rad_s2 + quantisation;
}

CycleStatus ControlCycle::readJoints(const RawInputs& in, Vec2* q, Vec2* dt) noexcept {
  if (first_sample_) {
    // The first reading defines counter zero at arm.home_position_rad.
    for (int i = 0; i < kJoints; ++i) unwrap_[i].reset(in.counter[i]);
    last_sample_time_ = in.sample_time_s;
    start_time_s_ = in.sample_time_s[0];
    *q = config_.arm.home_position_rad;
    dt->setConstant(1.0 / config_.run.rate_hz);
    last_dt_s_ = *dt;
    last_raw_velocity_rad_s_.setZero();
    cycles_since_irregular_ = 1000;
    first_sample_ = false;
    return CycleStatus::kRunning;
  }
  for (int i = 0; i < kJoints; ++i) {
    (*dt)[i] = in.sample_time_s[i] - last_sample_time_[i];  // each joint's own dt
    if (flight_) flight_->dt_s[i] = (*dt)[i];
    if (!((*dt)[i] > 0.0)) {
      return fault(kFaultClock, i, "sample time did not advance", 0, CycleStatus::kHardwareFault);
    }
  }
  // A sample interval beyond one period is lateness on the sample clock (a stalled read or
  // an overrun, in virtual time as on the rig): under the deadline policy, and never
  // integrated as one long step -- a stop zeroes the outputs before anything uses it.
  const double period_s = 1.0 / config_.run.rate_hz;
  const double max_dt_s = dt->maxCoeff();
  const double lateness_s = max_dt_s - period_s;
  const std::uint64_t skipped =  // sample instants with no sample between the two
      max_dt_s > 1.5 * period_s ? static_cast<std::uint64_t>(std::llround(max_dt_s / period_s)) - 1 : 0;
  const DeadlineVerdict verdict = sample_deadlines_.check(lateness_s, skipped);
  if (verdict == DeadlineVerdict::kStopHardLimit) {
    return fault(kFaultDeadline, -1,
                 "sample interval beyond one period plus realtime.hard_limit_us (stalled read or overrun)", 0,
                 CycleStatus::kSafetyStop);
  }
  if (verdict == DeadlineVerdict::kStopConsecutive) {
    return fault(kFaultDeadline, -1, "late samples in a row reached realtime.max_consecutive_misses", 0,
                 CycleStatus::kSafetyStop);
  }
  const bool irregular =
      std::abs(dt->maxCoeff() - period_s) > 0.25 * period_s || std::abs(dt->minCoeff() - period_s) > 0.25 * period_s;
  cycles_since_irregular_ = irregular ? 0 : std::min(cycles_since_irregular_ + 1, 1000);
  for (int i = 0; i < kJoints; ++i) {
    const DriveConstants& drive = config_.arm.drive[i];
    // Glitch rejection (SPEC 5): an implausible acceleration makes us read the counter again.
    std::uint32_t raw = in.counter[i];
    for (int attempt = 0;; ++attempt) {
      CounterUnwrapper trial = unwrap_[i];
      const double qi = config_.arm.home_position_rad[i] + countsToRad(drive, trial.update(raw));
      const double accel = estimator_.rawAcceleration(i, qi, (*dt)[i]);
      const bool plausible = std::abs(accel) <= config_.state.glitch_accel_limit_rad_s2 ||
                             plausibleAcrossIrregularIntervals(i, qi, (*dt)[i]);
      if (plausible || attempt >= config_.state.glitch_max_rereads) {
        // A jump that survives every re-read: lost counts, a loose connector or a real hit.
        // A fault unless state_estimation.glitch_response is motion (the old rig's choice).
        if (!plausible && !config_.state.glitch_is_motion) {
          return fault(kFaultEncoderJump, i, "encoder jump survived every re-read (state_estimation.glitch_response)", 0,
                       CycleStatus::kSafetyStop);
        }
        if (!plausible) ++stats_.encoder_glitches_kept;
        unwrap_[i] = trial;
        (*q)[i] = qi;
        break;
      }
      ++stats_.encoder_rereads;
      const HalResult r = hal_.rereadCounter(i, raw);
      if (!r.ok) {
        return fault(kFaultHalRead, i, r.what, r.error_number, CycleStatus::kHardwareFault);
      }
    }
  }
  for (int i = 0; i < kJoints; ++i) last_raw_velocity_rad_s_[i] = ((*q)[i] - estimator_.q()[i]) / (*dt)[i];
  last_dt_s_ = *dt;
  last_sample_time_ = in.sample_time_s;
  return CycleStatus::kRunning;
}

CycleStatus ControlCycle::step() noexcept {
  flight_ = &recorder_.beginCycle(steps_++);
  score_ = CycleScoreRecord{};
  score_.validation_phase = -1;
  score_.new_event = -1;
  const CycleStatus status = stepOnce();
  if (score_log_) score_log_->tryPush(score_);  // whatever stages ran, a stop's cycle too
  flight_ = nullptr;
  return status;
}

void ControlCycle::noteTiming(double wakeup_latency_us, double compute_us, bool deadline_stop) noexcept {
  if (recorder_.total() == 0) return;
  FlightRecord& rec = recorder_.latest();
  rec.wakeup_latency_us = wakeup_latency_us;
  rec.compute_us = compute_us;
  if (deadline_stop) {
    rec.fault_flags |= kFaultDeadline;
    stats_.faults |= kFaultDeadline;
  }
}

// One cycle as its stages: read -> state -> force estimation (with collision detection,
// which may start a reaction) -> control -> safety -> write -> record. Force estimation
// comes before control because the admittance loop and the reflexes act on this cycle's
// estimate. Each stage returns kRunning or how the run ends; a stop zeroes the outputs.
CycleStatus ControlCycle::stepOnce() noexcept {
  CycleFrame f;
  CycleStatus status = readInputs(&f);
  if (status == CycleStatus::kRunning) status = estimateState(&f);
  if (status == CycleStatus::kRunning) status = followPlan(&f);
  if (status == CycleStatus::kRunning) status = estimateForces(&f);
  if (status == CycleStatus::kRunning) control(&f);
  if (status == CycleStatus::kRunning) status = checkSafety(&f);
  if (status == CycleStatus::kRunning) status = writeOutputs(&f);
  if (status == CycleStatus::kRunning) recordCycle(f);
  return status;
}

// Read: the HAL's inputs, the joint angles (unwrapped, glitch-checked) and the motor
// currents' torque (2-45).
CycleStatus ControlCycle::readInputs(CycleFrame* f) noexcept {
  FlightRecord& rec = *flight_;
  RawInputs& in = f->in;
  const HalResult r = hal_.read(in);
  if (!r.ok) return fault(kFaultHalRead, -1, r.what, r.error_number, CycleStatus::kHardwareFault);
  for (int i = 0; i < kJoints; ++i) {
    rec.counter_raw[i] = in.counter[i];
    rec.monitor_v[i] = in.monitor_volts[i];
    rec.sample_time_s[i] = in.sample_time_s[i];
  }
  rec.t_s = first_sample_ ? 0.0 : in.sample_time_s[0] - start_time_s_;
  if (!first_sample_) t_s_ = rec.t_s;  // a stop in this cycle is reported at this sample's time
  score_.t_s = t_s_;

  const CycleStatus joints = readJoints(in, &f->q_read, &state_.joints.dt_s);
  if (joints != CycleStatus::kRunning) return joints;
  for (int i = 0; i < kJoints; ++i) {
    if (!std::isfinite(in.monitor_volts[i])) {
      return fault(kFaultNonFinite, i, "current monitor reading is not finite", 0, CycleStatus::kSafetyStop);
    }
    state_.tau_measured_nm[i] = monitorVoltsToTorque(config_.arm.drive[i], in.monitor_volts[i]);  // (2-45)
  }
  return CycleStatus::kRunning;
}

// State: the joint state estimate (velocity, acceleration) and the soft limits.
CycleStatus ControlCycle::estimateState(CycleFrame* f) noexcept {
  FlightRecord& rec = *flight_;
  estimator_.update(f->q_read, state_.joints.dt_s);
  t_s_ = f->in.sample_time_s[0] - start_time_s_;
  state_.t_s = t_s_;
  state_.joints.q = estimator_.q();
  state_.joints.dq = estimator_.dq();
  state_.ddq_raw = estimator_.ddqRaw();
  state_.angles = JointAngles(state_.joints.q);
  controller_.advanceFrictionState(state_.joints.q);  // the estimators' friction path state (presliding)
  state_.jacobian = translationalJacobian(config_.arm.links, state_.angles);  // (3-2)
  score_.t_s = t_s_;
  for (int i = 0; i < kJoints; ++i) {
    rec.dt_s[i] = state_.joints.dt_s[i];
    rec.q[i] = state_.joints.q[i];
    rec.dq[i] = state_.joints.dq[i];
    rec.tau_measured_nm[i] = state_.tau_measured_nm[i];
  }
  for (int i = 0; i < kJoints; ++i) {
    if (std::abs(f->q_read[i]) >= config_.arm.soft_limit_rad[i]) {
      return fault(kFaultSoftLimit, i, "joint reached its soft limit", 0, CycleStatus::kSafetyStop);
    }
  }
  return CycleStatus::kRunning;
}

// The plan at this instant; the end of the plan, a stop request or the time limit finish
// the run (in virtual time also the hold after a reaction, at the plan's planned end).
CycleStatus ControlCycle::followPlan(CycleFrame* f) noexcept {
  f->traj = trajectory_.sample(t_s_);
  const bool timed_out = (config_.run.max_duration_s > 0.0 && t_s_ >= config_.run.max_duration_s) ||
                         (!config_.realtime_clock && modes_.reactionHolds() && t_s_ >= planned_end_s_);
  if (f->traj.phase == -1 || modes_.stopRequested() || timed_out) {
    modes_.finished();
    safeStop();
    return CycleStatus::kFinished;
  }
  followModes(f->traj);
  return CycleStatus::kRunning;
}

// Force estimation: the FTS chain, both estimators, then collision detection, whose
// reaction replaces the plan's motion from this cycle on.
CycleStatus ControlCycle::estimateForces(CycleFrame* f) noexcept {
  if (config_.fts.enabled && (!f->in.fts_valid || !f->in.fts_raw.force_n.allFinite())) {
    return fault(kFaultSensor, -1, "force/torque sensor gave no valid reading", 0, CycleStatus::kHardwareFault);
  }
  if (!estimateForce(*f, f->traj.desired)) {
    return fault(kFaultEstimate, -1, "force estimate is not finite", 0, CycleStatus::kSafetyStop);
  }
  if (detectCollision(*f, f->traj.desired)) f->traj = trajectory_.sample(t_s_);  // the reaction's motion
  if (modes_.complying()) checkComplyBounds();
  phase_ = f->traj.phase;
  const PhaseSpec& phase = *f->traj.spec;
  const bool adapts = phase.adapts() && modes_.followsPhaseMode();
  f->reference.adapt = adapts && !gated_;  // frozen while a contact is detected (issue 19)
  if (adapts && gated_) ++stats_.gated_cycles;
  f->reference.gains = modes_.followsPhaseMode() ? phase.mode : ControlMode::kTest;
  if (!trajectory_.overrideActive() && stats_.cycles % path_every_ == 0) {  // for a retreat
    path_[path_head_] = f->traj.desired.q;
    path_head_ = (path_head_ + 1) % kPathHistory;
    path_count_ = std::min(path_count_ + 1, kPathHistory);
  }
  if (estimate_log_ && config_.estimator.enabled && !f->reference.adapt && phase.type != PhaseType::kMoveTo &&
      stats_.cycles % score_every_ == 0) {
    streamEstimate();
  }
  return CycleStatus::kRunning;
}

void ControlCycle::streamEstimate() noexcept {
  EstimateRecord er{};
  er.t_s = t_s_;
  for (int i = 0; i < kJoints; ++i) er.q[i] = state_.joints.q[i];
  for (int k = 0; k < 3; ++k) {
    er.f_sensor_n[k] = state_.f_sensor_n[k];
    er.f_true_n[k] = state_.f_true_n[k];
    er.f_main_n[k] = state_.f_main_n[k];
    er.f_shadow_n[k] = state_.f_shadow_n[k];
  }
  estimate_log_->tryPush(er);
}

// Control: the admittance loop (outside training) modifies the reference, the mode's law
// turns it into a command (the adaptive law (2-48), or comply's model-only torque), then a
// test hold's dither modifies the command.
void ControlCycle::control(CycleFrame* f) noexcept {
  Reference& reference = f->reference;
  reference.desired = f->traj.desired;
  reference.nominal = f->traj.desired;
  if (config_.compliance.enabled) {  // the inner controller tracks the modified trajectory (Figure 5.1)
    const Vec3& force = config_.compliance.source == ComplianceSource::kSensor ? state_.f_sensor_n : state_.f_main_n;
    const bool active = reference.gains == ControlMode::kTest;  // never while training
    admittance_out_ = admittance_.update(f->traj.desired, force, active, state_.joints.dt_s[0]);
    reference.desired = admittance_out_.desired;
    if (compliance_log_ && admittance_.engaged() && stats_.cycles % compliance_every_ == 0) {
      streamCompliance(f->traj.desired, active);
    }
  }
  if (modes_.complying()) {  // collision.reaction comply: no position loop, the arm is where it is
    reference.desired = DesiredState{};
    reference.desired.q = state_.joints.q;
  }
  ControlLaw& law = modes_.complying() ? static_cast<ControlLaw&>(comply_law_) : adaptive_law_;
  f->out = law.update(state_, reference);
  if (dithered(*f)) {
    if (dither_.apply(t_s_, &f->out)) ++stats_.dither_capped_cycles;  // only the dither gives way
    ++stats_.dither_cycles;
  }
  FlightRecord& rec = *flight_;
  rec.phase = phase_;
  rec.adapting = reference.adapt ? 1 : 0;
  rec.test_mode = reference.gains == ControlMode::kTest ? 1 : 0;
  for (int i = 0; i < kJoints; ++i) {
    rec.q_d[i] = reference.desired.q[i];
    rec.dq_d[i] = reference.desired.dq[i];
    rec.e[i] = f->out.e[i];
    rec.tau_cmd_nm[i] = f->out.torque_nm[i];
  }
  // As control.csv: NaN for an estimator that is off (docs/log_formats.md).
  const bool est = config_.estimator.enabled;
  const bool shadow = est && config_.estimator.shadow != EstimatorKind::kNone;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 3; ++k) {
    rec.f_main_n[k] = est ? state_.f_main_n[k] : nan;
    rec.f_shadow_n[k] = shadow ? state_.f_shadow_n[k] : nan;
  }
  last_nominal_ = f->traj.desired;
  last_adapting_ = reference.adapt;
  last_test_mode_ = reference.gains == ControlMode::kTest;
  last_e_ = f->out.e;
}

// The dither (controller.dither) serves the estimators in a planned test hold: never in
// training, in an operator hold or retrain (an override), or without an estimator, and not
// where every joint's hinge terms follow the path (it leaves those joints out, so nothing
// would be dithered: summary.json's dither.cycles stays 0).
bool ControlCycle::dithered(const CycleFrame& f) const noexcept {
  const DitherSettings& dither = config_.controller.dither;
  const PhaseSpec& phase = *f.traj.spec;
  const bool dithered_phase = phase.type == PhaseType::kHold || (dither.moving && phase.type == PhaseType::kSinusoids);
  const bool some_joint_dithers = !(controller_.hinge(0).followsPath() && controller_.hinge(1).followsPath());
  return dithered_phase && f.reference.gains == ControlMode::kTest && !f.reference.adapt && config_.estimator.enabled &&
         !trajectory_.overrideActive() && (dither.amplitude_nm.maxCoeff() > 0.0 || dither.hinge_fraction > 0.0) &&
         some_joint_dithers;
}

void ControlCycle::streamCompliance(const DesiredState& nominal, bool active) noexcept {
  ComplianceRecord cr{};
  cr.t_s = t_s_;
  cr.active = active ? 1 : 0;
  for (int i = 0; i < kJoints; ++i) {
    cr.q[i] = state_.joints.q[i];
    cr.q_nominal[i] = nominal.q[i];
  }
  for (int k = 0; k < 3; ++k) {
    cr.f_sensor_n[k] = state_.f_sensor_n[k];
    cr.f_used_n[k] = admittance_out_.force_used_n[k];
    cr.f_true_n[k] = state_.f_true_n[k];
  }
  compliance_log_->tryPush(cr);
}

// Safety: a finite command, the tracking-error limit, the output clamp (volts) and the
// saturation monitors.
CycleStatus ControlCycle::checkSafety(CycleFrame* f) noexcept {
  const ControlOutput& out = f->out;
  f->clamped = false;
  for (int i = 0; i < kJoints; ++i) {
    if (!std::isfinite(out.torque_nm[i]) || !std::isfinite(out.s[i])) {
      return fault(kFaultNonFinite, i, "commanded torque is not finite", 0, CycleStatus::kSafetyStop);
    }
    if (std::abs(out.e[i]) > config_.safety.max_tracking_error_rad) {
      return fault(kFaultTrackingError, i, "tracking error beyond safety.max_tracking_error_rad", 0,
                   CycleStatus::kSafetyStop);
    }
    const CommandVolts cv = torqueToVolts(config_.arm.drive[i], out.torque_nm[i]);
    f->volts[i] = cv.volts;
    f->clamped = f->clamped || cv.clamped;
    // Saturated without a break, or at one limit in a share of a sliding window (a clipped
    // oscillation never saturates for long at a time): SaturationMonitor.
    const SaturationVerdict sat = saturation_[i].update(cv.clamped, out.torque_nm[i] >= 0.0);
    if (sat == SaturationVerdict::kStopRun) {
      return fault(kFaultSaturation, i, "output at its limit for safety.max_saturated_s (stuck encoder or blocked joint?)",
                   0, CycleStatus::kSafetyStop);
    }
    if (sat == SaturationVerdict::kStopWindow) {
      return fault(kFaultSaturation, i,
                   "output at the same limit in safety.max_saturated_fraction of safety.saturation_window_s (a "
                   "clipped oscillation or dither on a blocked joint?)",
                   0, CycleStatus::kSafetyStop);
    }
  }
  return CycleStatus::kRunning;
}

// Write: the command to the HAL.
CycleStatus ControlCycle::writeOutputs(CycleFrame* f) noexcept {
  FlightRecord& rec = *flight_;
  rec.command_v[0] = f->volts[0];
  rec.command_v[1] = f->volts[1];
  rec.clamped = f->clamped ? 1 : 0;
  const HalResult w = hal_.write(f->volts);
  if (!w.ok) return fault(kFaultHalWrite, -1, w.what, w.error_number, CycleStatus::kHardwareFault);
  rec.output_written = 1;
  return CycleStatus::kRunning;
}

// Record: the cycle's statistics, what the scorers need, control.csv and params.csv rows.
void ControlCycle::recordCycle(const CycleFrame& f) noexcept {
  const ControlOutput& out = f.out;
  ++stats_.cycles;
  if (f.clamped) ++stats_.clamped_cycles;
  for (int i = 0; i < kJoints; ++i) {
    stats_.tracking_sq_sum[i] += out.e[i] * out.e[i];
    stats_.tracking_max[i] = std::max(stats_.tracking_max[i], std::abs(out.e[i]));
    if (f.reference.adapt) {
      stats_.train_dq_d_min[i] = std::min(stats_.train_dq_d_min[i], f.traj.desired.dq[i]);
      stats_.train_dq_d_max[i] = std::max(stats_.train_dq_d_max[i], f.traj.desired.dq[i]);
    }
  }
  ++stats_.tracking_samples;
  if (f.reference.adapt) ++stats_.adapting_cycles;
  const PhaseSpec& phase = *f.traj.spec;
  if (phase.validate && phase_ >= 0 && phase_ < kMaxPhases && modes_.onPlan() && !trajectory_.overrideActive()) {
    // The frozen model is scored along the nominal on the logger side (CycleScorer).
    if (validation_phase_ != phase_) {
      validation_phase_ = phase_;
      if (score_models_) {
        ParamsRecord model = paramsSnapshot();
        model.validation_phase = phase_;
        score_models_->tryPush(model);  // never full: one per validation phase (kMaxPhases), see setScoreLog
      }
    }
    score_.validation_phase = phase_;
    for (int i = 0; i < kJoints; ++i) {
      score_.q_nominal[i] = f.traj.desired.q[i];
      score_.dq_nominal[i] = f.traj.desired.dq[i];
      score_.ddq_nominal[i] = f.traj.desired.ddq[i];
      score_.tau_cmd_nm[i] = out.torque_nm[i];
    }
  }
  // Rows at whole multiples of their period of run time: cycle n samples at (n - 1) / rate.
  const bool log_row = (stats_.cycles - 1) % log_every_ == 0;
  if (log_row || log_every_cycle_) {
    record(f.reference.desired, f.traj.desired, out, f.volts, state_.tau_measured_nm, f.reference.adapt, log_row);
  }
  if (stats_.cycles > 1 && (stats_.cycles - 1) % params_every_ == 0) recordParams();  // t = 0: start()'s row
}

bool ControlCycle::estimateForce(const CycleFrame& f, const DesiredState& desired) noexcept {
  const EstimatorSettings& est = config_.estimator;
  const Mat32& j = state_.jacobian;
  if (config_.fts.enabled && f.in.fts_valid) {
    state_.f_sensor_n = processFts(config_.fts.processing, f.in.fts_raw, state_.angles, j).projected_n;
  }
  // The truth where the plant knows it (NaN on the rig): recorded for the scorers, which
  // project it (src/scoring); the cycle never acts on it.
  if (!hal_.trueExternalForce(state_.f_true_n)) state_.f_true_n.setConstant(std::numeric_limits<double>::quiet_NaN());
  if (!est.enabled) return true;

  const LearnedModel model{&controller_};
  // The JR3 calibration (issue 28 item 6): the model is in the controller's units, so its
  // residual is J^T f / (Km / Km_c); k = estimator.torque_scale (1 uncalibrated) undoes it
  // before the pseudo-inverse, for the estimates, the compliance loop and detection alike.
  const Vec2& k = est.torque_scale;
  tau_residual_ = k.cwiseProduct(residual_.update(model, state_.angles, state_.joints.dq, state_.ddq_raw,
                                                  state_.tau_measured_nm, desired.dq, desired.ddq));
  for (int i = 0; i < kJoints; ++i) {
    if (residual_.released(i)) momentum_.releaseHold(i);  // a real force arrived in the reversal window
  }
  tau_momentum_ = k.cwiseProduct(momentum_.update(model, state_.angles, state_.joints.dq, state_.tau_measured_nm,
                                                  state_.joints.dt_s, desired.dq, desired.ddq));
  auto pick = [&](EstimatorKind kind) { return kind == EstimatorKind::kResidual ? tau_residual_ : tau_momentum_; };
  stages_main_ = post_main_.update(pick(est.main), desired.dq, j);
  state_.f_main_n = stages_main_.force_n;
  if (est.shadow != EstimatorKind::kNone) {
    stages_shadow_ = post_shadow_.update(pick(est.shadow), desired.dq, j);
    state_.f_shadow_n = stages_shadow_.force_n;
  }
  if (stages_main_.damped) ++stats_.pinv_damped_cycles;
  return state_.f_main_n.allFinite() && state_.f_shadow_n.allFinite();
}

bool ControlCycle::detectCollision(const CycleFrame& f, const DesiredState& nominal) noexcept {
  // The true contact (latency's onset, the peak) is the scorer's, from this record.
  score_.has_truth = 1;
  for (int k = 0; k < 3; ++k) score_.f_true_n[k] = state_.f_true_n[k];
  const CollisionConfig& cc = config_.collision;
  if (cc.gate == ContactGate::kSensor && config_.fts.enabled && state_.f_sensor_n.norm() > cc.gate_sensor_n) {
    gate_last_contact_s_ = t_s_;
  }
  gated_ = cc.gate != ContactGate::kOff && t_s_ - gate_last_contact_s_ < cc.gate_holdoff_s;
  if (!cc.detection.enabled) return false;

  // The detection path: its own observer, never held, and its force by (3-5).
  const LearnedModel model{&controller_};
  const EstimatorSettings& est = config_.estimator;
  tau_detect_ = est.torque_scale.cwiseProduct(detect_observer_.update(model, state_.angles, state_.joints.dq,
                                                                      state_.tau_measured_nm, state_.joints.dt_s,
                                                                      nominal.dq, nominal.ddq));
  f_detect_ = transposePseudoInverse(state_.jacobian, est.post.pinv_min_singular_m, est.post.pinv_damping_m).value *
              tau_detect_;
  const CollisionUpdate u = collision_.update(t_s_, tau_detect_, f_detect_, nominal.dq, nominal.ddq);

  if (collision_.armed() && u.level == ContactLevel::kNone && !collision_.eventOpen()) {  // the headroom
    score_.detection_quiet = 1;
    for (int i = 0; i < kJoints; ++i) {
      score_.raised[i] = collision_.raised(i) ? 1 : 0;
      score_.tau_detect_nm[i] = tau_detect_[i];
    }
    score_.f_detect_norm_n = f_detect_.norm();
  }
  if (u.new_contact || u.new_collision) {
    const CollisionEvent& e = collision_.event();
    if (e.level == ContactLevel::kCollision) {
      ++stats_.collisions;
    } else {
      ++stats_.contacts;
    }
    if (stats_.collision_event_count < CycleStats::kMaxCollisionEvents) {
      score_.new_event = stats_.collision_event_count;  // its true onset: the scorer's
      stats_.collision_events[stats_.collision_event_count++] = e;
    } else {
      ++stats_.collision_events_dropped;
    }
    if (collision_log_) collision_log_->tryPush(e);
  } else if (collision_.eventOpen() && stats_.collision_event_count > 0) {
    CollisionEvent& last = stats_.collision_events[stats_.collision_event_count - 1];
    if (last.t_s == collision_.event().t_s) last.peak = collision_.event().peak;
  }
  if (u.level != ContactLevel::kNone && cc.gate == ContactGate::kEstimate) {
    gate_last_contact_s_ = t_s_;
    gated_ = true;
  }
  if (!u.new_collision || cc.reaction == CollisionReaction::kNone) return false;
  react(cc.reaction);
  return true;
}

Vec2 ControlCycle::retreatTarget(const Vec2& q) const noexcept {
  // Back along the nominal path: the newest recorded point at least the distance from q.
  const double distance = config_.collision.retreat_distance_rad;
  Vec2 target = q;
  for (int k = 1; k <= path_count_; ++k) {
    target = path_[(path_head_ - k + kPathHistory) % kPathHistory];
    if ((target - q).norm() >= distance) break;
  }
  return target;
}

void ControlCycle::react(CollisionReaction reaction) noexcept {
  // From where the arm is, not from the nominal ahead of it (which is in the obstacle).
  // A reflex brakes as hard as the plan may accelerate (safety.max_accel_rad_s2): every
  // millimetre further is pressed into the obstacle.
  DesiredState from;
  from.q = state_.joints.q;
  from.dq = state_.joints.dq;
  const double decel = config_.safety.max_accel_rad_s2;
  switch (reaction) {
    case CollisionReaction::kStop:
      trajectory_.startOverride(t_s_, from, decel, nullptr);
      break;
    case CollisionReaction::kRetreat: {
      PhaseSpec line;
      line.type = PhaseType::kLine;
      line.mode = ControlMode::kTest;
      line.accel_rad_s2 = config_.collision.retreat_accel_rad_s2;
      line.settle_s = 0.2;
      line.target_rad = retreatTarget(brakeEndPosition(from.q, from.dq, decel));
      trajectory_.startOverride(t_s_, from, decel, &line);
      break;
    }
    case CollisionReaction::kComply:
      comply_start_q_ = from.q;
      comply_start_s_ = t_s_;
      from.dq.setZero();
      trajectory_.startOverride(t_s_, from, decel, nullptr);  // the nominal rests; the output ignores it
      break;
    case CollisionReaction::kNone:
      return;
  }
  modes_.collision(reaction);  // adaptation off until retrain
}

// collision.comply's bounds: its tracking error is zero by construction, so the tracking
// stop cannot see an arm that sinks under a model error. Beyond max_drift_rad from where
// it began, or after max_time_s, the comply reaction ends as a stop reaction does: the
// measured motion braked to rest, then held there, latched until recover.
void ControlCycle::checkComplyBounds() noexcept {
  const CollisionConfig& cc = config_.collision;
  const double drift_rad = (state_.joints.q - comply_start_q_).cwiseAbs().maxCoeff();
  const char* why = drift_rad > cc.comply_max_drift_rad             ? "collision.comply.max_drift_rad"
                    : t_s_ - comply_start_s_ > cc.comply_max_time_s ? "collision.comply.max_time_s"
                                                                    : nullptr;
  if (why == nullptr) return;
  modes_.complyLimit(why);
  stats_.comply_end_reason = why;
  stats_.comply_end_t_s = t_s_;
  brakeMeasuredToHold();
}

void ControlCycle::brakeMeasuredToHold() noexcept {
  DesiredState from;
  from.q = state_.joints.q;
  from.dq = state_.joints.dq;
  trajectory_.startOverride(t_s_, from, config_.safety.brake_decel_rad_s2, nullptr);
}

void ControlCycle::record(const DesiredState& d, const DesiredState& nominal, const ControlOutput& out,
                          const Vec2& volts, const Vec2& tau_meas, bool adapting, bool log_row) noexcept {
  ControlRecord rec;
  rec.t_s = t_s_;
  rec.log_row = log_row ? 1 : 0;
  rec.phase = phase_;
  rec.adapting = adapting ? 1 : 0;
  Vec2 q_true;
  const bool has_truth = hal_.truePosition(q_true);
  for (int i = 0; i < kJoints; ++i) {
    rec.q_d[i] = d.q[i];
    rec.dq_d[i] = d.dq[i];
    rec.ddq_d[i] = d.ddq[i];
    rec.q[i] = state_.joints.q[i];
    rec.dq[i] = state_.joints.dq[i];
    rec.e[i] = out.e[i];
    rec.s[i] = out.s[i];
    rec.tau_cmd_nm[i] = out.torque_nm[i];
    rec.friction_hat_nm[i] = out.friction_nm[i];
    rec.command_v[i] = volts[i];
    rec.tau_measured_nm[i] = tau_meas[i];
    rec.q_true[i] = has_truth ? q_true[i] : std::numeric_limits<double>::quiet_NaN();
    const bool est = config_.estimator.enabled;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    rec.ddq_filtered[i] = est ? residual_.filteredAcceleration()[i] : nan;
    rec.tau_residual_raw_nm[i] = est ? residual_.rawResidual()[i] : nan;
    rec.tau_residual_nm[i] = est ? tau_residual_[i] : nan;
    rec.tau_momentum_nm[i] = est ? tau_momentum_[i] : nan;
    rec.tau_main_nm[i] = est ? stages_main_.averaged_nm[i] : nan;
    rec.q_nominal[i] = nominal.q[i];
  }
  // A part that is off leaves its columns NaN (docs/log_formats.md), not 0.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool est = config_.estimator.enabled;
  const bool shadow = est && config_.estimator.shadow != EstimatorKind::kNone;
  const bool compliance = config_.compliance.enabled, detection = config_.collision.detection.enabled;
  for (int k = 0; k < 3; ++k) {
    rec.f_main_n[k] = est ? state_.f_main_n[k] : nan;
    rec.f_shadow_n[k] = shadow ? state_.f_shadow_n[k] : nan;
    rec.f_reference_n[k] = nan;  // the logger's (completeControlRecord)
    rec.f_sensor_n[k] = config_.fts.enabled ? state_.f_sensor_n[k] : nan;
    rec.f_true_n[k] = state_.f_true_n[k];
    rec.deflection_m[k] = compliance ? admittance_out_.deflection_m[k] : nan;
    rec.f_compliance_n[k] = compliance ? admittance_out_.force_used_n[k] : nan;
    rec.f_detect_n[k] = detection ? f_detect_[k] : nan;
  }
  rec.tau_detect_nm[0] = detection ? tau_detect_[0] : nan;
  rec.tau_detect_nm[1] = detection ? tau_detect_[1] : nan;
  rec.contact_level = static_cast<std::int32_t>(collision_.level());
  for (int k = 0; k < kParams; ++k) rec.a_hat[k] = controller_.aHat()[k];
  control_log_.tryPush(rec);
}

bool ControlCycle::retrainFits(const Vec2& start) const noexcept {
  if (training_phase_ < 0) return false;
  for (int i = 0; i < kJoints; ++i) {
    const double limit = config_.arm.soft_limit_rad[i] - 0.02;
    if (std::abs(start[i] + retrain_offset_min_[i]) >= limit || std::abs(start[i] + retrain_offset_max_[i]) >= limit) {
      return false;
    }
  }
  return true;
}

CommandVerdict ControlCycle::applyCommand(OperatorCommand command) noexcept {
  const double decel = config_.safety.brake_decel_rad_s2;
  CommandContext context;
  context.plan_trains = training_phase_ >= 0;
  context.retrain_fits = retrainFits(brakeEndPosition(last_nominal_.q, last_nominal_.dq, decel));
  const CommandVerdict verdict = modes_.command(command, context);
  if (!verdict.admitted) return verdict;
  switch (verdict.action) {
    case ModeAction::kBrakeToHold:  // bounded deceleration, no jump, then hold there
      trajectory_.startOverride(t_s_, last_nominal_, decel, nullptr);
      break;
    case ModeAction::kStartRetrain: {
      PhaseSpec train = config_.plan.phases[training_phase_];
      train.has_origin = false;  // from where the brake stops
      trajectory_.startOverride(t_s_, last_nominal_, decel, &train);
      break;
    }
    case ModeAction::kSaveParams:
      recordParams(true);
      break;
    case ModeAction::kRecoverFromComply:  // from the model-only torque back to a position hold
      brakeMeasuredToHold();
      [[fallthrough]];
    case ModeAction::kRecover:
      collision_.recover();
      ++stats_.recoveries;
      break;
    case ModeAction::kEndRun:  // followPlan ends the run at the next step
    case ModeAction::kNone:
      break;
  }
  return verdict;
}

// The mode follows what the cycle saw: the plan's phase, an override at rest, detection
// armed again.
void ControlCycle::followModes(const TrajectorySample& traj) noexcept {
  if (traj.phase >= 0) modes_.followPlan(*traj.spec);
  if (traj.phase == kOverridePhase && traj.spec->type == PhaseType::kHold) modes_.overrideAtRest();
  if (collision_.armed()) modes_.detectionArmed();
}

void ControlCycle::fillStatus(StatusRecord* s) const noexcept {
  s->t_s = t_s_;
  s->phase = phase_;
  s->adapting = last_adapting_ ? 1 : 0;
  s->test_mode = last_test_mode_ ? 1 : 0;
  s->override_active = trajectory_.overrideActive() ? 1 : 0;
  for (int i = 0; i < kJoints; ++i) {
    s->q[i] = state_.joints.q[i];
    s->e[i] = last_e_[i];
    s->q_nominal[i] = last_nominal_.q[i];
    s->dq_nominal[i] = last_nominal_.dq[i];
  }
  for (int k = 0; k < kParams; ++k) s->a_hat[k] = controller_.aHat()[k];
  for (int k = 0; k < 3; ++k) {
    s->f_main_n[k] = state_.f_main_n[k];
    s->f_shadow_n[k] = state_.f_shadow_n[k];
    s->f_sensor_n[k] = config_.fts.enabled ? state_.f_sensor_n[k] : std::numeric_limits<double>::quiet_NaN();
    s->f_true_n[k] = state_.f_true_n[k];
  }
  s->cycles = stats_.cycles;
  s->contact_level = static_cast<std::int32_t>(collision_.level());
  s->collision_armed = config_.collision.detection.enabled && collision_.armed() ? 1 : 0;
  s->reaction = static_cast<std::int32_t>(modes_.reaction());
  s->mode = static_cast<std::int32_t>(modes_.mode());
  s->adaptation_gated = gated_ ? 1 : 0;
  s->collisions = stats_.collisions;
  s->contacts = stats_.contacts;
}

ParamsRecord ControlCycle::paramsSnapshot() const noexcept {
  ParamsRecord rec;
  rec.save_request = 0;
  rec.validation_phase = -1;
  rec.t_s = t_s_;
  for (int k = 0; k < kParams; ++k) rec.a_hat[k] = controller_.aHat()[k];
  for (int i = 0; i < kJoints; ++i) {
    const RbfNetwork& net = controller_.rbf(i);
    for (int n = 0; n < kMaxRbfNodes; ++n) rec.rbf[i][n] = n < net.nodeCount() ? net.coefficient(n) : 0.0;
    rec.hinge[i][0] = controller_.hinge(i).positive();
    rec.hinge[i][1] = controller_.hinge(i).negative();
  }
  return rec;
}

void ControlCycle::recordParams(bool save_request) noexcept {
  ParamsRecord rec = paramsSnapshot();
  rec.save_request = save_request ? 1 : 0;
  params_log_.tryPush(rec);
}

}  // namespace armd
