// Saturation of one joint's output (safety.max_saturated_s, saturation_window_s,
// max_saturated_fraction): a run of saturated cycles without a break, or saturated at the
// same limit (+ or -) in a fraction of the cycles of a sliding window. The window catches
// an output that clips on the peaks of an oscillation pushed to one side, such as a dither
// on a blocked joint: the run never lasts, the share does. Chatter that clips both sides
// (the rig-like dynamic test: 29 % at most on one side) is not a stop. Allocation-free.
#pragma once

#include <bitset>
#include <cstdint>

namespace armd {

constexpr int kMaxSaturationWindowCycles = 1 << 16;  // safety.saturation_window_s at run.rate_hz

enum class SaturationVerdict { kOk, kStopRun, kStopWindow };

class SaturationMonitor {
 public:
  // max_run_cycles: a longer run stops; window_cycles (<= kMaxSaturationWindowCycles) and
  // max_window_cycles: that many at one limit within the window stop.
  void configure(std::uint64_t max_run_cycles, std::uint64_t window_cycles, std::uint64_t max_window_cycles) noexcept {
    max_run_ = max_run_cycles;
    window_ = window_cycles < 1 ? 1 : window_cycles > kMaxSaturationWindowCycles ? kMaxSaturationWindowCycles
                                                                                 : window_cycles;
    max_window_ = max_window_cycles;
    reset();
  }
  void reset() noexcept {
    run_ = 0;
    pos_ = 0;
    for (int side = 0; side < 2; ++side) {
      ring_[side].reset();
      in_window_[side] = 0;
    }
  }
  // One cycle: saturated or not, and on which side (the sign of the command).
  SaturationVerdict update(bool saturated, bool positive) noexcept {
    run_ = saturated ? run_ + 1 : 0;
    const std::size_t slot = static_cast<std::size_t>(pos_ % window_);
    const int side = !saturated ? -1 : positive ? 0 : 1;
    for (int s = 0; s < 2; ++s) {
      if (ring_[s][slot]) --in_window_[s];
      ring_[s][slot] = s == side;
      if (s == side) ++in_window_[s];
    }
    ++pos_;
    if (run_ > max_run_) return SaturationVerdict::kStopRun;
    if (side >= 0 && in_window_[side] >= max_window_) return SaturationVerdict::kStopWindow;
    return SaturationVerdict::kOk;
  }
  std::uint64_t inWindow(bool positive) const noexcept { return in_window_[positive ? 0 : 1]; }

 private:
  std::bitset<kMaxSaturationWindowCycles> ring_[2];
  std::uint64_t in_window_[2] = {0, 0};
  std::uint64_t run_ = 0;
  std::uint64_t pos_ = 0;
  std::uint64_t max_run_ = 150;
  std::uint64_t window_ = 600;
  std::uint64_t max_window_ = 300;
};

}  // namespace armd
