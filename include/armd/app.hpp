// The armd program: command line, configuration, backend, run, outputs (SPEC 13).
#pragma once

#include <string>
#include <vector>

namespace armd {

// Exit codes (SPEC 13, README).
enum ExitCode : int {
  kExitCompleted = 0,
  kExitInternal = 1,
  kExitConfig = 2,
  kExitHardware = 3,
  kExitSafety = 4,
  kExitOutput = 5,  // the run ended normally, but an output could not be written after motion began
  kExitSigint = 130,
  kExitSigterm = 143,
};

// What the command line asks for.
enum class CliCommand {
  kRun,   // armd --config FILE [--check] ...
  kCtl,   // armd ctl [--socket PATH] COMMAND
  kZero,  // armd zero --config FILE: every output to 0 V, then exit
  kProbe, // armd probe --config FILE: counters and up/down lines read while turned by hand
  kHelp,
  kVersion,
};

struct CliOptions {
  CliCommand command = CliCommand::kRun;
  // kRun
  std::vector<std::string> config_paths;  // --config, repeatable: later files override earlier ones
  std::vector<std::string> overrides;  // --set dotted.key=value
  std::string log_dir;                 // --log-dir, overrides run.log_dir
  bool check_only = false;
  bool replace_outputs = false;        // --replace: remove an earlier run's outputs in the log dir
  // kCtl
  std::string socket_path = "/tmp/armd-sim.sock";
  std::string ctl_command;
  int watch_frames = 0;                // ctl watch --frames: stop after N screens (0: until the run ends)
  // kProbe
  double probe_seconds = 30.0;
  double probe_sweep_deg = 90.0;
  int ctl_timeout_ms = 5000;           // --timeout: no reply within it is an error (exit 3)
};

// Parses argv; returns false with a message for a usage error.
bool parseCommandLine(int argc, char** argv, CliOptions* options, std::string* error);

std::string usageText();

// Runs `armd --config ...` and returns its exit code. Never throws.
int runArmd(const CliOptions& options);

// armd ctl: sends one command to a running daemon, prints the reply; the exit code.
int runControlClient(const CliOptions& options);

// armd zero / armd probe on the configured backend (docs/rig.md); the exit code.
int runZero(const CliOptions& options);
int runProbe(const CliOptions& options);

// The whole program behind main(): parse, dispatch, exit code.
int armdMain(int argc, char** argv);

}  // namespace armd
