// The fatal-signal path: a stack overflow still zeroes the outputs (the handler runs on
// the alternate signal stack), and once it has, no backend writes a command again.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "../../src/app/signals.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/hal.hpp"
#include "sim/sim_backend.hpp"
#include "sim/sim_config.hpp"
#include "../support/test_util.hpp"

namespace armd {
namespace {

int g_report_fd = -1;

// A HAL whose writeZero() reports, through a pipe (write(2) is async-signal-safe), that it
// ran and whether later outputs were already blocked.
class ReportingHal final : public Hal {
 public:
  const char* name() const override { return "reporting"; }
  HalResult read(RawInputs&) noexcept override { return HalResult::success(); }
  HalResult rereadCounter(int, std::uint32_t&) noexcept override { return HalResult::success(); }
  HalResult write(const Vec2&) noexcept override { return HalResult::success(); }
  void writeZero() noexcept override {
    const char c = outputsBlocked() ? 'B' : 'Z';
    if (::write(g_report_fd, &c, 1) != 1) _exit(3);
  }
};

__attribute__((noinline)) int recurse(int depth) {
  volatile char frame[4096];
  frame[0] = static_cast<char>(depth);
  return recurse(depth + 1) + frame[0];  // not a tail call: every level keeps its frame
}

// Runs `body` in a child with the handlers installed; returns what writeZero reported
// ("" if it never ran) and the signal that ended the child.
std::string inChild(void (*body)(), int* term_signal) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    g_report_fd = fds[1];
    static ReportingHal hal;
    installSignalHandlers();
    setEmergencyHal(&hal);
    body();
    _exit(0);
  }
  ::close(fds[1]);
  std::string got;
  char c;
  while (::read(fds[0], &c, 1) == 1) got += c;
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  *term_signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return got;
}

TEST(FatalSignals, AStackOverflowStillZeroesTheOutputsAndBlocksLaterOnes) {
  int sig = 0;
  const std::string got = inChild([] { recurse(0); }, &sig);
  EXPECT_EQ(sig, SIGSEGV);
  // Twice: the second zero after the bounded wait for the control thread's acknowledgement
  // (none comes here), in case a stored command went out after the first (issue 18).
  EXPECT_EQ(got, "BB") << "the handler must run (on the alternate stack) and block outputs before zeroing";
}

TEST(FatalSignals, WithoutTheAlternateStackTheOverflowWouldSkipTheZeroing) {
  // The control experiment: the same overflow with the alternate stack switched off.
  int sig = 0;
  const std::string got = inChild(
      [] {
        stack_t off{};
        off.ss_flags = SS_DISABLE;
        sigaltstack(&off, nullptr);
        recurse(0);
      },
      &sig);
  EXPECT_EQ(sig, SIGSEGV);
  EXPECT_EQ(got, "");
}

TEST(FatalSignals, AfterTheHandlerZeroedTheSimulatedBackendWritesOnlyZero) {
  EXPECT_EXIT(
      {
        LoadedConfig loaded;
        loadConfig(test::sourcePath("config/sim_train.yaml"), {}, &loaded);
        sim::SimBackend hal(sim::readSimSettings(simSection(loaded), loaded.config));
        hal.write(Vec2(2.0, -2.0));
        const bool before = hal.lastCommandVolts() == Vec2(2.0, -2.0);
        blockOutputs();  // what the fatal handler does first
        hal.write(Vec2(2.0, -2.0));
        std::exit(before && hal.lastCommandVolts() == Vec2::Zero() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace armd
