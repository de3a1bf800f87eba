// The live view (issue 21): the wake-up latency bins that ride on the status records, the
// supervisor's status JSON, and the screen `armd ctl watch` draws from it.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "../../src/app/operator_commands.hpp"
#include "../../src/app/watch.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/latency_bins.hpp"
#include "armd/runtime/timing_histogram.hpp"

namespace armd {
namespace {

TEST(LatencyBins, AreOneMicrosecondWideThenSixteenPerOctave) {
  EXPECT_EQ(latencyBin(-3.0), 0);
  EXPECT_EQ(latencyBin(std::nan("")), 0);
  EXPECT_EQ(latencyBin(0.4), 0);
  EXPECT_EQ(latencyBin(5.7), 5);
  EXPECT_EQ(latencyBin(63.9), 63);
  EXPECT_EQ(latencyBin(64.0), 64);
  EXPECT_EQ(latencyBin(128.0), 64 + kLatencyBinsPerOctave);
  EXPECT_EQ(latencyBin(1e9), kLatencyBins - 1);
  // Every latency lies below its bin's upper edge and at or above the previous one's.
  for (double us = 0.01; us < 70000.0; us *= 1.013) {
    const int b = latencyBin(us);
    EXPECT_LT(us, latencyBinUpperUs(b)) << us;
    if (b > 0) EXPECT_GE(us, latencyBinUpperUs(b - 1) * (1 - 1e-12)) << us;
  }
  EXPECT_TRUE(std::isinf(latencyBinUpperUs(kLatencyBins - 1)));
}

TEST(LatencyTally, GivesPercentilesToTheBinAndTheExactMax) {
  LatencyTally tally;
  EXPECT_TRUE(std::isnan(tally.percentileUs(50)));
  std::uint32_t counts[kLatencyBins] = {};
  // 990 wake-ups at 5.x us, 9 at 300 us, 1 at 20 ms, in two windows.
  counts[latencyBin(5.5)] = 500;
  tally.add(counts, 5.9);
  counts[latencyBin(5.5)] = 490;
  counts[latencyBin(300.0)] = 9;
  counts[latencyBin(20000.0)] = 1;
  tally.add(counts, 20000.0);
  EXPECT_EQ(tally.count(), 1000u);
  EXPECT_DOUBLE_EQ(tally.percentileUs(50), 6.0);
  const double p99 = tally.percentileUs(99.5);
  EXPECT_GT(p99, 300.0);
  EXPECT_LT(p99, 300.0 * 1.045);  // one bin: 2^(1/16) = 4.4 % wide
  EXPECT_DOUBLE_EQ(tally.percentileUs(100), 20000.0);
  EXPECT_DOUBLE_EQ(tally.maxUs(), 20000.0);
}

LiveStatus exampleStatus() {
  LiveStatus live;
  StatusRecord s{};
  s.t_s = 12.25;
  s.phase = 1;
  s.adapting = 1;
  s.e[0] = 1.5e-4;
  s.e[1] = -2.5e-4;
  for (int k = 0; k < kParams; ++k) s.a_hat[k] = 0.1 * (k + 1);
  s.f_main_n[1] = 9.75;
  s.f_shadow_n[1] = 9.5;
  s.f_sensor_n[0] = s.f_sensor_n[1] = s.f_sensor_n[2] = std::nan("");  // no JR3
  s.f_true_n[1] = 10.0;
  s.cycles = 36000;
  s.deadline_misses = 3;
  s.wakeup_bins[latencyBin(7.2)] = 35000;
  s.wakeup_bins[latencyBin(80.0)] = 1000;
  s.wakeup_window_max_us = 412.0;
  live.add(s);
  return live;
}

TEST(StatusJson, CarriesTheForcesAndTheDeadlineStatisticsOfTheWholeRun) {
  Config cfg;
  cfg.phase_names = {"approach", "train", "estimate"};
  const nlohmann::json j = nlohmann::json::parse(statusJson(cfg, exampleStatus()));
  EXPECT_EQ(j["phase_name"], "train");
  EXPECT_DOUBLE_EQ(j["f_true_n"][1].get<double>(), 10.0);
  EXPECT_TRUE(j["f_sensor_n"][0].is_null());  // NaN travels as null
  EXPECT_DOUBLE_EQ(j["wakeup_us"]["p50"].get<double>(), 8.0);
  EXPECT_NEAR(j["wakeup_us"]["p99"].get<double>(), 80.0, 80.0 * 0.045);
  EXPECT_DOUBLE_EQ(j["wakeup_us"]["max"].get<double>(), 412.0);
  EXPECT_EQ(j["wakeup_us"]["count"], 36000u);
  EXPECT_EQ(j["deadline_misses"], 3u);
  EXPECT_EQ(statusJson(cfg, LiveStatus{}), "{\"t_s\":null}");
}

TEST(WatchScreen, ShowsPhaseTrackingErrorParametersForcesAndDeadlines) {
  Config cfg;
  cfg.phase_names = {"approach", "train", "estimate"};
  const std::string screen = renderWatchScreen(statusJson(cfg, exampleStatus()), "/tmp/x.sock");
  for (const char* part : {"t 12.25 s", "phase 1 train", "adapting", "1.500e-04", "-2.500e-04", "a9     0.9000",
                           "9.750", "9.500", "10.000", "p50 8 us", "max 412.0 us", "misses 3"}) {
    EXPECT_NE(screen.find(part), std::string::npos) << part << " missing from\n" << screen;
  }
  // The sensor row: no JR3, so dashes rather than numbers.
  const std::size_t sensor = screen.find("sensor (JR3)");
  ASSERT_NE(sensor, std::string::npos);
  EXPECT_EQ(screen.substr(sensor, screen.find('\n', sensor) - sensor).find('.'), std::string::npos);
  EXPECT_NE(renderWatchScreen("{\"t_s\":null}", "/s").find("not running yet"), std::string::npos);
  EXPECT_NE(renderWatchScreen("{garbage", "/s").find("unreadable"), std::string::npos);
}


// The summary's timing histograms (issue 21, for the report): every count lands in one
// log bin, the bins tile [0, inf) without gaps, and none is narrower than the fine bins.
TEST(TimingHistogram, LogBinsKeepEveryCountAndTileTheRange) {
  TimingHistogram h(0.5, 1000.0);
  for (int i = 0; i < 1000; ++i) h.add(3.0 + 0.01 * i);  // 3 .. 13 us
  h.add(250.0);
  h.add(5000.0);  // overflow
  const TimingHistogram::LogBins bins = h.logBins();
  ASSERT_FALSE(bins.count.empty());
  std::uint64_t total = 0;
  for (std::size_t k = 0; k < bins.count.size(); ++k) {
    total += bins.count[k];
    EXPECT_LT(bins.lower_us[k], bins.upper_us[k]);
    if (k > 0) EXPECT_DOUBLE_EQ(bins.lower_us[k], bins.upper_us[k - 1]);
    if (std::isfinite(bins.upper_us[k])) EXPECT_GE(bins.upper_us[k] - bins.lower_us[k], 0.5 - 1e-12);
  }
  EXPECT_EQ(total, h.count());
  EXPECT_DOUBLE_EQ(bins.lower_us.front(), 0.0);  // 3 us lies in the first bin, [0, 4)
  EXPECT_TRUE(std::isinf(bins.upper_us.back()));
  EXPECT_EQ(bins.count.back(), 1u);               // the overflow
  EXPECT_EQ(bins.count.front(), 100u);            // 3.00 .. 3.99 us
  // The 250 us sample: in the bin that holds 250.
  bool found = false;
  for (std::size_t k = 0; k < bins.count.size(); ++k)
    if (bins.lower_us[k] <= 250.0 && 250.0 < bins.upper_us[k]) found = bins.count[k] == 1;
  EXPECT_TRUE(found);
  EXPECT_TRUE(TimingHistogram().logBins().count.empty());
}

}  // namespace
}  // namespace armd
