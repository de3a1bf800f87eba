// Histogram of durations in microseconds (issue 27): kLinearBins bins of the resolution w
// from 0, then kBinsPerOctave log-spaced bins per factor of two up to max_us, and one
// overflow count beyond. Fixed storage of a few kB inside the object (no allocation at
// all); add() is O(1) and noexcept; percentiles are read outside the cycle. A percentile
// is the upper edge of its bin (at most the max), so it lies within one bin of the exact
// one: w below 64 w, 2.2 % of the value above. The max and the mean are exact.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace armd {

namespace timing_histogram_detail {  // add()'s table (timing_histogram.cpp says how it works)
constexpr int kCellBits = 7;
constexpr int kMantissaBits = 52;
constexpr std::uint64_t kMantissaMask = (std::uint64_t{1} << kMantissaBits) - 1;
struct OctaveCell {
  int bin;                      // the log bin (0..31 within the octave) at the cell's start
  std::uint64_t next_mantissa;  // the mantissa of the next bin edge, if inside the cell
};
extern const std::array<OctaveCell, 1 << kCellBits> kOctaveCells;
}  // namespace timing_histogram_detail

class TimingHistogram {
 public:
  static constexpr int kLinearBins = 64;      // [0, w), [w, 2 w), ... [63 w, 64 w)
  static constexpr int kBinsPerOctave = 32;   // above 64 w: each bin 2^(1/32) = 2.2 % wide
  static constexpr int kMaxOctaves = 11;      // 64 w .. 131072 w: max_us is cut to 131072 w
  static constexpr int kMaxBins = kLinearBins + kBinsPerOctave * kMaxOctaves;

  explicit TimingHistogram(double resolution_us = 0.05, double max_us = 5000.0);
  void add(double us) noexcept {  // inline: the real-time loop calls it twice a cycle
    ++count_;
    if (us > max_us_seen_) max_us_seen_ = us;
    if (!(us >= 0.0)) us = 0.0;
    sum_us_ += us;
    ++counts_[static_cast<std::size_t>(binOf(us))];
  }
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
  int binOf(double us) const noexcept {  // bins_used_ for the overflow (NaN is mapped to 0 by add())
    namespace d = timing_histogram_detail;
    if (!(us < max_us_)) return bins_used_;
    const double linear = us * bins_per_us_;  // a multiply: a division takes 13-20 cycles
    // Above 64 w: linear / 64 = m 2^octave, m in [1, 2), from its exponent and mantissa bits.
    // Both bins are computed and one is chosen without a branch (wake-ups near 64 w would
    // mispredict it half the time).
    std::uint64_t bits;
    std::memcpy(&bits, &linear, sizeof bits);
    const int octave = static_cast<int>(bits >> d::kMantissaBits) - 1023 - 6;  // 64 = 2^6
    const std::uint64_t mantissa = bits & d::kMantissaMask;
    const d::OctaveCell& cell = d::kOctaveCells[static_cast<std::size_t>(mantissa >> (d::kMantissaBits - d::kCellBits))];
    const int log_bin = kLinearBins + kBinsPerOctave * octave + cell.bin + (mantissa >= cell.next_mantissa ? 1 : 0);
    const int linear_bin = static_cast<int>(linear);
    const int in_log_bins = linear >= kLinearBins ? 1 : 0;  // a ternary of the bins compiles to a branch
    const int capped_log_bin = log_bin < bins_used_ - 1 ? log_bin : bins_used_ - 1;
    return linear_bin + in_log_bins * (capped_log_bin - linear_bin);
  }
  double lowerEdgeUs(int bin) const;    // bin bins_used_: max_us_
  static int summaryBinOf(int bin);

  double resolution_us_;
  double bins_per_us_;  // 1 / resolution_us_
  double max_us_;
  int bins_used_;  // regular bins covering [0, max_us_)
  std::array<std::uint64_t, kMaxBins + 1> counts_{};  // + the overflow
  std::uint64_t count_ = 0;
  double max_us_seen_ = 0.0;
  double sum_us_ = 0.0;
};

}  // namespace armd
