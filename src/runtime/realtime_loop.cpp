#include "armd/runtime/realtime_loop.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <fcntl.h>
#include <linux/capability.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <iterator>
#include <cmath>
#include <cstring>

namespace armd {

namespace {

constexpr long kNsPerS = 1000000000L;

void addNs(timespec* t, long ns) {
  t->tv_nsec += ns;
  while (t->tv_nsec >= kNsPerS) {
    t->tv_nsec -= kNsPerS;
    ++t->tv_sec;
  }
}

double diffNs(const timespec& a, const timespec& b) {  // a - b
  return static_cast<double>(a.tv_sec - b.tv_sec) * 1e9 + static_cast<double>(a.tv_nsec - b.tv_nsec);
}

long minorFaultsThisThread() {
  rusage u;
  return getrusage(RUSAGE_THREAD, &u) == 0 ? u.ru_minflt : -1;
}

// Touches the stack the loop will use, so that no page fault happens in the cycle.
__attribute__((noinline)) void prefaultStack(int kib) {
  constexpr int kMax = 64 * 1024;
  volatile unsigned char buffer[kMax];
  const int bytes = std::min(kib, 64) * 1024;
  for (int i = 0; i < bytes; i += 4096) buffer[i] = 0;
  buffer[bytes - 1] = 0;
  asm volatile("" : : "r"(buffer) : "memory");
}

}  // namespace

bool hasEffectiveCapability(int capability) {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &header, data) != 0) return false;
  return (data[capability / 32].effective & (1u << (capability % 32))) != 0;
}

void* probeThread(void*) { return nullptr; }

bool useAlternateSignalStack(void* buffer, std::size_t bytes) noexcept {
  stack_t ss{};
  ss.ss_sp = buffer;
  ss.ss_size = bytes;
  ss.ss_flags = 0;
  return sigaltstack(&ss, nullptr) == 0;
}

std::string probeMemoryLock() {
  // With MCL_FUTURE and a small RLIMIT_MEMLOCK, mlockall succeeds but later allocations
  // fail (realtime.md): refuse that up front unless the process may lock without limit.
  rlimit limit{};
  if (hasEffectiveCapability(CAP_IPC_LOCK)) return "";
  if (getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      limit.rlim_cur < (static_cast<rlim_t>(256) << 20)) {
    return "RLIMIT_MEMLOCK is " + std::to_string(limit.rlim_cur >> 20) +
           " MiB, too small to lock armd's memory (needs CAP_IPC_LOCK, LimitMEMLOCK=infinity in the systemd unit, "
           "or 'ulimit -l unlimited')";
  }
  return "";
}

std::string probeRealtimeScheduling(int priority) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
  sched_param param{};
  param.sched_priority = priority;
  pthread_attr_setschedparam(&attr, &param);
  pthread_t probe;
  const int rc = pthread_create(&probe, &attr, &probeThread, nullptr);
  pthread_attr_destroy(&attr);
  if (rc == 0) {
    pthread_join(probe, nullptr);
    return "";
  }
  return "SCHED_FIFO priority " + std::to_string(priority) + " refused: " + std::strerror(rc) +
         " (needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority: LimitRTPRIO= in the systemd unit, or root)";
}

int holdCpuDmaLatency(int microseconds) {
  if (microseconds < 0) return -1;
  const int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  const std::int32_t value = microseconds;
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::string lockAllMemory() {
  const std::string probe = probeMemoryLock();
  if (!probe.empty()) return probe;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return "";
  return std::string("mlockall failed: ") + std::strerror(errno) +
         " (needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK: LimitMEMLOCK=infinity in the systemd unit, "
         "or 'ulimit -l unlimited')";
}

RealtimeLoop::RealtimeLoop(const RealtimeSettings& settings, double rate_hz, ControlCycle& cycle,
                           SpscQueue<CommandRequest>& commands, SpscQueue<CommandReply>& replies,
                           SpscQueue<StatusRecord>& status)
    : settings_(settings),
      period_ns_(1e9 / rate_hz),
      cycle_(cycle),
      commands_(commands),
      replies_(replies),
      status_(status),
      signal_stack_(kSignalStackBytes) {}

RealtimeLoop::~RealtimeLoop() {
  requestStop();
  join();
}

bool RealtimeLoop::start(std::string* error, std::vector<std::string>* warnings) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, static_cast<std::size_t>(settings_.stack_prefault_kib + 256) * 1024);
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
  sched_param param{};
  param.sched_priority = settings_.priority;
  pthread_attr_setschedparam(&attr, &param);
  if (settings_.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(settings_.cpu, &set);
    pthread_attr_setaffinity_np(&attr, sizeof set, &set);
  }
  int rc = pthread_create(&thread_, &attr, &RealtimeLoop::threadMain, this);
  if (rc == EPERM) {
    const std::string why = "SCHED_FIFO priority " + std::to_string(settings_.priority) +
                            " refused (needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority: LimitRTPRIO= in the "
                            "systemd unit, or run as root)";
    if (settings_.enforce) {
      pthread_attr_destroy(&attr);
      *error = why + "; realtime.policy is enforce";
      return false;
    }
    warnings->push_back(why + "; running with normal scheduling (realtime.policy warn)");
    pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
    rc = pthread_create(&thread_, &attr, &RealtimeLoop::threadMain, this);
  } else if (rc == 0) {
    result_.realtime_scheduling = true;
  }
  pthread_attr_destroy(&attr);
  if (rc != 0) {
    *error = std::string("cannot start the control thread: ") + std::strerror(rc);
    return false;
  }
  joinable_ = true;
  return true;
}

void RealtimeLoop::join() {
  if (joinable_) {
    pthread_join(thread_, nullptr);
    joinable_ = false;
  }
}

void* RealtimeLoop::threadMain(void* self) {
  static_cast<RealtimeLoop*>(self)->run();
  return nullptr;
}

void RealtimeLoop::run() noexcept {
  // The thread's previous alternate stack comes back when the loop ends: whoever set it (a
  // sanitizer's runtime does, per thread) frees it at thread exit, and must find its own.
  struct RestoreSignalStack {
    stack_t previous{};
    RestoreSignalStack() { sigaltstack(nullptr, &previous); }
    ~RestoreSignalStack() { sigaltstack(&previous, nullptr); }
  } restore_signal_stack;
  useAlternateSignalStack(signal_stack_.data(), signal_stack_.size());  // the fatal handler's (signals.hpp)
  prefaultStack(settings_.stack_prefault_kib);
  const long period_ns = static_cast<long>(std::llround(period_ns_));
  const double period_us = period_ns_ / 1000.0;
  const std::uint64_t warmup_cycles = 1000;
  const std::uint64_t status_every =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(0.1e9 / period_ns_)));  // 10 Hz
  deadlines_.configure(deadlineLimits(settings_));
  long faults_at_warmup = -1;
  timespec next;
  clock_gettime(CLOCK_MONOTONIC, &next);
  timespec previous_done{};
  bool have_previous = false;
  CycleStatus status = CycleStatus::kRunning;
  while (!stop_.load(std::memory_order_relaxed)) {
    addNs(&next, period_ns);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
    }
    timespec woke;
    clock_gettime(CLOCK_MONOTONIC, &woke);
    const double latency_us = diffNs(woke, next) / 1000.0;

    CommandRequest request;
    while (commands_.tryPop(request)) {
      const CommandVerdict verdict = cycle_.applyCommand(request.command);
      replies_.tryPush(CommandReply{request.sequence, request.command, verdict.admitted ? 1 : 0, cycle_.mode(),
                                    verdict.reason});
    }
    status = cycle_.step();

    timespec done;
    clock_gettime(CLOCK_MONOTONIC, &done);
    const double compute_us = diffNs(done, woke) / 1000.0;
    // End to end: the worst of the wake-up, the output against release + period, and the
    // interval since the previous output beyond one period.
    const double since_release_ns = diffNs(done, next);
    const double output_late_us = since_release_ns / 1000.0 - period_us;
    const double gap_late_us = have_previous ? diffNs(done, previous_done) / 1000.0 - period_us : 0.0;
    const double lateness_us = std::max(latency_us, std::max(output_late_us, gap_late_us));
    previous_done = done;
    have_previous = true;
    // After an overrun, re-phase instead of running missed cycles back to back; the
    // releases jumped over are missed deadlines.
    std::uint64_t skipped = 0;
    if (since_release_ns > period_ns_) {
      skipped = static_cast<std::uint64_t>(since_release_ns / period_ns_);
      next = done;
    }
    const DeadlineVerdict verdict = deadlines_.check(lateness_us * 1e-6, skipped);

    ++result_.cycles;
    wakeup_us_.add(latency_us);
    ++status_bins_[latencyBin(latency_us)];
    if (latency_us > status_window_max_us_) status_window_max_us_ = latency_us;
    compute_us_.add(compute_us);
    if (latency_us > result_.worst_latency_us) result_.worst_latency_us = latency_us;
    if (latency_us + compute_us > period_us) ++result_.overruns;
    result_.deadline_misses = deadlines_.misses();
    result_.max_consecutive_misses = deadlines_.maxConsecutive();
    result_.worst_lateness_us = deadlines_.worstLatenessS() * 1e6;
    const bool deadline_stop = status == CycleStatus::kRunning && (verdict == DeadlineVerdict::kStopHardLimit ||
                                                                   verdict == DeadlineVerdict::kStopConsecutive);
    cycle_.noteTiming(latency_us, compute_us, deadline_stop);
    if (result_.cycles == warmup_cycles) {
      faults_at_warmup = minorFaultsThisThread();
      if (hook_) hook_(1);
    }
    if (result_.cycles % status_every == 0) {
      StatusRecord s;
      cycle_.fillStatus(&s);
      s.deadline_misses = result_.deadline_misses;
      s.overruns = result_.overruns;
      s.last_wakeup_latency_us = latency_us;
      s.last_compute_us = compute_us;
      std::copy(std::begin(status_bins_), std::end(status_bins_), std::begin(s.wakeup_bins));
      s.wakeup_window_max_us = status_window_max_us_;
      if (status_.tryPush(s)) {  // a full queue: the counts ride on the next record
        std::fill(std::begin(status_bins_), std::end(status_bins_), 0u);
        status_window_max_us_ = 0.0;
      }
    }
    if (status != CycleStatus::kRunning) {
      // The cycle's own check on the sample clock (a stalled read) is a deadline stop too.
      if ((cycle_.stats().faults & kFaultDeadline) != 0) {
        result_.deadline_stop = true;
        result_.deadline_what = "sample interval beyond one period plus realtime.hard_limit_us";
      }
      break;
    }
    if (deadline_stop) {
      cycle_.safeStop();
      result_.deadline_stop = true;
      result_.deadline_what = verdict == DeadlineVerdict::kStopHardLimit
                                  ? "a cycle later than realtime.hard_limit_us (wake-up, output or interval)"
                                  : "deadline misses in a row reached realtime.max_consecutive_misses";
      status = CycleStatus::kSafetyStop;
      break;
    }
  }
  cycle_.safeStop();  // zero outputs within one cycle of the stop
  if (status == CycleStatus::kRunning) result_.stop_requested = true;
  result_.status = status;
  if (faults_at_warmup >= 0) result_.minor_faults_after_warmup = minorFaultsThisThread() - faults_at_warmup;
  if (hook_) hook_(2);
  finished_.store(true, std::memory_order_release);
}

}  // namespace armd
