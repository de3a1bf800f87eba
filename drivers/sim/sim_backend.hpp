// Simulated HAL backend (SPEC 12): the plant behind the same raw interface as the DAQ.
//
// The plant is (A-16) (sim/plant.hpp); everything between it and the DAQ's raw units --
// DAC, current loop, encoders, current monitor, JR3, noise, delay, faults -- is the shared
// sensor path (sim/sensor_path.hpp).
// Virtual clock: every write() advances the plant by exactly one control period.
#pragma once

#include <vector>

#include "armd/runtime/hal.hpp"
#include "sim/external_force.hpp"
#include "sim/plant.hpp"
#include "sim/sensor_path.hpp"

namespace armd::sim {

// The sensor path's settings plus the plant and the "hand".
struct SimSettings : SensorPathSettings {
  PlantSettings plant;
  std::vector<Push> pushes;                   // the "hand"
  std::vector<ForceSample> force_profile;     // from a CSV file
};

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
    // The wall's sines and cosines only where there is a wall (profiled: 2 % of a training
    // cycle); a zero is still added so that the sum is bit for bit what it was.
    f_n = f_ext_ + (plant_.settings().wall.enabled ? plant_.wallForce(plant_.q(), plant_.dq()) : Vec3::Zero());
    return true;
  }

  // Ground truth, for scoring only.
  const Plant& plant() const { return plant_; }
  double timeS() const { return time_s_; }
  const Vec2& appliedTorque() const { return sensors_.appliedTorque(); }
  const Vec2& lastCommandVolts() const { return last_volts_; }

 private:
  void advance(const Vec2& volts) noexcept;

  SimSettings settings_;
  Plant plant_;
  SensorPath sensors_;
  ExternalForceScript force_script_;
  double time_s_ = 0.0;
  Vec3 f_ext_ = Vec3::Zero();
  Vec2 last_volts_ = Vec2::Zero();
};

}  // namespace armd::sim
