#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "armd/scoring/compliance_scoring.hpp"

namespace armd {
namespace {

// 60 s of tool-point displacement at the compliance records' 100 Hz: a slow drift of
// 0.5 mm along x (scored apart, must not count), count-level noise (0.3 um), and on y an
// oscillation of `amplitude_m` at `f_hz` whose envelope decays with `decay_s` (0 = none).
struct Signal {
  std::vector<double> t;
  std::vector<Vec3> x;
};

Signal holdSignal(double amplitude_m, double f_hz, double decay_s) {
  Signal s;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3e-6);
  for (int k = 0; k < 6000; ++k) {
    const double t = 10.0 + 0.01 * k;
    const double envelope = decay_s > 0.0 ? std::exp(-(t - 10.0) / decay_s) : 1.0;
    s.t.push_back(t);
    s.x.emplace_back(0.5e-3 * (t - 10.0) / 60.0 + noise(rng), amplitude_m * envelope * std::sin(2.0 * M_PI * f_hz * t + 0.3) + noise(rng),
                     noise(rng));
  }
  return s;
}

TEST(LimitCycle, ASustainedOscillationIsFlaggedWithItsFrequencyAndAmplitude) {
  const Signal s = holdSignal(0.3e-3, 7.3, 0.0);
  const LimitCycleScore r = scoreLimitCycle(s.t, s.x, LimitCycleSettings{});
  EXPECT_TRUE(r.limit_cycle);
  EXPECT_EQ(r.dominant_axis, 1);
  EXPECT_NEAR(r.dominant_frequency_hz, 7.3, 0.01);
  EXPECT_NEAR(r.dominant_amplitude_m, 0.3e-3, 0.003e-3);  // 1 %
  EXPECT_NEAR(r.peak_to_peak_m, 0.6e-3, 0.01e-3);
  EXPECT_NEAR(r.window_s, 59.99, 1e-9);
}

TEST(LimitCycle, ADecayingOscillationIsNotFlaggedThoughItsPeakToPeakIsLarge) {
  // The response to the enabling ramp: 0.3 mm dying with a 3 s time constant. Over the
  // whole window its peak-to-peak is as large as the sustained one's; in the second half
  // (30 s on, e^-10 of it) nothing is left.
  const Signal s = holdSignal(0.3e-3, 7.3, 3.0);
  const LimitCycleScore r = scoreLimitCycle(s.t, s.x, LimitCycleSettings{});
  EXPECT_FALSE(r.limit_cycle);
  EXPECT_GT(r.peak_to_peak_m, 0.5e-3);
  EXPECT_LT(r.dominant_amplitude_m, 0.01e-3);
}

TEST(LimitCycle, AQuietHoldWithDriftAndQuantisationNoiseIsNotFlagged) {
  const Signal s = holdSignal(0.0, 7.3, 0.0);
  const LimitCycleScore r = scoreLimitCycle(s.t, s.x, LimitCycleSettings{});
  EXPECT_FALSE(r.limit_cycle);
  EXPECT_LT(r.dominant_amplitude_m, 0.1e-6);  // the 0.5 mm drift is detrended away
  EXPECT_LT(r.peak_to_peak_m, 3e-6);
}

TEST(LimitCycle, TheThresholdSeparatesSmallFromLargeSustainedOscillations) {
  LimitCycleSettings settings;  // 0.1 mm
  EXPECT_FALSE(scoreLimitCycle(holdSignal(0.05e-3, 2.0, 0.0).t, holdSignal(0.05e-3, 2.0, 0.0).x, settings).limit_cycle);
  EXPECT_TRUE(scoreLimitCycle(holdSignal(0.15e-3, 2.0, 0.0).t, holdSignal(0.15e-3, 2.0, 0.0).x, settings).limit_cycle);
  // Slower than min_frequency_hz is drift, not a limit cycle.
  const Signal slow = holdSignal(0.3e-3, 0.2, 0.0);
  EXPECT_FALSE(scoreLimitCycle(slow.t, slow.x, settings).limit_cycle);
}

TEST(LimitCycle, TooFewSamplesGiveAnEmptyScore) {
  const LimitCycleScore r = scoreLimitCycle({0.0, 0.01}, {Vec3::Zero(), Vec3::Ones()}, LimitCycleSettings{});
  EXPECT_FALSE(r.limit_cycle);
  EXPECT_EQ(r.dominant_axis, -1);
  EXPECT_EQ(r.window_s, 0.0);
}

// The whole scoring: the limit-cycle score is taken over the drift window (after the
// enabling ramp, before the first push).
TEST(ComplianceScore, ScoresTheLimitCycleOverTheNoPushWindow) {
  std::vector<ComplianceRecord> records;
  for (int k = 0; k <= 7000; ++k) {
    ComplianceRecord r{};
    r.t_s = 0.01 * k;
    r.active = 1;
    // 0.2 mm at 5 Hz along z, before the push at 65 s only.
    r.displacement_m[2] = r.t_s < 65.0 ? 0.2e-3 * std::sin(2.0 * M_PI * 5.0 * r.t_s) : 0.0;
    records.push_back(r);
  }
  const std::vector<PushWindow> pushes{{65.0, 0.3, 2.0}};
  const ComplianceScore s = scoreCompliance(records, pushes, AdmittanceSettings{}, WallContactSettings{});
  EXPECT_NEAR(s.no_push_window_s, 60.0, 1e-9);
  EXPECT_TRUE(s.no_push_limit_cycle.limit_cycle);
  EXPECT_EQ(s.no_push_limit_cycle.dominant_axis, 2);
  EXPECT_NEAR(s.no_push_limit_cycle.dominant_frequency_hz, 5.0, 0.01);
  EXPECT_NEAR(s.no_push_limit_cycle.dominant_amplitude_m, 0.2e-3, 0.002e-3);
}

}  // namespace
}  // namespace armd
