// Scores a force estimate against its reference (simulation truth projected by (3-6), or
// the force/torque sensor): per-axis error RMS, max and 95th percentile, RMS while the
// reference is (near) zero, RMS of the error while it is not, and the delay as the lag
// that best aligns estimate and reference (least squares over lags 0..max_lag, refined by
// a parabola). Streaming with fixed memory, so that a daemon can run for days: sums,
// an error histogram for the percentile, and a ring of past references for the lags.
// Non-real-time (the logger thread feeds it).
#pragma once

#include <cstdint>
#include <vector>

#include "armd/runtime/records.hpp"

namespace armd {

struct ForceScore {
  double rms_n[3] = {0, 0, 0};
  double max_n[3] = {0, 0, 0};
  double p95_n[3] = {0, 0, 0};                // to the histogram's bin (2 mN)
  double zero_force_rms_n[3] = {0, 0, 0};     // RMS of the estimate while the reference is ~0
  double nonzero_force_rms_n[3] = {0, 0, 0};  // RMS of the error while it is not
  double delay_ms = 0.0;
  std::size_t samples = 0;
  std::size_t zero_force_samples = 0;
  std::size_t nonzero_force_samples = 0;
};

class ForceScoreAccumulator {
 public:
  // `shadow` scores the f_shadow_n column instead of f_main_n. Allocates once here.
  ForceScoreAccumulator(bool shadow, double rate_hz, double zero_force_below_n, double max_lag_s = 0.2);
  void add(const EstimateRecord& record);
  ForceScore result() const;

 private:
  static constexpr double kBinN = 0.002;
  static constexpr int kBins = 50000;  // errors up to 100 N; beyond counts as overflow

  bool shadow_;
  double dt_;
  double zero_below_;
  int max_lag_;
  ForceScore sums_;  // squared sums in the rms fields until result()
  std::vector<std::uint32_t> histogram_[3];
  std::vector<EstimateRecord> ring_;  // the last max_lag + 1 records
  std::size_t count_ = 0;
  std::vector<double> lag_cost_;
  std::vector<std::uint64_t> lag_pairs_;
};

// Batch form of the same (tests, tools).
ForceScore scoreForceEstimate(const std::vector<EstimateRecord>& records, bool shadow, double rate_hz,
                              double zero_force_below_n, double max_lag_s = 0.2);

}  // namespace armd
