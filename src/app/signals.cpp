#include "signals.hpp"

#include <pthread.h>

#include <cstdlib>
#include <exception>

#include "armd/app.hpp"
#include "armd/runtime/hal.hpp"

namespace armd {

namespace {

volatile std::sig_atomic_t g_signal = 0;

// The hardware in use, for a last zero-volts write when the process dies abnormally.
Hal* volatile g_emergency_hal = nullptr;

extern "C" void onStopSignal(int sig) { g_signal = sig; }

// Runs on the alternate signal stack (a stack overflow leaves no room on the thread's own).
// The flag first: a control thread still between computing and writing its command then
// writes zero too (hal.hpp), whatever this handler interrupted.
extern "C" void onFatalSignal(int sig) {
  emergencyZero(g_emergency_hal);  // best effort: the outputs must not stay on, nor come back
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void onTerminate() {
  emergencyZero(g_emergency_hal);
  std::abort();
}

alignas(16) unsigned char g_main_signal_stack[kSignalStackBytes];

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

}  // namespace

void installSignalHandlers() {
  g_signal = 0;
  for (int sig : kStopSignals) std::signal(sig, onStopSignal);
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);  // a file-size limit makes write() fail (EFBIG): the output policy handles it
  useAlternateSignalStack(g_main_signal_stack, sizeof g_main_signal_stack);
  struct sigaction fatal{};
  fatal.sa_handler = onFatalSignal;
  fatal.sa_flags = SA_ONSTACK;  // every thread with an alternate stack handles it there
  sigemptyset(&fatal.sa_mask);
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) sigaction(sig, &fatal, nullptr);
  std::set_terminate(onTerminate);
}

int pendingSignal() { return g_signal; }

void setEmergencyHal(Hal* hal) { g_emergency_hal = hal; }

int signalExitCode(int sig) {
  if (sig == SIGINT) return kExitSigint;
  if (sig == SIGTERM) return kExitSigterm;
  return 128 + sig;
}

const char* signalReason(int sig) {
  switch (sig) {
    case SIGINT: return "sigint";
    case SIGHUP: return "sighup";
    case SIGQUIT: return "sigquit";
    default: return "sigterm";
  }
}

StopSignalsBlocked::StopSignalsBlocked() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : kStopSignals) sigaddset(&set, sig);
  pthread_sigmask(SIG_BLOCK, &set, &old_);
}

StopSignalsBlocked::~StopSignalsBlocked() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

}  // namespace armd
