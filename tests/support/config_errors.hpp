// Loading a configuration, composed of one or more files, for a test: the ConfigError
// message ("" if it loaded), with the sim section parsed too where the backend is sim.
#pragma once

#include <string>
#include <vector>

#include "armd/runtime/config.hpp"
#include "sim/sim_config.hpp"

namespace armd::test {

inline std::string composedLoadError(const std::vector<std::string>& files, const std::vector<std::string>& sets = {}) {
  try {
    LoadedConfig loaded;
    loadConfig(files, sets, &loaded);
    if (loaded.config.backend == "sim") sim::readSimSettings(simSection(loaded), loaded.config);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace armd::test
