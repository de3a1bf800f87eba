// Signals: stop signals become a safe stop, a crash zeroes the outputs on its way out.
#pragma once

#include <csignal>

namespace armd {

class Hal;

// SIGINT, SIGTERM, SIGHUP, SIGQUIT request a safe stop (pendingSignal() tells which);
// SIGPIPE is ignored; SIGSEGV/SIGBUS/SIGFPE/SIGILL/SIGABRT and std::terminate write zero
// volts through the emergency HAL before the process dies.
void installSignalHandlers();

// The stop signal received since installSignalHandlers(), or 0.
int pendingSignal();

// The HAL a crash must zero (nullptr: none open).
void setEmergencyHal(Hal* hal);

// Exit code and summary reason of a stop by `sig` (130 for SIGINT, 143 for SIGTERM, ...).
int signalExitCode(int sig);
const char* signalReason(int sig);

// Threads started while one of these exists leave the stop signals to the supervisor.
class StopSignalsBlocked {
 public:
  StopSignalsBlocked();
  ~StopSignalsBlocked();
  StopSignalsBlocked(const StopSignalsBlocked&) = delete;
  StopSignalsBlocked& operator=(const StopSignalsBlocked&) = delete;

 private:
  sigset_t old_;
};

}  // namespace armd
