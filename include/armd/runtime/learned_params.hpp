// The learned parameters: a_hat, the RBF coefficients and the hinge terms, with a format
// version, their dimensions and the configuration they came from (YAML, written atomically).
#pragma once

#include <string>
#include <vector>

#include "armd/core/adaptive_controller.hpp"

namespace armd {

constexpr int kLearnedParamsFormat = 1;
// Limits on what a learned-parameter file may hold: the same as controller.initial_a_hat,
// and friction torques far beyond what the drives can produce (~70 N m) are corrupt.
constexpr double kMaxAHat = 1e3;
constexpr double kMaxLearnedTorqueNm = 1e3;

struct LearnedParams {
  Vec9 a_hat = Vec9::Zero();
  RbfLattice lattice[kJoints];
  std::vector<double> rbf[kJoints];
  double hinge[kJoints][2] = {{0, 0}, {0, 0}};
  // The presliding distance the hinge terms were learned with (controller.hinge.presliding_rad,
  // from armd identify --presliding): part of the model, applied with it on load.
  double presliding_rad[kJoints] = {0, 0};
  bool desired_path_feedforward = false;  // controller.hinge.feedforward the model was learned with
  // estimator.torque_scale of the training's configuration (from armd identify's overlay,
  // issue 28 item 6): true Km / the controller's Km per joint, calibrated against the JR3.
  // Saved beside the friction parameters; absent: uncalibrated.
  bool torque_scale_calibrated = false;
  Vec2 torque_scale = Vec2::Ones();
  std::string source_config;
  std::string armd_version;
  double trained_s = 0.0;  // adaptation time that produced them
};

LearnedParams captureLearnedParams(const AdaptiveController& controller, const std::string& source_config,
                                   double trained_s);

std::string learnedParamsToYaml(const LearnedParams& params);

// Atomic write; throws std::runtime_error naming the path.
void saveLearnedParams(const std::string& path, const LearnedParams& params);

// Reads and checks a learned-parameter file: format version, dimensions, finite values,
// no unknown keys. Throws ConfigError naming the file, line and key.
LearnedParams loadLearnedParams(const std::string& path);

// Installs loaded parameters; throws ConfigError if the RBF lattice differs from the one
// the controller was configured with.
void applyLearnedParams(const LearnedParams& params, const std::string& path, AdaptiveController* controller);

}  // namespace armd
