#include "backends.hpp"

#include <cstdio>

#include "sim/sim_backend.hpp"
#include "sim/sim_config.hpp"
#ifdef ARMD_HAVE_MUJOCO
#include "mujoco/mujoco_config.hpp"
#endif
#ifdef ARMD_HAVE_COMEDI
#include "comedi/comedi_backend.hpp"
#include "comedi/comedi_settings.hpp"
#include "comedi/rig_tools.hpp"
#endif
#include <spdlog/spdlog.h>

#include "signals.hpp"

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
  bool zeroOutputs(std::vector<std::string>* lines, std::string* /*error*/) const override {
    lines->push_back("hal.backend sim: the simulated arm has no outputs to zero");
    return true;
  }

 private:
  sim::SimSettings settings_;
  PlantTruth truth_;
};

#ifdef ARMD_HAVE_MUJOCO
// hal.backend mujoco: the arm of mujoco.model, stepped by MuJoCo; its truth from the model.
class MujocoArm final : public Backend {
 public:
  MujocoArm(const mujoco::MujocoPlant& plant, const ControllerSettings& controller)
      : settings_(plant.settings), layout_(plant.layout), jr3_load_kg_(plant.jr3_load_kg) {
    const mujoco::ArmLayout& arm = plant.layout;
    truth_.a_true = arm.parameters.a;
    for (int i = 0; i < kJoints; ++i) {
      // MuJoCo's frictionloss is a (regularised) Coulomb step: fc sign(v) + b v, scored
      // outside the band where the RBF lattice smears the step, |v| < 3/h (docs/mujoco.md).
      sim::FrictionModel& f = truth_.friction[i];
      f.kind = sim::FrictionModel::Kind::kStribeck;
      f.coulomb_nm = f.static_nm = arm.frictionloss_nm[i];
      f.viscous_nm_s_rad = arm.damping_nm_s_rad[i];
      f.smoothing_velocity_rad_s = 1e-4;
      truth_.dry_friction_band_rad_s[i] = arm.frictionloss_nm[i] > 0.0 ? kDryFrictionBandNodes / controller.rbf[i].h : 0.0;
      truth_.torque_constant_ratio[i] = settings_.sensors.true_km_nm_per_a[i] / settings_.sensors.drive[i].km_nm_per_a;
    }
    for (const sim::Push& p : settings_.pushes) truth_.pushes.push_back({p.start_s, p.rise_s, p.hold_s});
    truth_.wall.enabled = settings_.wall.enabled;
    truth_.wall.point_m = settings_.wall.point_m;
    truth_.wall.normal = settings_.wall.normal;
  }
  const char* name() const override { return "mujoco"; }
  bool describe(std::vector<std::string>* lines) const override {
    const Vec9& a = truth_.a_true;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "mujoco model %s: L1 %.4f m, L2 %.4f m, JR3 load %.4f kg; a_true [%.4f %.4f %.4f %.4f %.4f %.4f %.4f "
                  "%.4f %.4f]; damping [%.3f %.3f] N m s/rad, frictionloss [%.3f %.3f] N m; RK4, %d substep(s)",
                  settings_.model_path.c_str(), layout_.links.l1_m, layout_.links.l2_m, jr3_load_kg_, a[0], a[1], a[2],
                  a[3], a[4], a[5], a[6], a[7], a[8], layout_.damping_nm_s_rad[0], layout_.damping_nm_s_rad[1],
                  layout_.frictionloss_nm[0], layout_.frictionloss_nm[1], settings_.substeps);
    lines->push_back(buf);
    return true;
  }
  std::unique_ptr<Hal> open(std::string* error) const override {
    try {
      return std::make_unique<mujoco::MujocoBackend>(settings_);
    } catch (const ConfigError& e) {
      *error = e.what();
      return nullptr;
    }
  }
  const PlantTruth* truth() const override { return &truth_; }
  bool zeroOutputs(std::vector<std::string>* out, std::string* /*error*/) const override {
    out->push_back("hal.backend mujoco: the simulated arm has no outputs to zero");
    return true;
  }

 private:
  static constexpr double kDryFrictionBandNodes = 3.0;
  mujoco::MujocoSettings settings_;
  mujoco::ArmLayout layout_;
  double jr3_load_kg_;
  PlantTruth truth_;
};
#endif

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
  bool zeroOutputs(std::vector<std::string>* lines, std::string* error) const override {
    return comedi::zeroAllOutputs(settings_, lines, error);
  }
  int probe(const Config& cfg, double seconds, double sweep_deg, std::vector<std::string>* lines) const override;

 private:
  comedi::ComediSettings settings_;
};

void printProbeLine(const std::string& line) { spdlog::info("{}", line); }
bool probeInterrupted() { return pendingSignal() != 0; }

int ComediRig::probe(const Config& cfg, double seconds, double sweep_deg, std::vector<std::string>* lines) const {
  comedi::ProbeSettings probe;
  probe.duration_s = seconds;
  probe.sweep_deg = sweep_deg;
  for (int i = 0; i < kJoints; ++i) probe.rad_per_count[i] = cfg.arm.drive[i].radPerCount();
  comedi::JointProbeResult results[kJoints];
  std::string error;
  if (!comedi::probeJoints(settings_, probe, comedi::realSystemCalls(), results, &printProbeLine, &probeInterrupted,
                           &error)) {
    lines->push_back(error);
    return 3;
  }
  bool plausible = true;
  for (const comedi::JointProbeResult& r : results) {
    for (const std::string& v : r.verdict) lines->push_back(v);
    plausible = plausible && r.moved && r.direction_ok && r.scale_ok;
  }
  return plausible ? 0 : 3;
}
#endif

}  // namespace

std::unique_ptr<Backend> readBackend(LoadedConfig* loaded) {
  Config& cfg = loaded->config;
  // The sim section is read on every backend: a rig config may not carry one (the
  // reader says so), and the simulated clock setting comes from it.
  if (cfg.backend == "mujoco") {
#ifdef ARMD_HAVE_MUJOCO
    mujoco::MujocoPlant plant = mujoco::readMujocoSettings(mujocoSection(*loaded), simSection(*loaded), cfg);
    cfg.realtime_clock = plant.settings.sensors.realtime_clock;
    return std::make_unique<MujocoArm>(plant, cfg.controller);
#else
    throw ConfigError(loaded->source.fileOf("hal.backend") + ": hal.backend: this armd was built without the mujoco backend "
                      "(libmujoco-dev not found, or -DARMD_WITH_MUJOCO=OFF)");
#endif
  }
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
  throw ConfigError(loaded->source.fileOf("hal.backend") + ": hal.backend: this armd was built without the comedi backend "
                    "(-DARMD_WITH_COMEDI=OFF)");
#endif
}

bool zeroComediOutputs(LoadedConfig* loaded, std::vector<std::string>* lines, std::string* error) {
  const YAML::Node hal = loaded->root["hal"];
  const std::string backend =
      hal && hal.IsMap() && hal["backend"] && hal["backend"].IsScalar() ? hal["backend"].Scalar() : "sim";
  if (backend != "comedi" && (!loaded->comedi_node || loaded->comedi_node.IsNull())) {
    lines->push_back("hal.backend " + backend + ": simulated, no outputs to zero");
    return true;
  }
  if (!loaded->comedi_node || loaded->comedi_node.IsNull()) {
    throw ConfigError(loaded->source.fileList() + ": hal.comedi: armd zero needs the board (hal.comedi.device)");
  }
#ifdef ARMD_HAVE_COMEDI
  const Config defaults;  // what the settings borrow from elsewhere (rate, limits) does not matter to the zero
  LoadedConfig no_jr3;
  no_jr3.source = loaded->source;
  const comedi::ComediSettings settings =
      comedi::readComediSettings(comediSection(*loaded), jr3Section(no_jr3), defaults);
  return comedi::zeroAllOutputs(settings, lines, error);
#else
  (void)lines;
  *error = "this armd was built without the comedi backend (-DARMD_WITH_COMEDI=OFF)";
  return false;
#endif
}

}  // namespace armd
