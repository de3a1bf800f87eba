// The flight recorder: the full state of the last cycles (>= 1 s) in a ring allocated once
// at configure time, written by the control cycle every cycle without allocation, and
// dumped as fault_ring.csv after a fault, safety or deadline stop (docs/config.md,
// "Outputs"). Plain, trivially copyable records; the ring is read only after the control
// thread has stopped.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "armd/core/types.hpp"

namespace armd {

// One cycle. SI units; NaN where the cycle ended before the value was known.
struct FlightRecord {
  std::uint64_t cycle;                 // index of the step() call since start()
  double t_s;                          // run time of the sample
  double sample_time_s[kJoints];       // HAL sample clock of each joint
  double dt_s[kJoints];                // each joint's sample interval
  std::uint32_t counter_raw[kJoints];  // raw counter registers
  double monitor_v[kJoints];           // current-monitor volts
  double q[kJoints], dq[kJoints];      // estimated joint state
  double q_d[kJoints], dq_d[kJoints];  // desired (modified by the admittance loop)
  double e[kJoints];                   // tracking error q - q_d
  double tau_cmd_nm[kJoints];          // controller torque
  double command_v[kJoints];           // volts handed to the HAL
  double tau_measured_nm[kJoints];     // from the current monitors (2-45)
  double f_main_n[3], f_shadow_n[3];   // force estimates, world frame
  double wakeup_latency_us;            // real-time thread only (NaN in virtual time)
  double compute_us;                   // real-time thread only
  std::int32_t phase;
  std::int32_t adapting;               // 1 while the adaptation law runs
  std::int32_t test_mode;              // 1 with the test gains
  std::int32_t clamped;                // output limited by arm.output_limit_v
  std::int32_t output_written;         // 1 if this cycle's command went to the HAL
  std::uint32_t fault_flags;           // FaultFlag bits set in this cycle (0 = none)
};
static_assert(std::is_trivially_copyable_v<FlightRecord>);

class FlightRecorder {
 public:
  // Allocates room for `capacity` cycles (not real-time).
  void configure(std::size_t capacity);
  void clear() noexcept {
    next_ = 0;
    total_ = 0;
  }
  // Real-time: the slot for cycle `cycle`, overwriting the oldest, blank (NaN values,
  // phase -1, no flags) until the cycle fills it in place.
  FlightRecord& beginCycle(std::uint64_t cycle) noexcept {
    FlightRecord& r = ring_[next_];
    r = blank_;
    r.cycle = cycle;
    next_ = next_ + 1 == ring_.size() ? 0 : next_ + 1;
    ++total_;
    return r;
  }
  // The latest record (after at least one beginCycle()).
  FlightRecord& latest() noexcept { return ring_[next_ == 0 ? ring_.size() - 1 : next_ - 1]; }
  std::size_t capacity() const noexcept { return ring_.size(); }
  std::size_t size() const noexcept { return total_ < ring_.size() ? static_cast<std::size_t>(total_) : ring_.size(); }
  std::uint64_t total() const noexcept { return total_; }
  // Oldest first: i in [0, size()).
  const FlightRecord& at(std::size_t i) const noexcept {
    const std::size_t start = total_ < ring_.size() ? 0 : next_;
    return ring_[(start + i) % ring_.size()];
  }

 private:
  std::vector<FlightRecord> ring_;
  FlightRecord blank_{};
  std::size_t next_ = 0;
  std::uint64_t total_ = 0;
};

// fault_ring.csv's text: a units header and one row per recorded cycle, oldest first.
std::string flightRecorderCsv(const FlightRecorder& recorder);
// The same written atomically to `path`. Returns "" or the error.
std::string writeFlightRecorderCsv(const std::string& path, const FlightRecorder& recorder);

}  // namespace armd
