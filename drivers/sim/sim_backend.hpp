// Simulated HAL backend (SPEC 12): the plant behind the same raw interface as the DAQ.
//
// Signal path, per joint:
//   command volts -> 12-bit DAC on +-10 V -> amps = V * command_a_per_v
//     -> optional first-order current-loop lag -> tau = amps * Km_true * gear -> plant
//   plant q -> floor((q - q_init) / rad_per_count) + initial_count, wrapped to 24 bits
//   amps -> monitor volts = amps * (1 + gain_error) / monitor_a_per_v + noise -> 12-bit ADC on +-5 V
// Virtual clock: every write() advances the plant by exactly one control period.
#pragma once

#include <cstdint>
#include <random>

#include "armd/core/drive_conversion.hpp"
#include "armd/runtime/hal.hpp"
#include "sim/external_force.hpp"
#include "sim/plant.hpp"

namespace armd::sim {

struct AdcSettings {
  int bits = 12;
  double range_v = 5.0;  // symmetric: -range .. +range
};

// Fault injection for tests (SPEC 12): each fault starts at time_s on one joint.
//   kStall    the first read at or after time_s blocks for duration_s (a DAQ that hangs);
//   kOverrun  the first write at or after time_s comes duration_s late (a computation
//             overrun). Either way the arm moves on under the command last written (the DAC
//             holds it) for that long: on the virtual clock the simulated time advances by
//             duration_s, on the real-time clock the call also really blocks that long, so
//             the same deadline supervision sees it on both. The simulated arm moves in
//             whole control periods: duration_s is rounded to the nearest.
struct SimFault {
  enum class Kind { kEncoderSpike, kEncoderStuck, kNanCurrent, kReadError, kWriteError, kFtsError, kStall, kOverrun };
  Kind kind = Kind::kEncoderSpike;
  double time_s = 0.0;
  int joint = 0;
  std::int64_t spike_counts = 100000;  // kEncoderSpike: added to the first read of one cycle
  double duration_s = 0.0;             // kStall, kOverrun
};
constexpr int kMaxSimFaults = 8;

struct SimSettings {
  PlantSettings plant;
  DriveConstants drive[kJoints];           // wiring as the controller knows it
  double true_km_nm_per_a[kJoints] = {0.0855, 0.0855};  // may differ from the controller's
  double rate_hz = 3000.0;
  std::uint64_t seed = 1;
  int counter_bits = 24;
  std::uint32_t initial_count[kJoints] = {0, 0};
  AdcSettings monitor_adc{12, 5.0};
  double monitor_gain_error[kJoints] = {0.0, 0.0};
  double monitor_noise_std_v = 0.0;
  AdcSettings dac{12, 10.0};
  double current_loop_time_constant_s = 0.0;  // 0 = ideal current driver
  int computation_delay_cycles = 0;           // 0 or 1
  bool realtime_clock = false;                // paced at the control rate by the real-time thread
  SimFault faults[kMaxSimFaults];
  int fault_count = 0;
  std::vector<Push> pushes;                   // the "hand"
  std::vector<ForceSample> force_profile;     // from a CSV file
  bool fts_enabled = false;                   // simulated JR3
  FtsSettings fts_truth;                      // its true offsets, weight, handedness
  double fts_noise_std_n = 0.0;
};

// Rounds v to the nearest of 2^bits levels on [-range, +range), saturating.
double quantize(double v, const AdcSettings& adc) noexcept;

class SimBackend final : public Hal {
 public:
  explicit SimBackend(const SimSettings& settings);

  const char* name() const override { return "sim"; }
  HalResult read(RawInputs& in) noexcept override;
  HalResult rereadCounter(int joint, std::uint32_t& raw) noexcept override;
  HalResult write(const Vec2& volts) noexcept override;
  void writeZero() noexcept override;
  bool truePosition(Vec2& q_rad) const noexcept override {
    q_rad = plant_.q();
    return true;
  }

  bool trueExternalForce(Vec3& f_n) const noexcept override {
    f_n = f_ext_ + plant_.wallForce(plant_.q(), plant_.dq());
    return true;
  }

  // Ground truth, for scoring only.
  const Plant& plant() const { return plant_; }
  double timeS() const { return time_s_; }
  const Vec2& appliedTorque() const { return applied_torque_; }
  const Vec2& lastCommandVolts() const { return last_volts_; }

 private:
  std::uint32_t counterValue(int joint) const noexcept;
  bool faultActive(SimFault::Kind kind, int joint) const noexcept;
  void advance(const Vec2& volts) noexcept;
  // kStall / kOverrun: holds the last command for the fault's duration, once.
  void blockIfDue(SimFault::Kind kind) noexcept;

  SimSettings settings_;
  Plant plant_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  ExternalForceScript force_script_;
  double time_s_ = 0.0;
  Vec3 f_ext_ = Vec3::Zero();
  Vec2 amps_ = Vec2::Zero();          // actual motor current
  Vec2 delayed_volts_ = Vec2::Zero(); // command of the previous cycle (computation delay)
  Vec2 last_volts_ = Vec2::Zero();
  Vec2 applied_torque_ = Vec2::Zero();
  bool spike_done_[kMaxSimFaults] = {};
  bool block_done_[kMaxSimFaults] = {};
  std::uint32_t stuck_value_[kJoints] = {0, 0};
  bool stuck_[kJoints] = {false, false};
};

}  // namespace armd::sim
