// Kinematics of the pitch-roll arm (Table 3.1, (3-1)-(3-3)).
//
// Symbols:
//   L1, L2   link lengths [m] (0.194, 0.259 on the old rig)
//   p        end-effector position in the world frame [m]
//   J        translational Jacobian dp/dq, 3x2 [m/rad]
#pragma once

#include "armd/core/types.hpp"

namespace armd {

struct LinkLengths {
  double l1_m = 0.194;
  double l2_m = 0.259;
};

// End-effector position (3-1).
Vec3 forwardKinematics(const LinkLengths& links, const JointAngles& q);

// Translational Jacobian (3-2), with the - L1 s1 term of row 3 the printed equation lost.
Mat32 translationalJacobian(const LinkLengths& links, const JointAngles& q);

// Result of a guarded pseudo-inverse: `ok` is false when J^T J was too close to singular
// to invert and the damped (least-squares) solution was used instead.
template <typename M>
struct GuardedInverse {
  M value;
  bool damped = false;
};

// Right pseudo-inverse of J^T, (J^T)^+ = J (J^T J)^-1, 3x2, maps joint torque to force (3-5).
// Near cos q2 = 0, where J's smallest singular value sigma falls below min_singular [m], it
// becomes damped least squares J (J^T J + lambda^2 I)^-1 with
// lambda^2 = damping^2 (1 - sigma^2 / min_singular^2): continuous at the threshold,
// bounded everywhere (gain < 1 / damping), never a division by ~0.
GuardedInverse<Mat32> transposePseudoInverse(const Mat32& j, double min_singular, double damping);

// Left pseudo-inverse J^+ = (J^T J)^-1 J^T, 2x3, maps Cartesian velocity to joints (5-3),
// with the same guard.
GuardedInverse<Mat23> pseudoInverse(const Mat32& j, double min_singular, double damping);

// Projection of a Cartesian force onto the arm's two force directions (3-6):
// f = J (J^T J)^-1 J^T f_bar, guarded as above.
Vec3 projectOntoJointSpace(const Mat32& j, const Vec3& f_bar, double min_singular, double damping);

}  // namespace armd
