// The hard real-time control thread (issue 5): SCHED_FIFO at the configured priority,
// optional CPU affinity, locked memory and a pre-faulted stack, woken by absolute
// clock_nanosleep on CLOCK_MONOTONIC every period; it runs the very ControlCycle::step()
// that virtual time runs. Each cycle's wake-up latency and compute time go into fixed
// histograms. The deadline policy (deadline_policy.hpp) judges every cycle end to end: its
// wake-up against its release, its output against its deadline (release + period), and the
// interval since the previous output; releases skipped after an overrun are misses too.
// Too many misses in a row, or one cycle later than the hard limit, is a safe stop. Operator commands arrive and
// status leaves through SPSC queues; nothing in the loop allocates, locks or logs.
#pragma once

#include <pthread.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "armd/runtime/config.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/deadline_policy.hpp"
#include "armd/runtime/records.hpp"
#include "armd/runtime/spsc_queue.hpp"
#include "armd/runtime/timing_histogram.hpp"

namespace armd {

// Locks current and future memory (mlockall). Returns "" on success, else what is missing.
std::string lockAllMemory();

// Checks before anything is written or started: can memory be locked without limit, and
// can a thread get SCHED_FIFO at `priority`? Returns "" or what is missing.
std::string probeMemoryLock();
std::string probeRealtimeScheduling(int priority);

// Asks the kernel to keep CPUs out of deep idle states while the returned file descriptor
// is open (/dev/cpu_dma_latency, as cyclictest does). -1 if it could not (not fatal).
int holdCpuDmaLatency(int microseconds);

struct RealtimeResult {
  CycleStatus status = CycleStatus::kRunning;
  bool deadline_stop = false;          // the deadline policy stopped the run
  bool stop_requested = false;         // requestStop() (signal) ended it
  std::uint64_t cycles = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t max_consecutive_misses = 0;
  std::uint64_t overruns = 0;          // wake-up + compute beyond the period
  double worst_latency_us = 0.0;       // wake-up latency
  double worst_lateness_us = 0.0;      // end to end (deadline_policy.hpp)
  const char* deadline_what = "";      // why the deadline policy stopped the run
  long minor_faults_after_warmup = -1; // on the control thread, between warm-up and the end
  bool realtime_scheduling = false;    // SCHED_FIFO was granted
};

class RealtimeLoop {
 public:
  RealtimeLoop(const RealtimeSettings& settings, double rate_hz, ControlCycle& cycle,
               SpscQueue<CommandRequest>& commands, SpscQueue<CommandReply>& replies,
               SpscQueue<StatusRecord>& status);
  RealtimeLoop(const RealtimeLoop&) = delete;
  RealtimeLoop& operator=(const RealtimeLoop&) = delete;
  ~RealtimeLoop();

  // Starts the control thread. With policy enforce, a missing SCHED_FIFO privilege is an
  // error (message says which); with warn, the thread runs with normal scheduling.
  bool start(std::string* error, std::vector<std::string>* warnings);

  void requestStop() noexcept { stop_.store(true, std::memory_order_relaxed); }
  bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
  void join();

  const RealtimeResult& result() const { return result_; }  // after join()
  const TimingHistogram& wakeupLatencyUs() const { return wakeup_us_; }
  const TimingHistogram& computeUs() const { return compute_us_; }

  // Test hook, called on the control thread: 1 after warm-up, 2 when the loop ends.
  void setThreadHook(void (*hook)(int event)) { hook_ = hook; }

 private:
  static void* threadMain(void* self);
  void run() noexcept;

  RealtimeSettings settings_;
  double period_ns_;
  ControlCycle& cycle_;
  SpscQueue<CommandRequest>& commands_;
  SpscQueue<CommandReply>& replies_;  // the mode machine's verdict on each
  SpscQueue<StatusRecord>& status_;
  TimingHistogram wakeup_us_{0.5, 50000.0};
  TimingHistogram compute_us_{0.05, 5000.0};
  std::uint32_t status_bins_[kLatencyBins] = {};  // wake-ups since the last status record
  double status_window_max_us_ = 0.0;
  DeadlinePolicy deadlines_;
  std::vector<unsigned char> signal_stack_;  // the control thread's alternate signal stack
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  RealtimeResult result_;
  pthread_t thread_{};
  bool joinable_ = false;
  void (*hook_)(int) = nullptr;
};

}  // namespace armd
