// Fixed-size linear-algebra types used everywhere in armd's core.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace armd {

constexpr int kJoints = 2;       // joint 1 = pitch, joint 2 = roll
constexpr int kParams = 9;       // length of the parameter vector a

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec9 = Eigen::Matrix<double, kParams, 1>;
using Mat22 = Eigen::Matrix<double, 2, 2>;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat32 = Eigen::Matrix<double, 3, 2>;
using Mat33 = Eigen::Matrix<double, 3, 3>;
using Mat29 = Eigen::Matrix<double, kJoints, kParams>;
using Mat99 = Eigen::Matrix<double, kParams, kParams>;

// Joint angles with their sines and cosines, computed once and shared by every term
// evaluated at the same q: a cycle's regressor, observers and Jacobian (issue 20).
// Implicit from a Vec2, so that a single use reads f(q).
struct JointAngles {
  template <typename Derived>  // a Vec2 or an expression of one
  JointAngles(const Eigen::MatrixBase<Derived>& q_rad)  // NOLINT(google-explicit-constructor)
      : q(q_rad), s1(std::sin(q[0])), c1(std::cos(q[0])), s2(std::sin(q[1])), c2(std::cos(q[1])) {}
  Vec2 q;  // [rad]
  double s1, c1, s2, c2;  // sin q1, cos q1, sin q2, cos q2
};

// Which joints the run moves (SPEC 3). In a 1-DOF mode the other joint is held
// at its fixed angle by the same controller and takes no part in adaptation.
enum class DofMode { kTwoDof, kPitchOnly, kRollOnly };

// 1.0 for an active joint, 0.0 for a held one.
Vec2 activeJointMask(DofMode mode);

}  // namespace armd
