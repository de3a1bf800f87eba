// The torque scale's regression (torque_scale.hpp) on synthetic series: a periodic motion
// whose model error repeats every period, pushes in every other period.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "armd/core/torque_scale.hpp"

namespace armd {
namespace {

constexpr Eigen::Index kPeriod = 500;  // samples of the motion's period (20 s at 25 Hz)
constexpr Eigen::Index kPeriods = 4;

struct Series {
  Eigen::VectorXd residual, external, force, speed;
};

// r = x / ratio + e + noise: e a smooth periodic model error (0.3 N m, as the identified
// model's on the rig-like plant), x two pushes in periods 2 and 4, each side of a swing.
Series makeSeries(double ratio, double noise_nm, std::mt19937* rng, bool pushes = true, double speed = 0.12) {
  const Eigen::Index n = kPeriod * kPeriods;
  Series s{Eigen::VectorXd(n), Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n), Eigen::VectorXd::Constant(n, speed)};
  std::normal_distribution<double> noise(0.0, noise_nm);
  const double push_nm[4] = {8.0, -5.0, 3.0, -9.0};
  for (Eigen::Index i = 0; i < n; ++i) {
    const double phase = 2.0 * M_PI * static_cast<double>(i % kPeriod) / kPeriod;
    const Eigen::Index period = i / kPeriod, at = i % kPeriod;
    if (pushes && period % 2 == 1) {
      const int which = static_cast<int>(period - 1) + (at >= kPeriod / 2 ? 1 : 0);
      const Eigen::Index from = (at >= kPeriod / 2 ? kPeriod / 2 : 0) + 100;
      if (at >= from && at < from + 60) {
        s.external[i] = push_nm[which];
        s.force[i] = 2.0 * std::abs(push_nm[which]);  // a 0.5 m lever
      }
    }
    s.residual[i] = s.external[i] / ratio + 0.3 * std::sin(phase) + 0.1 * std::cos(3.0 * phase) + noise(*rng);
  }
  return s;
}

JointTorqueScale fit(const Series& s, const TorqueScaleSettings& settings = {}) {
  return fitJointTorqueScale(s.residual, s.external, s.force, s.speed, kPeriod, 1, settings);
}

TEST(TorqueScale, RecoversAKnownRatioThroughAPeriodicModelError) {
  std::mt19937 rng(1);
  for (double ratio : {1.10, 0.92, 1.0}) {
    const JointTorqueScale k = fit(makeSeries(ratio, 0.0, &rng));
    ASSERT_EQ(k.status, TorqueScaleStatus::kOk) << torqueScaleProblem(k.status);
    EXPECT_NEAR(k.ratio, ratio, 1e-12) << "the baseline one period away takes out the model error exactly";
    EXPECT_NEAR(k.r_squared, 1.0, 1e-12);
    EXPECT_EQ(k.samples, 4 * 60);
  }
}

// With noise: the standard error against the spread of the ratio over many draws, and the
// truth within a few standard errors; R^2 below 1.
TEST(TorqueScale, StandardErrorMatchesTheSpreadOverNoiseDraws) {
  std::mt19937 rng(7);
  const double ratio = 1.05, noise = 0.2;
  const int draws = 300;
  double sum = 0.0, sum_sq = 0.0, se_sum = 0.0;
  int within = 0;
  for (int d = 0; d < draws; ++d) {
    const JointTorqueScale k = fit(makeSeries(ratio, noise, &rng));
    ASSERT_EQ(k.status, TorqueScaleStatus::kOk);
    EXPECT_LT(k.r_squared, 1.0);
    EXPECT_GT(k.r_squared, 0.9);
    sum += k.ratio;
    sum_sq += k.ratio * k.ratio;
    se_sum += k.ratio_std_error;
    within += std::abs(k.ratio - ratio) <= 2.0 * k.ratio_std_error ? 1 : 0;
  }
  const double mean = sum / draws, spread = std::sqrt(sum_sq / draws - mean * mean), se = se_sum / draws;
  EXPECT_NEAR(mean, ratio, 3.0 * spread / std::sqrt(draws));
  EXPECT_NEAR(se / spread, 1.0, 0.15) << "se " << se << " spread " << spread;
  EXPECT_NEAR(static_cast<double>(within) / draws, 0.95, 0.04);  // about 95 % within 2 se
  // More noise, a larger standard error: it says how far to trust the ratio.
  const JointTorqueScale noisy = fit(makeSeries(ratio, 4.0 * noise, &rng));
  ASSERT_EQ(noisy.status, TorqueScaleStatus::kOk);
  EXPECT_GT(noisy.ratio_std_error, 2.5 * se);
}

TEST(TorqueScale, RefusesARunWithoutPushes) {
  std::mt19937 rng(3);
  const JointTorqueScale k = fit(makeSeries(1.05, 0.05, &rng, false));
  EXPECT_EQ(k.status, TorqueScaleStatus::kNoPushes);
  EXPECT_EQ(k.ratio, 1.0);
  EXPECT_EQ(k.samples, 0);
  EXPECT_NE(std::string(torqueScaleProblem(k.status)).find("no pushes"), std::string::npos);
}

// Pushes on a stuck joint (friction takes up an unknown part), pushes with no free partner
// one period away, too few, and a residual that falls with the JR3's torque: refused.
TEST(TorqueScale, RefusesPushesItCannotUse) {
  std::mt19937 rng(4);
  EXPECT_EQ(fit(makeSeries(1.05, 0.05, &rng, true, 0.01)).status, TorqueScaleStatus::kNoPushes);

  Series everywhere = makeSeries(1.05, 0.05, &rng);
  everywhere.force.setConstant(10.0);  // never free: no baseline
  EXPECT_EQ(fit(everywhere).status, TorqueScaleStatus::kNoPushes);

  TorqueScaleSettings many;
  many.min_samples = 1000;
  const JointTorqueScale few = fit(makeSeries(1.05, 0.05, &rng), many);
  EXPECT_EQ(few.status, TorqueScaleStatus::kTooFewSamples);
  EXPECT_EQ(few.ratio, 1.0);

  Series reversed = makeSeries(1.05, 0.05, &rng);
  reversed.residual = -reversed.residual;
  EXPECT_EQ(fit(reversed).status, TorqueScaleStatus::kNotPositive);

  TorqueScaleSettings strict;
  strict.max_rel_std_error = 1e-4;
  const JointTorqueScale uncertain = fit(makeSeries(1.05, 1.0, &rng), strict);
  EXPECT_EQ(uncertain.status, TorqueScaleStatus::kUncertain);
  EXPECT_EQ(uncertain.ratio, 1.0);
  for (TorqueScaleStatus s : {TorqueScaleStatus::kTooFewSamples, TorqueScaleStatus::kNotPositive,
                              TorqueScaleStatus::kUncertain}) {
    EXPECT_GT(std::string(torqueScaleProblem(s)).size(), 20u);
  }
}

// NaN samples (trimmed filter edges, other phases) are never used, as pushed or as baseline.
TEST(TorqueScale, SkipsUnusableSamples) {
  std::mt19937 rng(5);
  Series s = makeSeries(0.95, 0.0, &rng);
  const JointTorqueScale all = fit(s);
  for (Eigen::Index i = 0; i < kPeriod; ++i) s.residual[i] = std::nan("");  // period 1: no baseline for period 2
  const JointTorqueScale part = fit(s);
  ASSERT_EQ(part.status, TorqueScaleStatus::kOk);
  EXPECT_NEAR(part.ratio, 0.95, 1e-12);
  EXPECT_EQ(part.samples, all.samples);  // period 2 pairs with period 3 instead
  for (Eigen::Index i = 2 * kPeriod; i < 3 * kPeriod; ++i) s.residual[i] = std::nan("");
  EXPECT_EQ(fit(s).status, TorqueScaleStatus::kNoPushes);  // periods 1 and 3 gone: no pushed sample has a baseline
}

}  // namespace
}  // namespace armd
