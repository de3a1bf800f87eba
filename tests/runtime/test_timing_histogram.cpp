// The real-time loop's timing histograms (issue 27): log-spaced bins of a few kB instead of
// 100k linear ones, with each percentile within one bin of the exact one, and the max and
// mean exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "armd/runtime/realtime_loop.hpp"
#include "armd/runtime/timing_histogram.hpp"

namespace armd {
namespace {

// The p-th percentile as the histogram defines it: the smallest sample with at least
// p % of the samples at or below it.
double exactPercentile(std::vector<double> sorted, double p) {
  std::sort(sorted.begin(), sorted.end());
  const double target = p / 100.0 * static_cast<double>(sorted.size());
  const std::size_t rank = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(target)));
  return sorted[std::min(rank, sorted.size()) - 1];
}

struct Case {
  const char* name;
  double resolution_us, max_us;
  double median_us, spread;  // log-normal samples: median and sigma of the log
};

void expectWithinOneBin(const Case& c, std::uint32_t seed) {
  TimingHistogram h(c.resolution_us, c.max_us);
  std::mt19937_64 rng(seed);
  std::lognormal_distribution<double> dist(std::log(c.median_us), c.spread);
  std::vector<double> samples;
  double sum_us = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double us = dist(rng);
    samples.push_back(us);
    sum_us += us;
    h.add(us);
  }
  const double max_us = *std::max_element(samples.begin(), samples.end());
  EXPECT_EQ(h.max(), max_us) << c.name;
  EXPECT_NEAR(h.mean(), sum_us / samples.size(), 1e-9 * sum_us / samples.size()) << c.name;
  EXPECT_EQ(h.count(), samples.size());
  for (double p : {1.0, 10.0, 50.0, 90.0, 99.0, 99.9, 99.99, 100.0}) {
    const double exact = exactPercentile(samples, p);
    const double got = h.percentile(p);
    if (exact >= c.max_us) {  // in the overflow: the max itself, as before issue 27
      EXPECT_EQ(got, max_us) << c.name << " p" << p;
      continue;
    }
    const double width = h.binWidthUs(exact);
    EXPECT_GE(got, exact * (1.0 - 1e-12)) << c.name << " p" << p;  // a bin's upper edge
    EXPECT_LE(got, exact + width * (1.0 + 1e-12)) << c.name << " p" << p << " exact " << exact;
    EXPECT_LE(got, max_us) << c.name << " p" << p;
    // One bin: the linear resolution below 64 w, 2.2 % of the value above.
    EXPECT_LE(width, std::max(c.resolution_us, exact * (std::exp2(1.0 / 32) - 1.0)) * (1.0 + 1e-9)) << c.name;
  }
}

TEST(TimingHistogram, PercentilesLieWithinOneBinOfTheExactOnesAcrossRanges) {
  // The loop's two histograms (compute: 0.05 us up to 5 ms; wake-up: 0.5 us up to 50 ms),
  // with samples in their linear bins, across the change to log bins, in the log bins and
  // past the top (the overflow: the max).
  const Case cases[] = {
      {"compute, sub-microsecond", 0.05, 5000.0, 0.7, 0.3},
      {"compute, across 3.2 us", 0.05, 5000.0, 3.0, 0.5},
      {"compute, tens of us", 0.05, 5000.0, 20.0, 0.4},
      {"compute, wide tail into the overflow", 0.05, 5000.0, 50.0, 2.0},
      {"wake-up, tens of us", 0.5, 50000.0, 31.0, 0.3},
      {"wake-up, stalls of ms", 0.5, 50000.0, 2000.0, 1.5},
      {"small top, all linear", 1.0, 40.0, 10.0, 0.8},
  };
  std::uint32_t seed = 1;
  for (const Case& c : cases) expectWithinOneBin(c, seed++);
}

// add() finds the log bin from the mantissa's bits and a table; it must agree with the
// definition, bin = 64 + floor(32 log2(us / 64 w)), everywhere in the range.
TEST(TimingHistogram, TheLogBinOfEverySampleIsTheOneLog2Gives) {
  const double w = 0.05;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> octaves(0.0, std::log2(5000.0 / (64 * w)));
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    const double us = 64 * w * std::exp2(octaves(rng));
    const double bins = 32 * std::log2(us / (64 * w));
    if (std::abs(bins - std::round(bins)) < 1e-9) continue;  // on an edge: either side is right
    const double upper = std::min(64 * w * std::exp2((std::floor(bins) + 1) / 32), 5000.0);
    TimingHistogram h(w, 5000.0);
    h.add(us);
    h.add(1e9);  // so that the median is the sample's bin's upper edge, not the max
    ASSERT_NEAR(h.percentile(50), upper, 1e-9 * upper) << us;
    ++checked;
  }
  EXPECT_GT(checked, 190000);
}

TEST(TimingHistogram, EdgesAndOddSamples) {
  TimingHistogram h(0.05, 5000.0);
  EXPECT_EQ(h.percentile(50), 0.0);  // empty
  EXPECT_EQ(h.mean(), 0.0);
  EXPECT_NEAR(h.binWidthUs(1.0), 0.05, 1e-12);
  EXPECT_NEAR(h.binWidthUs(3.19), 0.05, 1e-12);
  EXPECT_NEAR(h.binWidthUs(3.2), 3.2 * (std::exp2(1.0 / 32) - 1.0), 1e-12);
  EXPECT_TRUE(std::isinf(h.binWidthUs(5000.0)));
  h.add(1.02);
  EXPECT_DOUBLE_EQ(h.percentile(50), 1.02);  // the bin's upper edge 1.05, cut to the max
  h.add(-3.0);                               // counted in the first bin
  h.add(NAN);
  EXPECT_EQ(h.count(), 3u);
  EXPECT_DOUBLE_EQ(h.percentile(1), 0.05);
  h.add(1e9);  // overflow: the percentiles there are the max
  EXPECT_EQ(h.percentile(100), 1e9);
  EXPECT_EQ(h.max(), 1e9);
}

TEST(TimingHistogram, IsAFewKilobytesInsideTheObject) {
  // Before issue 27: two vectors of 100000 uint64_t bins (800 kB each) behind 64-byte objects.
  EXPECT_LE(sizeof(TimingHistogram), 4096u);
  EXPECT_LE(sizeof(RealtimeLoop), 3 * 4096u);
}

}  // namespace
}  // namespace armd
