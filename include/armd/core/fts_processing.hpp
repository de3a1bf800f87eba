// Force/torque sensor (JR3) processing chain (SPEC 7), used by the rig and by the
// simulated sensor alike:
//   raw (sensor frame, left-handed) -> flip y -> subtract plate-compression offsets
//   -> rotate to the world frame with R(q) (3-7) -> add the end effector's weight on z
//   -> project onto the arm's two force directions f = J (J^T J)^-1 J^T f_bar (3-6)
//   -> zero components below the threshold.
// simulatedFtsReading() is the exact inverse of the first four steps.
//
// Frames: world z up (gravity along -z); forces [N], moments [N m].
#pragma once

#include "armd/core/kinematics.hpp"
#include "armd/core/types.hpp"

namespace armd {

struct FtsSettings {
  bool flip_y = true;                              // JR3 frame is left-handed
  Vec3 force_offset_n = Vec3(-10.0, 0.9, -20.0);   // plate compression
  Vec3 moment_offset_nm = Vec3(-0.5, -1.5, -0.3);
  double end_effector_weight_n = 4.2434;           // added back on world z
  double threshold_n = 4.0;                        // |f_i| below -> 0
  double pinv_min_singular_m = 0.02;  // damping starts below this smallest singular value of J [m]
  double pinv_damping_m = 0.02;       // its full value at the singularity [m]
};

struct Wrench {
  Vec3 force_n = Vec3::Zero();
  Vec3 moment_nm = Vec3::Zero();
};

// Sensor-to-world rotation (3-7).
Mat33 sensorToWorld(const JointAngles& q);

struct FtsForces {
  Vec3 world_n = Vec3::Zero();      // after offsets, rotation and weight compensation
  Vec3 projected_n = Vec3::Zero();  // (3-6), thresholded
  Vec3 world_moment_nm = Vec3::Zero();
};

FtsForces processFts(const FtsSettings& settings, const Wrench& raw, const JointAngles& q, const Mat32& jacobian) noexcept;

// What the sensor reads (sensor frame, left-handed, offsets included, no noise) when the
// environment applies f_contact (world) to the end effector.
Wrench simulatedFtsReading(const FtsSettings& settings, const Vec3& f_contact_world_n, const Vec2& q) noexcept;

}  // namespace armd
