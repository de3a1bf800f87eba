// MuJoCo HAL backend (hal.backend: mujoco, SPEC 12, docs/mujoco.md): the arm of
// config/mujoco/pitch_roll.xml stepped by MuJoCo behind the same raw interface as the DAQ.
//
//   command volts -> sim::SensorPath (delay, DAC, current loop, Km, gear) -> joint torque
//     -> qfrc_applied; the "hand" (sim pushes / CSV) -> xfrc_applied at the tool point
//     -> sim.substeps MuJoCo steps (RK4, timestep = control period / substeps)
//   qpos -> sim::SensorPath encoders; motor current -> current monitor;
//   MJCF force/torque sensors at the JR3 mount -> the JR3's offsets and handedness -> fts_raw
// The wall is a MuJoCo contact between geoms `wall` and `tool_tip`, placed and stiffened
// from sim.wall; MuJoCo's contact detection is off until it is in place. Virtual clock: every write() advances the arm by one control period.
// Nothing in read()/write() allocates (MuJoCo works in mjData's preallocated stack).
#pragma once

#include <string>
#include <vector>

#include "armd/runtime/hal.hpp"
#include "mujoco/mujoco_arm.hpp"
#include "sim/external_force.hpp"
#include "sim/plant.hpp"
#include "sim/sensor_path.hpp"

namespace armd::mujoco {

struct MujocoSettings {
  std::string model_path;                 // mujoco.model
  sim::SensorPathSettings sensors;        // the shared sensor path (the sim section's keys)
  Vec2 initial_q_rad = Vec2::Zero();
  int substeps = 1;
  std::vector<sim::Push> pushes;
  std::vector<sim::ForceSample> force_profile;
  sim::WallSettings wall;                 // placement, stiffness [N/m], damping [N s/m], start
  bool friction_off = false;              // zero damping and frictionloss (model comparisons)
};

// What the JR3 reports (its frame, handedness and offsets, no noise) when the tool exerts
// force_n / moment_nm on it, in the sensor frame of (3-7).
Wrench jr3Reading(const FtsSettings& jr3, const Vec3& force_n, const Vec3& moment_nm) noexcept;

class MujocoBackend final : public Hal {
 public:
  // Loads and checks the model; throws ConfigError naming the file.
  explicit MujocoBackend(const MujocoSettings& settings);

  const char* name() const override { return "mujoco"; }
  HalResult read(RawInputs& in) noexcept override;
  HalResult rereadCounter(int joint, std::uint32_t& raw) noexcept override;
  HalResult write(const Vec2& volts) noexcept override;
  void writeZero() noexcept override;
  bool truePosition(Vec2& q_rad) const noexcept override {
    q_rad = q();
    return true;
  }
  bool trueExternalForce(Vec3& f_n) const noexcept override {
    f_n = f_hand_ + wall_force_;
    return true;
  }

  // Ground truth, for scoring and tests only.
  Vec2 q() const noexcept;
  Vec2 dq() const noexcept;
  double timeS() const { return time_s_; }
  const ArmLayout& layout() const { return layout_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const Vec2& appliedTorque() const { return sensors_.appliedTorque(); }
  const Vec3& wallForce() const { return wall_force_; }  // world frame, on the tool [N]
  // What the tool exerts on the JR3, sensor frame, before the JR3's offsets [N].
  Vec3 sensorForce() const noexcept;
  Vec3 sensorMoment() const noexcept;
  // Penetration of the tool point behind the wall plane [m] (negative in front of it).
  double wallPenetration() const noexcept;
  // The solref MuJoCo uses for the wall contact: (-stiffness, -damping) in its units.
  Vec2 wallSolref() const noexcept;

 private:
  void advance(const Vec2& volts) noexcept;  // one control period under `volts`
  void applyForces(const Vec2& torque_nm) noexcept;
  void updateWall() noexcept;

  MujocoSettings settings_;
  ModelPtr model_;
  DataPtr data_;
  ArmLayout layout_;
  sim::SensorPath sensors_;
  sim::ExternalForceScript force_script_;
  double time_s_ = 0.0;
  Vec2 last_volts_ = Vec2::Zero();  // what the DAC holds
  Vec3 f_hand_ = Vec3::Zero();
  Vec3 wall_force_ = Vec3::Zero();
  bool wall_active_ = false;
};

}  // namespace armd::mujoco
