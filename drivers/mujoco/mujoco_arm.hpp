// The MJCF model of the pitch-roll arm as armd needs it (SPEC 12, docs/mujoco.md): loaded,
// checked to be the arm of (3-1)/(3-7)/(A-16), and mapped to (A-17)'s parameters.
//
// Names the model must define: joints `pitch` and `roll` (hinges, in that order in the
// tree), sites `tool_point` and `jr3`, force/torque sensors `jr3_force` / `jr3_torque` on
// `jr3`, geoms `tool_tip` (the contact point) and `wall` (a box on the world body).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "armd/core/kinematics.hpp"
#include "armd/core/pitch_roll_bodies.hpp"
#include "armd/core/types.hpp"

namespace armd::mujoco {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Loads an MJCF file. Throws ConfigError naming the file and MuJoCo's message.
ModelPtr loadModel(const std::string& path);

// Where the arm's parts are in the model, and what it is.
struct ArmLayout {
  int pitch_dof = -1, roll_dof = -1;        // qpos/qvel addresses of joints 1 and 2
  int tool_body = -1;                       // the body the tool point is on (the hand's forces go there)
  int contact_body = -1;                    // the body of geom tool_tip
  int tool_site = -1, jr3_site = -1;
  int jr3_force_adr = -1, jr3_torque_adr = -1;  // sensordata addresses
  int tool_geom = -1, wall_geom = -1;
  LinkLengths links;                        // L1, L2 of (3-1), from the model
  PitchRollBodies bodies;                   // the two links as rigid bodies
  PitchRollParameters parameters;           // a of the model implies
  double damping_nm_s_rad[kJoints] = {0.0, 0.0};    // viscous friction
  double frictionloss_nm[kJoints] = {0.0, 0.0};      // dry friction
};

// Checks that the model is the pitch-roll arm and maps it; throws ConfigError naming `path`
// and what is wrong (a missing name, an axis or site off the arm's geometry, a body the
// family cannot express).
ArmLayout describeArm(const mjModel* model, const std::string& path);

}  // namespace armd::mujoco
