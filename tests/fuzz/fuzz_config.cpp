// libFuzzer target: the configuration loader with --set overrides (issue 11). The input is
// a YAML file, optionally followed by a line "%%" and one --set assignment per line. Every
// input must either load or be refused with a ConfigError; anything else (another
// exception, a crash, a sanitizer report) is a bug.
#include <unistd.h>

#include <cstdint>
#include <string>
#include <vector>

#include "armd/runtime/config.hpp"
#include "fuzz_support.hpp"
#include "sim/sim_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find("\n%%\n");
  const std::string yaml = input.substr(0, split);
  std::vector<std::string> sets;
  if (split != std::string::npos) {
    const std::string tail = input.substr(split + 4);
    std::size_t pos = 0;
    while (pos <= tail.size() && sets.size() < 8) {
      const std::size_t nl = tail.find('\n', pos);
      sets.push_back(tail.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos));
      if (nl == std::string::npos) break;
      pos = nl + 1;
    }
  }
  const std::string path = armd::fuzz::scratchFile("config.yaml", yaml);
  try {
    armd::LoadedConfig loaded;
    armd::loadConfig(path, sets, &loaded);
    armd::sim::readSimSettings(armd::simSection(loaded), loaded.config);
  } catch (const armd::ConfigError&) {
    // refused with a message: fine
  }
  return 0;
}
