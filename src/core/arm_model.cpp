#include "armd/core/arm_model.hpp"

#include <cmath>

namespace armd {

Vec2 activeJointMask(DofMode mode) {
  switch (mode) {
    case DofMode::kPitchOnly: return Vec2(1.0, 0.0);
    case DofMode::kRollOnly: return Vec2(0.0, 1.0);
    case DofMode::kTwoDof: break;
  }
  return Vec2(1.0, 1.0);
}

Vec9 nominalParameters() {
  Vec9 a;
  a << 1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219;
  return a;
}

Mat22 inertiaMatrix(const Vec9& a, const JointAngles& q) {
  const double c2 = q.c2;
  const double s2 = q.s2;
  Mat22 h;
  h << a[0] + a[1] * c2 * c2, a[3] * s2,  // first matrix
      a[3] * s2, a[2];
  return h;
}

Vec2 coriolisTorque(const Vec9& a, const JointAngles& q, const Vec2& dq) {
  const double c2 = q.c2;
  const double s2 = q.s2;
  // second matrix times dq.
  return Vec2(a[4] * c2 * s2 * dq[0] * dq[1] + a[5] * c2 * dq[1] * dq[1],
              a[6] * c2 * s2 * dq[0] * dq[0]);
}

Vec2 gravityTorque(const Vec9& a, const JointAngles& q) {
  const double s1 = q.s1;
  const double c1 = q.c1;
  const double s2 = q.s2;
  const double c2 = q.c2;
  return Vec2(a[7] * s1 + a[8] * c1 * c2, -a[8] * s1 * s2);  // third vector
}

Mat22 coriolisMatrixChristoffel(const Vec9& a, const JointAngles& q, const Vec2& dq) {
  // H11 = a1 + a2 cos^2 q2, H12 = H21 = a4 sin q2, H22 = a3: only q2 matters.
  // Christoffel symbols c_ijk = 1/2 (dH_ij/dq_k + dH_ik/dq_j - dH_jk/dq_i).
  const double c2 = q.c2;
  const double s2 = q.s2;
  const double dh11_dq2 = -2.0 * a[1] * s2 * c2;
  const double dh12_dq2 = a[3] * c2;
  Mat22 c;
  c(0, 0) = 0.5 * dh11_dq2 * dq[1];
  c(0, 1) = 0.5 * dh11_dq2 * dq[0] + dh12_dq2 * dq[1];
  c(1, 0) = -0.5 * dh11_dq2 * dq[0];
  c(1, 1) = 0.0;
  return c;
}

Mat29 regressorEstimation(const JointAngles& q, const Vec2& dq, const Vec2& ddq) {
  return regressorControl(q, dq, dq, ddq);
}

Mat29 regressorControl(const JointAngles& q, const Vec2& dq, const Vec2& dq_r, const Vec2& ddq_r) {
  const double s1 = q.s1;
  const double c1 = q.c1;
  const double s2 = q.s2;
  const double c2 = q.c2;
  Mat29 y = Mat29::Zero();  // with dq_r = dq and ddq_r = ddq it is
  y(0, 0) = ddq_r[0];
  y(0, 1) = c2 * c2 * ddq_r[0];
  y(1, 2) = ddq_r[1];
  y(0, 3) = s2 * ddq_r[1];
  y(1, 3) = s2 * ddq_r[0];
  y(0, 4) = c2 * s2 * dq[0] * dq_r[1];
  y(0, 5) = c2 * dq[1] * dq_r[1];
  y(1, 6) = c2 * s2 * dq[0] * dq_r[0];
  y(0, 7) = s1;
  y(0, 8) = c1 * c2;
  y(1, 8) = -s1 * s2;
  return y;
}

}  // namespace armd
