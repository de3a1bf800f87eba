// Histogram of durations in microseconds (issue 27): kLinearBins bins of the resolution w
// from 0, then kBinsPerOctave log-spaced bins per factor of two up to max_us, and one
// overflow count beyond. Fixed storage of a few kB inside the object (no allocation at
// all); add() is O(1) and noexcept; percentiles are read outside the cycle. A percentile
// is the upper edge of its bin (at most the max), so it lies within one bin of the exact
// one: w below 64 w, 2.2 % of the value above. The max and the mean are exact.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace armd {

class TimingHistogram {
 public:
  static constexpr int kLinearBins = 64;      // [0, w), [w, 2 w), ... [63 w, 64 w)
  static constexpr int kBinsPerOctave = 32;   // above 64 w: each bin 2^(1/32) = 2.2 % wide
  static constexpr int kMaxOctaves = 11;      // 64 w .. 131072 w: max_us is cut to 131072 w
  static constexpr int kMaxBins = kLinearBins + kBinsPerOctave * kMaxOctaves;

  explicit TimingHistogram(double resolution_us = 0.05, double max_us = 5000.0);
  void add(double us) noexcept;
  double percentile(double p) const;  // 0..100; bin upper edge, or the max if it overflowed
  double max() const { return max_us_seen_; }
  double mean() const { return count_ == 0 ? 0.0 : sum_us_ / static_cast<double>(count_); }
  std::uint64_t count() const { return count_; }
  // The width of the bin that holds `us` (infinity for the overflow): a percentile's error bound.
  double binWidthUs(double us) const;

  // The counts re-binned for the summary's histogram (read outside the cycle): one bin
  // [0, 8 w), then kLogBinsPerOctave per factor of two (19 % wide), w the resolution; always
  // at least one linear bin wide, so none is empty for lack of resolution. Trimmed to the
  // first and last non-empty bin; the overflow lies in a last bin without upper edge.
  static constexpr int kLogBinsPerOctave = 4;
  struct LogBins {
    std::vector<double> lower_us, upper_us;  // the last upper edge is +inf for the overflow
    std::vector<std::uint64_t> count;
  };
  LogBins logBins() const;

 private:
  int binOf(double us) const noexcept;  // bins_used_ for the overflow
  double lowerEdgeUs(int bin) const;    // bin bins_used_: max_us_
  static int summaryBinOf(int bin);

  double resolution_us_;
  double max_us_;
  int bins_used_;  // regular bins covering [0, max_us_)
  std::array<std::uint64_t, kMaxBins + 1> counts_{};  // + the overflow
  std::uint64_t count_ = 0;
  double max_us_seen_ = 0.0;
  double sum_us_ = 0.0;
};

}  // namespace armd
