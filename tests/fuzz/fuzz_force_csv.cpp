// libFuzzer target: the force CSV reader (issue 11). Whatever it accepts must be a profile
// with strictly increasing, non-negative times and bounded forces; the script then answers
// finite forces at any time, forwards and backwards.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "armd/runtime/yaml_reader.hpp"
#include "sim/external_force.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<armd::sim::ForceSample> profile;
  try {
    profile = armd::sim::parseForceCsv(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv");
  } catch (const armd::ConfigError&) {
    return 0;
  }
  for (std::size_t i = 0; i < profile.size(); ++i) {
    if (!(profile[i].t_s >= 0.0) || (i > 0 && !(profile[i].t_s > profile[i - 1].t_s))) std::abort();
    if (!(profile[i].f_n.cwiseAbs().maxCoeff() <= armd::sim::kMaxExternalForceN)) std::abort();
  }
  armd::sim::ExternalForceScript script;
  const double t0 = profile.front().t_s, t1 = profile.back().t_s;
  script.setProfile(profile);
  for (double x : {0.5, 0.0, 1.0, 0.25, 2.0, -1.0, 0.75}) {
    const armd::Vec3 f = script.at(t0 + x * (t1 - t0));
    if (!f.allFinite() || f.cwiseAbs().maxCoeff() > armd::sim::kMaxExternalForceN * (1 + 1e-12)) std::abort();
  }
  return 0;
}
