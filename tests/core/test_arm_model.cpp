#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "armd/core/arm_model.hpp"

namespace armd {
namespace {

struct RandomState {
  Vec2 q, dq, ddq, dq_r;
};

RandomState randomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-3.5, 3.5), rate(-2.0, 2.0);
  return {Vec2(angle(rng), angle(rng)), Vec2(rate(rng), rate(rng)), Vec2(rate(rng), rate(rng)),
          Vec2(rate(rng), rate(rng))};
}

// The model written out by hand, independent of the library's helpers.
Vec2 dynamicsA16(const Vec2& q, const Vec2& dq, const Vec2& ddq) {
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]), s2 = std::sin(q[1]), c2 = std::cos(q[1]);
  Mat22 h, c;
  h << 1.012 + 0.004 * c2 * c2, 0.003 * s2, 0.003 * s2, 0.974;
  c << -0.008 * c2 * s2 * dq[1], 0.003 * c2 * dq[1], 0.004 * c2 * s2 * dq[0], 0.0;
  const Vec2 g(-3.104 * s1 + 0.219 * c1 * c2, -0.219 * s1 * s2);
  return h * ddq + c * dq + g;
}

TEST(ArmModel, RegressorTimesParametersEqualsDynamicsA16) {
  std::mt19937 rng(7);
  const Vec9 a = nominalParameters();
  for (int n = 0; n < 200; ++n) {
    const RandomState s = randomState(rng);
    const Vec2 expected = dynamicsA16(s.q, s.dq, s.ddq);
    EXPECT_LT((regressorEstimation(s.q, s.dq, s.ddq) * a - expected).norm(), 1e-12);
    const Vec2 split = inertiaMatrix(a, s.q) * s.ddq + coriolisTorque(a, s.q, s.dq) + gravityTorque(a, s.q);
    EXPECT_LT((split - expected).norm(), 1e-12);
  }
}

TEST(ArmModel, ControlRegressorUsesReferenceVelocityInOneFactor) {
  std::mt19937 rng(8);
  const Vec9 a = nominalParameters();
  for (int n = 0; n < 50; ++n) {
    const RandomState s = randomState(rng);
    // With dq_r = dq and ddq_r = ddq, (A-18) is.
    EXPECT_LT((regressorControl(s.q, s.dq, s.dq, s.ddq) - regressorEstimation(s.q, s.dq, s.ddq)).norm(), 1e-15);
    // Which factor is the reference velocity, measured rather than restated: the velocity
    // terms of Y(q, dq, dq_r, 0) b are bilinear in (dq, dq_r), so their mixed second
    // difference in (dq_i, dq_r_j) is the coefficient of dq_i dq_r_j. SPEC 3: row 1
    // has b5 c2 s2 dq1 dq_r2 and b6 c2 dq2 dq_r2, row 2 has b7 c2 s2 dq1 dq_r1, nothing else.
    Vec9 b;
    for (int k = 0; k < 9; ++k) b[k] = 0.5 + 0.37 * k;  // every column visible and distinct
    const double c2 = std::cos(s.q[1]), s2 = std::sin(s.q[1]);
    auto tau = [&](const Vec2& dq, const Vec2& dq_r) { return (regressorControl(s.q, dq, dq_r, Vec2::Zero()) * b).eval(); };
    Mat22 mixed[2];  // [row](i, j): coefficient of dq_i dq_r_j
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        const Vec2 ei = Vec2::Unit(i) * s.dq.norm(), ej = Vec2::Unit(j) * s.dq_r.norm();
        const Vec2 d = (tau(ei, ej) - tau(ei, Vec2::Zero()) - tau(Vec2::Zero(), ej) + tau(Vec2::Zero(), Vec2::Zero())) /
                       (s.dq.norm() * s.dq_r.norm());
        mixed[0](i, j) = d[0];
        mixed[1](i, j) = d[1];
      }
    }
    Mat22 expected0, expected1;
    expected0 << 0.0, b[4] * c2 * s2, 0.0, b[5] * c2;
    expected1 << b[6] * c2 * s2, 0.0, 0.0, 0.0;
    EXPECT_LT((mixed[0] - expected0).norm(), 1e-12);
    EXPECT_LT((mixed[1] - expected1).norm(), 1e-12);
    // No velocity term without a reference velocity, none without a measured one.
    EXPECT_LT((tau(s.dq, Vec2::Zero()) - tau(Vec2::Zero(), Vec2::Zero())).norm(), 1e-15);
    EXPECT_LT((tau(Vec2::Zero(), s.dq_r) - tau(Vec2::Zero(), Vec2::Zero())).norm(), 1e-15);
    (void)a;
  }
}

TEST(ArmModel, ChristoffelCoriolisMakesHdotMinus2CSkewAndMatchesCdq) {
  std::mt19937 rng(9);
  const Vec9 a = nominalParameters();  // a5 = -2 a2, a6 = a4, a7 = a2: consistent with H
  for (int n = 0; n < 100; ++n) {
    const RandomState s = randomState(rng);
    const double h = 1e-6;
    const Mat22 h_dot =
        (inertiaMatrix(a, s.q + h * s.dq) - inertiaMatrix(a, s.q - h * s.dq)) / (2.0 * h);
    const Mat22 c = coriolisMatrixChristoffel(a, s.q, s.dq);
    const Mat22 n_mat = h_dot - 2.0 * c;
    EXPECT_LT((n_mat + n_mat.transpose()).norm(), 1e-8);
    EXPECT_LT((c * s.dq - coriolisTorque(a, s.q, s.dq)).norm(), 1e-12);
  }
}

TEST(ArmModel, InertiaIsPositiveDefiniteOverTheWorkspace) {
  const Vec9 a = nominalParameters();
  for (double q2 = -7.0; q2 <= 7.0; q2 += 0.05) {
    const Mat22 h = inertiaMatrix(a, Vec2(0.3, q2));
    EXPECT_GT(h.determinant(), 0.9);
    EXPECT_GT(h(0, 0), 0.0);
  }
}

}  // namespace
}  // namespace armd
