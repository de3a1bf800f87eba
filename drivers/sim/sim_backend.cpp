#include "sim/sim_backend.hpp"

#include <algorithm>
#include <cmath>

namespace armd::sim {

SimBackend::SimBackend(const SimSettings& settings)
    : settings_(settings), sensors_(settings, settings.plant.initial_q_rad) {
  plant_.configure(settings.plant);
  force_script_.setPushes(settings.pushes);
  force_script_.setProfile(settings.force_profile);
  f_ext_ = force_script_.at(0.0);
  timed_ = settings.realtime_clock || !settings.wakeup_latency.empty();
  if (!settings.wakeup_latency.empty()) latency_.configure(settings.wakeup_latency, settings.timing_seed);
}

HalResult SimBackend::read(RawInputs& in) noexcept {
  if (timed_) return readTimed(in);
  // A stalled read: the arm moves on under the held command (sensor_path.hpp).
  for (long k = sensors_.blockIfDue(SimFault::Kind::kStall, time_s_); k > 0; --k) advance(last_volts_);
  return sample(in);
}

HalResult SimBackend::sample(RawInputs& in) noexcept {
  Wrench ideal_fts;
  if (settings_.fts_enabled) {
    Vec3 contact;
    trueExternalForce(contact);
    ideal_fts = simulatedFtsReading(settings_.fts_truth, contact, plant_.q());
  }
  return sensors_.read(in, plant_.q(), ideal_fts, time_s_);
}

HalResult SimBackend::rereadCounter(int joint, std::uint32_t& raw) noexcept {
  return sensors_.rereadCounter(joint, raw, plant_.q());
}

void SimBackend::advance(const Vec2& volts) noexcept {
  const double dt = 1.0 / settings_.rate_hz;
  const Vec2& torque = sensors_.commandToTorque(volts, dt);
  plant_.setTime(time_s_);
  plant_.step(torque, f_ext_, dt);
  time_s_ += dt;
  plant_.setTime(time_s_);
  f_ext_ = force_script_.at(time_s_);
}

HalResult SimBackend::write(const Vec2& volts) noexcept {
  if (timed_) return writeTimed(volts);
  const HalResult fault = sensors_.checkWrite(time_s_);
  if (!fault.ok) return fault;
  for (long k = sensors_.blockIfDue(SimFault::Kind::kOverrun, time_s_); k > 0; --k) advance(last_volts_);
  last_volts_ = outputsBlocked() ? Vec2::Zero() : volts;  // the fatal handler zeroed: never put a command back
  advance(last_volts_);
  return HalResult::success();
}

void SimBackend::writeZero() noexcept {
  // Only records the command: the caller's cycle has ended, the arm is not advanced.
  last_volts_.setZero();
  sensors_.clearCommand();
  if (timed_) sensors_.latchCommand(Vec2::Zero());  // the DAC holds zero from now on
}

double SimBackend::realTimeS() noexcept {
  timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  if (!have_origin_) {
    origin_ = now;
    have_origin_ = true;
  }
  return static_cast<double>(now.tv_sec - origin_.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - origin_.tv_nsec);
}

void SimBackend::advanceTo(double t_s) noexcept {
  const double interval_s = t_s - time_s_;
  if (!(interval_s > 0.0)) return;
  // Pieces of one period, then what is left, so that the force script and the substeps
  // keep their resolution over a long interval; the command is held across all of them and
  // the current loop advanced piece by piece. Whole periods first, not equal parts: an
  // interval a few ns over a period is that period (the untimed step) and a few ns more,
  // where cut in two halves it had the current at its middle over its first half -- under
  // any jitter, on every other cycle, another current loop than the untimed plant's, which
  // a real one is not (issue 30: it was the rig-like dynamic estimation's miss).
  const double period_s = 1.0 / settings_.rate_hz;
  const long pieces = std::max(1L, static_cast<long>(std::ceil(interval_s / period_s - 1e-9)));
  const double start_s = time_s_;
  for (long k = 1; k <= pieces; ++k) {
    const double end_s = k == pieces ? t_s : start_s + static_cast<double>(k) * period_s;
    const double h = end_s - time_s_;
    const Vec2& torque = sensors_.heldTorque(h);
    plant_.setTime(time_s_);
    plant_.step(torque, f_ext_, h);
    time_s_ = end_s;
    plant_.setTime(time_s_);
    f_ext_ = force_script_.at(time_s_);
  }
}

HalResult SimBackend::readTimed(RawInputs& in) noexcept {
  const long stall_periods = sensors_.blockIfDue(SimFault::Kind::kStall, time_s_);  // sleeps on the real clock
  double read_s = 0.0;
  if (settings_.realtime_clock) {
    read_s = realTimeS();
  } else {
    release_s_ = rephase_s_ + static_cast<double>(releases_since_rephase_) / settings_.rate_hz;
    wakeup_s_ = latency_.enabled() ? latency_.drawS() : 0.0;
    read_s = release_s_ + wakeup_s_ + static_cast<double>(stall_periods) / settings_.rate_hz;
  }
  advanceTo(read_s);
  return sample(in);
}

HalResult SimBackend::writeTimed(const Vec2& volts) noexcept {
  const HalResult fault = sensors_.checkWrite(time_s_);
  if (!fault.ok) return fault;
  const long overrun_periods = sensors_.blockIfDue(SimFault::Kind::kOverrun, time_s_);
  // Virtual: the cycle computes in no time, an overrun fault makes it that much later.
  const double write_s =
      settings_.realtime_clock ? realTimeS() : time_s_ + static_cast<double>(overrun_periods) / settings_.rate_hz;
  advanceTo(write_s);
  last_volts_ = outputsBlocked() ? Vec2::Zero() : volts;  // the fatal handler zeroed: never put a command back
  sensors_.latchCommand(last_volts_);
  if (!settings_.realtime_clock) scheduleNextRelease(write_s);
  return HalResult::success();
}

// The real-time loop's rules (realtime_loop.cpp) on the virtual time line: lateness is
// the worst of the wake-up, the output against release + period and the gap since the
// previous output beyond a period; after an output later than a period the schedule
// re-phases to it and the releases jumped over are skipped.
void SimBackend::scheduleNextRelease(double write_s) noexcept {
  const double period_s = 1.0 / settings_.rate_hz;
  const double since_release_s = write_s - release_s_;
  const double gap_late_s = last_write_s_ >= 0.0 ? write_s - last_write_s_ - period_s : 0.0;
  cycle_timing_.wakeup_latency_s = wakeup_s_;
  cycle_timing_.lateness_s = std::max(wakeup_s_, std::max(since_release_s - period_s, gap_late_s));
  cycle_timing_.skipped_releases = 0;
  last_write_s_ = write_s;
  if (since_release_s > period_s) {
    cycle_timing_.skipped_releases = static_cast<std::uint64_t>(since_release_s / period_s);
    rephase_s_ = write_s;
    releases_since_rephase_ = 1;
  } else {
    ++releases_since_rephase_;
  }
}

}  // namespace armd::sim
