// Fixed-bin histogram of durations in microseconds: allocation in the constructor only,
// add() is O(1) and noexcept; percentiles are read outside the cycle.
#pragma once

#include <cstdint>
#include <vector>

namespace armd {

class TimingHistogram {
 public:
  explicit TimingHistogram(double bin_us = 0.05, double max_us = 5000.0);
  void add(double us) noexcept;
  double percentile(double p) const;  // 0..100; bin upper edge, or the max if it overflowed
  double max() const { return max_us_seen_; }
  std::uint64_t count() const { return count_; }
  std::uint64_t countAbove(double us) const;

  // The counts re-binned for the summary's histogram (read outside the cycle): one bin
  // [0, 8 w), then kLogBinsPerOctave per factor of two (19 % wide), w the bin width; always
  // at least one fine bin wide, so none is empty for lack of resolution. Trimmed to the
  // first and last non-empty bin; the overflow lies in a last bin without upper edge.
  static constexpr int kLogBinsPerOctave = 4;
  struct LogBins {
    std::vector<double> lower_us, upper_us;  // the last upper edge is +inf for the overflow
    std::vector<std::uint64_t> count;
  };
  LogBins logBins() const;

 private:
  double bin_us_;
  std::vector<std::uint64_t> bins_;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  double max_us_seen_ = 0.0;
};

}  // namespace armd
