#include "armd/core/kinematics.hpp"

#include <Eigen/LU>
#include <cmath>

namespace armd {

Vec3 forwardKinematics(const LinkLengths& links, const JointAngles& q) {
  const double s1 = q.s1;
  const double c1 = q.c1;
  const double s2 = q.s2;
  const double c2 = q.c2;
  // (3-1)
  return Vec3(links.l2_m * c1 * c2 - links.l1_m * s1, links.l2_m * s2,
              links.l2_m * s1 * c2 + links.l1_m * c1);
}

Mat32 translationalJacobian(const LinkLengths& links, const JointAngles& q) {
  const double s1 = q.s1;
  const double c1 = q.c1;
  const double s2 = q.s2;
  const double c2 = q.c2;
  Mat32 j;  // (3-2), corrected
  j << -links.l2_m * s1 * c2 - links.l1_m * c1, -links.l2_m * c1 * s2,  //
      0.0, links.l2_m * c2,                                              //
      links.l2_m * c1 * c2 - links.l1_m * s1, -links.l2_m * s1 * s2;
  return j;
}

namespace {

// (J^T J)^-1, or (J^T J + lambda^2 I)^-1 with a damping that grows smoothly as the smallest
// singular value of J drops below min_singular.
Mat22 guardedGramInverse(const Mat32& j, double min_singular, double damping, bool* damped) {
  Mat22 gram = j.transpose() * j;
  const double tr = gram.trace(), det = gram.determinant();
  const double sigma_sq = std::max(0.0, 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4.0 * det))));
  const double threshold_sq = min_singular * min_singular;
  *damped = !(sigma_sq >= threshold_sq);
  if (*damped) {
    const double fraction = threshold_sq > 0.0 ? 1.0 - sigma_sq / threshold_sq : 1.0;
    gram += damping * damping * fraction * Mat22::Identity();
  }
  return gram.inverse();
}

}  // namespace

GuardedInverse<Mat32> transposePseudoInverse(const Mat32& j, double min_singular, double damping) {
  GuardedInverse<Mat32> out;
  out.value = j * guardedGramInverse(j, min_singular, damping, &out.damped);  // (3-5)
  return out;
}

GuardedInverse<Mat23> pseudoInverse(const Mat32& j, double min_singular, double damping) {
  GuardedInverse<Mat23> out;
  out.value = guardedGramInverse(j, min_singular, damping, &out.damped) * j.transpose();
  return out;
}

Vec3 projectOntoJointSpace(const Mat32& j, const Vec3& f_bar, double min_singular, double damping) {
  bool damped = false;
  return j * (guardedGramInverse(j, min_singular, damping, &damped) * (j.transpose() * f_bar));  // (3-6)
}

}  // namespace armd
