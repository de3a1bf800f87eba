// The deadline policy (realtime.deadline_tolerance_us, max_consecutive_misses,
// hard_limit_us), applied to one time line of cycles. Pure bookkeeping: the caller measures
// and passes each cycle's lateness, so the same rules judge the real-time thread's
// CLOCK_MONOTONIC times and the HAL's sample clock (virtual or real).
//
// lateness_s of a cycle is the worst of
//   - its wake-up against its release (sampling jitter),
//   - its output against its deadline, release + period (a read or a computation that stalled),
//   - the interval since the previous output, minus one period (a gap the controller would
//     otherwise integrate as one step).
// A cycle later than the tolerance is a miss; releases skipped by re-phasing after an
// overrun are misses too. Stop when one cycle is later than the hard limit, or when
// max_consecutive_misses misses come in a row.
#pragma once

#include <cstdint>

namespace armd {

struct DeadlineLimits {
  double tolerance_s = 50e-6;
  double hard_limit_s = 1e-3;
  std::uint64_t max_consecutive_misses = 10;
};

enum class DeadlineVerdict { kOnTime, kMiss, kStopHardLimit, kStopConsecutive };

class DeadlinePolicy {
 public:
  void configure(const DeadlineLimits& limits) noexcept {
    limits_ = limits;
    reset();
  }
  void reset() noexcept {
    misses_ = consecutive_ = max_consecutive_ = 0;
    worst_lateness_s_ = 0.0;
  }

  // One cycle; `skipped_releases` are the releases the schedule jumped over after it.
  DeadlineVerdict check(double lateness_s, std::uint64_t skipped_releases = 0) noexcept {
    if (lateness_s > worst_lateness_s_) worst_lateness_s_ = lateness_s;
    const bool late = lateness_s > limits_.tolerance_s || skipped_releases > 0;
    if (late) {
      const std::uint64_t n = (lateness_s > limits_.tolerance_s ? 1 : 0) + skipped_releases;
      misses_ += n;
      consecutive_ += n;
      if (consecutive_ > max_consecutive_) max_consecutive_ = consecutive_;
    } else {
      consecutive_ = 0;
    }
    if (lateness_s > limits_.hard_limit_s) return DeadlineVerdict::kStopHardLimit;
    if (consecutive_ >= limits_.max_consecutive_misses) return DeadlineVerdict::kStopConsecutive;
    return late ? DeadlineVerdict::kMiss : DeadlineVerdict::kOnTime;
  }

  std::uint64_t misses() const noexcept { return misses_; }
  std::uint64_t consecutive() const noexcept { return consecutive_; }
  std::uint64_t maxConsecutive() const noexcept { return max_consecutive_; }
  double worstLatenessS() const noexcept { return worst_lateness_s_; }
  const DeadlineLimits& limits() const noexcept { return limits_; }

 private:
  DeadlineLimits limits_;
  std::uint64_t misses_ = 0, consecutive_ = 0, max_consecutive_ = 0;
  double worst_lateness_s_ = 0.0;
};

}  // namespace armd
