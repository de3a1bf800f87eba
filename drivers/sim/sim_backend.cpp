#include "sim/sim_backend.hpp"

namespace armd::sim {

SimBackend::SimBackend(const SimSettings& settings)
    : settings_(settings), sensors_(settings, settings.plant.initial_q_rad) {
  plant_.configure(settings.plant);
  force_script_.setPushes(settings.pushes);
  force_script_.setProfile(settings.force_profile);
  f_ext_ = force_script_.at(0.0);
}

HalResult SimBackend::read(RawInputs& in) noexcept {
  // A stalled read: the arm moves on under the held command (sensor_path.hpp).
  for (long k = sensors_.blockIfDue(SimFault::Kind::kStall, time_s_); k > 0; --k) advance(last_volts_);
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
  const HalResult fault = sensors_.checkWrite(time_s_);
  if (!fault.ok) return fault;
  for (long k = sensors_.blockIfDue(SimFault::Kind::kOverrun, time_s_); k > 0; --k) advance(last_volts_);
  last_volts_ = volts;
  advance(volts);
  return HalResult::success();
}

void SimBackend::writeZero() noexcept {
  // Only records the command: the caller's cycle has ended, the arm is not advanced.
  last_volts_.setZero();
  sensors_.clearCommand();
}

}  // namespace armd::sim
