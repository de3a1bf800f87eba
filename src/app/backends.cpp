#include "backends.hpp"

#include "sim/sim_backend.hpp"
#include "sim/sim_config.hpp"
#ifdef ARMD_HAVE_COMEDI
#include "comedi/comedi_backend.hpp"
#include "comedi/comedi_settings.hpp"
#endif

namespace armd {

namespace {

class SimulatedArm final : public Backend {
 public:
  explicit SimulatedArm(const sim::SimSettings& settings) : settings_(settings) {
    truth_.a_true = settings.plant.a_true;
    for (int i = 0; i < kJoints; ++i) {
      truth_.friction[i] = settings.plant.friction[i];
      truth_.torque_constant_ratio[i] = settings.true_km_nm_per_a[i] / settings.drive[i].km_nm_per_a;
    }
    for (const sim::Push& p : settings.pushes) truth_.pushes.push_back({p.start_s, p.rise_s, p.hold_s});
    truth_.wall.enabled = settings.plant.wall.enabled;
    truth_.wall.point_m = settings.plant.wall.point_m;
    truth_.wall.normal = settings.plant.wall.normal;
  }
  const char* name() const override { return "sim"; }
  std::unique_ptr<Hal> open(std::string* /*error*/) const override {
    return std::make_unique<sim::SimBackend>(settings_);
  }
  const PlantTruth* truth() const override { return &truth_; }

 private:
  sim::SimSettings settings_;
  PlantTruth truth_;
};

#ifdef ARMD_HAVE_COMEDI
class ComediRig final : public Backend {
 public:
  explicit ComediRig(const comedi::ComediSettings& settings) : settings_(settings) {}
  const char* name() const override { return "comedi"; }
  bool describe(std::vector<std::string>* lines) const override {
    bool ok = false;
    const std::string found = comedi::describeComediDevices(settings_, &ok);
    for (std::size_t start = 0; start < found.size();) {
      const std::size_t end = found.find('\n', start);
      lines->push_back(found.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return ok;
  }
  std::unique_ptr<Hal> open(std::string* error) const override { return comedi::openComediHal(settings_, error); }
  const PlantTruth* truth() const override { return nullptr; }

 private:
  comedi::ComediSettings settings_;
};
#endif

}  // namespace

std::unique_ptr<Backend> readBackend(LoadedConfig* loaded) {
  Config& cfg = loaded->config;
  // The sim section is read on every backend: a rig config may not carry one (the
  // reader says so), and the simulated clock setting comes from it.
  const sim::SimSettings sim_settings = sim::readSimSettings(simSection(*loaded), cfg);
  cfg.realtime_clock = sim_settings.realtime_clock;
  if (cfg.backend == "sim") {
#ifdef ARMD_HAVE_COMEDI
    if (loaded->comedi_node || loaded->jr3_node) {  // validated even when unused
      comedi::readComediSettings(comediSection(*loaded), jr3Section(*loaded), cfg);
    }
#endif
    return std::make_unique<SimulatedArm>(sim_settings);
  }
#ifdef ARMD_HAVE_COMEDI
  auto rig = std::make_unique<ComediRig>(comedi::readComediSettings(comediSection(*loaded), jr3Section(*loaded), cfg));
  cfg.realtime_clock = true;  // the rig always runs on the real-time thread
  return rig;
#else
  throw ConfigError(cfg.source_file + ": hal.backend: this armd was built without the comedi backend "
                    "(-DARMD_WITH_COMEDI=OFF)");
#endif
}

}  // namespace armd
