#include <gtest/gtest.h>

#include <cmath>

#include "armd/core/arm_model.hpp"
#include "armd/scoring/training_scoring.hpp"

namespace armd {
namespace {

TEST(TrainingScoring, ParametersInControllerUnitsDivideEachByItsRowsKmRatio) {
  const Vec9 a = nominalParameters();
  const Vec2 ratio(1.05, 1.03);
  const Vec9 s = parametersInControllerUnits(a, ratio);
  for (int k : {0, 1, 4, 5, 7}) EXPECT_DOUBLE_EQ(s[k], a[k] / 1.05) << "a" << k + 1 << " is in joint 1's row only";
  for (int k : {2, 6}) EXPECT_DOUBLE_EQ(s[k], a[k] / 1.03) << "a" << k + 1 << " is in joint 2's row only";
  for (int k : {3, 8}) EXPECT_DOUBLE_EQ(s[k], a[k] / 1.04) << "a" << k + 1 << " is in both rows";
  // With exact constants nothing changes.
  EXPECT_EQ(parametersInControllerUnits(a, Vec2::Ones()), a);
}

TEST(TrainingScoring, FrictionErrorOutsideTheBandIgnoresTheStictionJump) {
  AdaptiveController c;
  ControllerSettings s;
  s.rbf[0] = RbfLattice{20.0, -20, 20};  // nodes every 0.05 rad/s up to +-1 rad/s
  s.rbf[1] = RbfLattice{20.0, -20, 20};
  ASSERT_TRUE(c.configure(s));
  // The network holds 5 sign(v) + 2 v at its nodes except the one at zero (0): a hat
  // network ramps to zero between -0.05 and 0.05 rad/s.
  for (int n = 0; n < c.rbf(0).nodeCount(); ++n) {
    const double v = (n - 20) / 20.0;
    c.rbf(0).setCoefficient(n, n == 20 ? 0.0 : 5.0 * (v > 0 ? 1.0 : -1.0) + 2.0 * v);
  }
  const auto truth = [](double v) { return 5.0 * std::tanh(v / 1e-4) + 2.0 * v; };
  // Outside |v| < 0.05 the network is exact; peak |truth| = 7 N m at 1 rad/s.
  const FrictionBandScore outside = frictionErrorOutsideBand(c, 0, truth, -1.0, 1.0, 0.05);
  EXPECT_LT(outside.error_pct_of_peak, 1e-6);
  EXPECT_NEAR(outside.peak_nm, 7.0, 1e-9);
  // A narrower band lets the ramp in: at 0.02 rad/s the network gives 0.4 x 5.1 = 2.04
  // against 5.04, 3.0 N m = 42.9 % of the peak.
  const FrictionBandScore narrow = frictionErrorOutsideBand(c, 0, truth, -1.0, 1.0, 0.02);
  EXPECT_NEAR(narrow.error_pct_of_peak, 100.0 * 3.0 / 7.0, 0.1);
  // A range inside the band has nothing to score.
  EXPECT_TRUE(std::isnan(frictionErrorOutsideBand(c, 0, truth, -0.01, 0.01, 0.05).error_pct_of_peak));
}

TEST(TrainingScoring, TorqueRmsErrorIsAPercentageOfTheRmsCommand) {
  EXPECT_DOUBLE_EQ(torqueRmsErrorPct(0.25, 100.0), 5.0);
  EXPECT_TRUE(std::isnan(torqueRmsErrorPct(1.0, 0.0)));
}

}  // namespace
}  // namespace armd
