// armd zero and armd probe (docs/rig.md): the configuration is read and validated as for a
// run, then the backend does the one job and the process exits.
#include <spdlog/spdlog.h>

#include "armd/app.hpp"
#include "armd/runtime/config.hpp"
#include "backends.hpp"
#include "signals.hpp"

namespace armd {

namespace {

// Reads the configuration and its backend; nullptr (after the message) on a bad input.
std::unique_ptr<Backend> readRigBackend(const CliOptions& options, LoadedConfig* loaded, int* exit_code) {
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e [%^%l%$] %v");
  try {
    loadConfig(options.config_paths, options.overrides, loaded);
    return readBackend(loaded);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    *exit_code = kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("internal error while reading the configuration: {}", e.what());
    *exit_code = kExitInternal;
  }
  return nullptr;
}

}  // namespace

int runZero(const CliOptions& options) {
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e [%^%l%$] %v");
  LoadedConfig loaded;
  std::vector<std::string> lines;
  std::string error;
  bool ok = false;
  try {  // hal.comedi alone: nothing else in the files can keep the outputs from 0 V
    composeConfigTree(options.config_paths, options.overrides, &loaded);
    ok = zeroComediOutputs(&loaded, &lines, &error);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    spdlog::error("internal error while reading the configuration: {}", e.what());
    return kExitInternal;
  }
  for (const std::string& line : lines) spdlog::info("{}", line);
  if (!ok) {
    spdlog::error("{} (exit {})", error, static_cast<int>(kExitHardware));
    return kExitHardware;
  }
  return kExitCompleted;
}

int runProbe(const CliOptions& options) {
  installSignalHandlers();  // Ctrl-C ends the probe early; the outputs stay at 0 V
  LoadedConfig loaded;
  int code = kExitCompleted;
  const std::unique_ptr<Backend> backend = readRigBackend(options, &loaded, &code);
  if (!backend) return code;
  spdlog::warn("armd probe: the DRIVES MUST BE OFF (disabled or unpowered); the outputs are held at 0 V");
  spdlog::info("for {:.0f} s: turn each joint by hand about {:.0f} deg in its +q direction, then back to the start",
               options.probe_seconds, options.probe_sweep_deg);
  std::vector<std::string> lines;
  code = backend->probe(loaded.config, options.probe_seconds, options.probe_sweep_deg, &lines);
  for (const std::string& line : lines) {
    if (code == kExitCompleted) spdlog::info("{}", line);
    else spdlog::error("{}", line);
  }
  if (code == kExitCompleted) spdlog::info("armd probe: both joints plausible");
  else spdlog::error("armd probe: not plausible or not readable (exit {})", code);
  return code;
}

}  // namespace armd
