// The HAL backends, read and opened in one place: `hal.backend: sim` (the simulated arm)
// `hal.backend: mujoco` (the arm in MuJoCo, when built with libmujoco-dev) and, when built
// with comedilib, `hal.backend: comedi` (the rig).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "armd/core/types.hpp"
#include "armd/scoring/compliance_scoring.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/hal.hpp"
#include "sim/plant.hpp"

namespace armd {

// What a simulated plant knows of itself, for scoring (never seen by the controller).
struct PlantTruth {
  Vec9 a_true = Vec9::Zero();                // parameters of the plant
  sim::FrictionModel friction[kJoints];      // the plant's joint friction [N m]
  double dry_friction_band_rad_s[kJoints] = {0.0, 0.0};  // |v| below: not scored (a step there)
  double torque_constant_ratio[kJoints] = {1.0, 1.0};  // true Km / the controller's Km
  std::vector<PushWindow> pushes;            // scripted pushes
  WallContactSettings wall;                  // the virtual wall, if any
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const char* name() const = 0;

  // Looks at the devices without moving anything: lines for the log; false if unusable.
  virtual bool describe(std::vector<std::string>* /*lines*/) const { return true; }

  // Opens the HAL; nullptr with a message naming the device when it cannot.
  virtual std::unique_ptr<Hal> open(std::string* error) const = 0;

  // The plant's truth when the plant is simulated, nullptr on the rig.
  virtual const PlantTruth* truth() const = 0;

  // armd zero: every output to 0 V. False with a message naming the device.
  virtual bool zeroOutputs(std::vector<std::string>* lines, std::string* error) const = 0;
  // armd probe (the rig only): the report lines; returns the exit code.
  virtual int probe(const Config& /*cfg*/, double /*seconds*/, double /*sweep_deg*/,
                    std::vector<std::string>* lines) const {
    lines->push_back("armd probe reads the rig's counters: it needs hal.backend: comedi");
    return 2;
  }
};

// Reads the section of `hal.backend` (and validates the others present), and sets
// config.realtime_clock (a hardware backend always runs on the real-time thread).
// Throws ConfigError naming file, key and line.
std::unique_ptr<Backend> readBackend(LoadedConfig* loaded);

// armd zero (issue 18): reads hal.comedi alone from the composed tree (composeConfigTree),
// so that an error elsewhere in the configuration cannot keep the outputs from being
// zeroed, and writes 0 V to every analogue output (calibrated where a calibration file
// exists) and the heartbeat line low. Throws ConfigError for a bad hal.comedi.
bool zeroComediOutputs(LoadedConfig* loaded, std::vector<std::string>* lines, std::string* error);

}  // namespace armd
