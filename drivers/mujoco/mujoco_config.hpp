// Reads hal.backend mujoco's configuration (docs/config.md, docs/mujoco.md):
//   mujoco.model     the MJCF file (relative to the working directory)
//   mujoco.friction  model (the file's damping and frictionloss) | off
// and from the `sim` section what every simulated plant shares: clock, seed, substeps,
// initial_position_rad, torque_constant_nm_per_a, current_loop_time_constant_s,
// computation_delay_cycles, encoder, current_monitor, dac, faults, external_force, wall,
// fts. The plant's own keys (sim.a_true, sim.friction) and the tool's true weight
// (sim.fts.end_effector_weight_n) are refused: the model file is the plant.
#pragma once

#include "armd/runtime/config.hpp"
#include "mujoco/mujoco_backend.hpp"

namespace armd::mujoco {

struct MujocoPlant {
  MujocoSettings settings;
  ArmLayout layout;  // the model as checked, with its parameters
  double jr3_load_kg = 0.0;  // what the JR3 carries: the mass beyond its site
};

// Loads and checks the model too. Throws ConfigError naming file, line and key.
MujocoPlant readMujocoSettings(const YamlSection& mujoco, const YamlSection& sim, const Config& config);

}  // namespace armd::mujoco
