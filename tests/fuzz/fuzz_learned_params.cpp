// libFuzzer target: the learned-parameter loader (issue 11), then applying what it accepted
// to a controller configured with the default lattice. Refusals must be ConfigErrors.
#include <cstdint>
#include <string>

#include "armd/runtime/config.hpp"
#include "armd/runtime/learned_params.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      armd::fuzz::scratchFile("learned.yaml", std::string(reinterpret_cast<const char*>(data), size));
  try {
    const armd::LearnedParams p = armd::loadLearnedParams(path);
    armd::AdaptiveController controller;
    armd::ControllerSettings settings;
    if (controller.configure(settings)) armd::applyLearnedParams(p, path, &controller);
  } catch (const armd::ConfigError&) {
  }
  return 0;
}
