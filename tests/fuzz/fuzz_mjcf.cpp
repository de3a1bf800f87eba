// libFuzzer target: the MJCF reader (issue 18). armd reads the model and the files it
// references itself (regular files within caps, into MuJoCo's VFS), MuJoCo compiles it, and
// armd checks the arm's layout and that the model can exist. Whatever is accepted must be
// an arm armd can simulate: finite parameters and positive link lengths.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "armd/runtime/yaml_reader.hpp"
#include "fuzz_support.hpp"
#include "mujoco/mujoco_arm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = armd::fuzz::scratchFile("arm.xml", std::string(reinterpret_cast<const char*>(data), size));
  try {
    const armd::mujoco::ModelPtr model = armd::mujoco::loadModel(path);
    const armd::mujoco::ArmLayout layout = armd::mujoco::describeArm(model.get(), path);
    if (!(layout.links.l1_m > 0.0) || !(layout.links.l2_m > 0.0)) std::abort();
    for (int k = 0; k < armd::kParams; ++k) {
      if (!std::isfinite(layout.parameters.a[k])) std::abort();
    }
  } catch (const armd::ConfigError&) {
    return 0;
  }
  return 0;
}
