// Coarse wake-up latency bins carried by each status record (issue 21): the control thread
// counts its cycles' wake-up latencies into them between two status records, and the
// supervisor sums them into the live deadline statistics that `armd ctl watch` shows.
// Bins are 1 us wide below 64 us, then 16 per octave (4.4 % wide) up to 65.5 ms; the last
// bin takes everything later. Percentiles read from them are bin upper edges.
#pragma once

#include <cmath>
#include <cstdint>

namespace armd {

inline constexpr int kLinearLatencyBins = 64;     // [0, 1), [1, 2), ... [63, 64) us
inline constexpr int kLatencyBinsPerOctave = 16;
inline constexpr int kLatencyOctaves = 10;        // 64 us .. 65.5 ms
inline constexpr int kLatencyBins = kLinearLatencyBins + kLatencyBinsPerOctave * kLatencyOctaves + 1;

// Pure and allocation-free: called once per cycle on the control thread.
inline int latencyBin(double latency_us) noexcept {
  if (!(latency_us > 0.0)) return 0;  // negative (early) or NaN
  if (latency_us < kLinearLatencyBins) return static_cast<int>(latency_us);
  const double octaves = std::log2(latency_us / kLinearLatencyBins);
  const double bin = kLinearLatencyBins + kLatencyBinsPerOctave * octaves;
  return bin < kLatencyBins - 1 ? static_cast<int>(bin) : kLatencyBins - 1;
}

// The latency at the top of bin b; the overflow bin has none (infinity).
inline double latencyBinUpperUs(int b) noexcept {
  if (b < kLinearLatencyBins) return b + 1.0;
  if (b >= kLatencyBins - 1) return INFINITY;
  return kLinearLatencyBins * std::exp2(static_cast<double>(b - kLinearLatencyBins + 1) / kLatencyBinsPerOctave);
}

// The supervisor's running sum of the bins (not used on the control thread).
class LatencyTally {
 public:
  void add(const std::uint32_t counts[kLatencyBins], double window_max_us) noexcept {
    for (int b = 0; b < kLatencyBins; ++b) {
      bins_[b] += counts[b];
      count_ += counts[b];
    }
    if (window_max_us > max_us_) max_us_ = window_max_us;
  }
  // 0..100: the upper edge of the bin holding the p-th percentile; the exact max when that
  // bin is the overflow bin or the top one; NaN before any count.
  double percentileUs(double p) const noexcept {
    if (count_ == 0) return NAN;
    const double rank = p / 100.0 * static_cast<double>(count_);
    std::uint64_t seen = 0;
    for (int b = 0; b < kLatencyBins; ++b) {
      seen += bins_[b];
      if (static_cast<double>(seen) >= rank && seen > 0) {
        const double edge = latencyBinUpperUs(b);
        return edge < max_us_ ? edge : max_us_;
      }
    }
    return max_us_;
  }
  double maxUs() const noexcept { return max_us_; }
  std::uint64_t count() const noexcept { return count_; }

 private:
  std::uint64_t bins_[kLatencyBins] = {};
  std::uint64_t count_ = 0;
  double max_us_ = 0.0;
};

}  // namespace armd
