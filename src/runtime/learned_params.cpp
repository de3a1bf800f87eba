#include "armd/runtime/learned_params.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "armd/runtime/config.hpp"
#include "armd/runtime/input_file.hpp"
#include "armd/runtime/outputs.hpp"
#include "armd/runtime/yaml_reader.hpp"

namespace armd {

LearnedParams captureLearnedParams(const AdaptiveController& controller, const std::string& source_config,
                                   double trained_s) {
  LearnedParams p;
  p.a_hat = controller.aHat();
  for (int i = 0; i < kJoints; ++i) {
    const RbfNetwork& net = controller.rbf(i);
    p.lattice[i] = net.lattice();
    p.rbf[i].resize(net.nodeCount());
    for (int n = 0; n < net.nodeCount(); ++n) p.rbf[i][n] = net.coefficient(n);
    p.hinge[i][0] = controller.hinge(i).positive();
    p.hinge[i][1] = controller.hinge(i).negative();
    p.presliding_rad[i] = controller.settings().hinge.presliding_rad[i];
  }
  p.desired_path_feedforward = controller.settings().hinge.desired_path_feedforward;
  p.source_config = source_config;
  p.armd_version = ARMD_VERSION;
  p.trained_s = trained_s;
  return p;
}

std::string learnedParamsToYaml(const LearnedParams& p) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("armd learned parameters: a_hat of (A-17), RBF friction networks, hinge terms");
  out << YAML::BeginMap;
  out << YAML::Key << "armd_learned_params" << YAML::Value << kLearnedParamsFormat;
  out << YAML::Key << "armd_version" << YAML::Value << p.armd_version;
  out << YAML::Key << "source_config" << YAML::Value << p.source_config;
  out << YAML::Key << "trained_s" << YAML::Value << p.trained_s;
  out << YAML::Key << "parameters" << YAML::Value << kParams;
  out << YAML::Key << "joints" << YAML::Value << kJoints;
  out << YAML::Key << "hinge_feedforward" << YAML::Value << (p.desired_path_feedforward ? "desired" : "measured");
  if (p.torque_scale_calibrated) {
    out << YAML::Key << "torque_scale" << YAML::Value << YAML::Flow << YAML::BeginSeq << p.torque_scale[0]
        << p.torque_scale[1] << YAML::EndSeq;
  }
  out << YAML::Key << "a_hat" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int k = 0; k < kParams; ++k) out << p.a_hat[k];
  out << YAML::EndSeq;
  for (int i = 0; i < kJoints; ++i) {
    out << YAML::Key << ("joint" + std::to_string(i + 1)) << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "rbf_h" << YAML::Value << p.lattice[i].h;
    out << YAML::Key << "rbf_k_min" << YAML::Value << p.lattice[i].k_min;
    out << YAML::Key << "rbf_k_max" << YAML::Value << p.lattice[i].k_max;
    out << YAML::Key << "rbf_coefficients_nm" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double c : p.rbf[i]) out << c;
    out << YAML::EndSeq;
    out << YAML::Key << "hinge_nm" << YAML::Value << YAML::Flow << YAML::BeginSeq << p.hinge[i][0]
        << p.hinge[i][1] << YAML::EndSeq;
    out << YAML::Key << "presliding_rad" << YAML::Value << p.presliding_rad[i];
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void saveLearnedParams(const std::string& path, const LearnedParams& params) {
  writeFileAtomic(path, learnedParamsToYaml(params));
}

LearnedParams loadLearnedParams(const std::string& path) {
  YAML::Node root = loadYamlFile(path, kMaxParamsFileBytes, "learned-parameter file");
  ConfigSource source;
  source.files = {path};
  YamlSection top(source, root, "", source.effective);
  LearnedParams p;
  if (!top.has("armd_learned_params")) top.fail("armd_learned_params", "missing: not an armd learned-parameter file");
  const int format = top.integer("armd_learned_params", 0, Range::between(0, 1000));
  if (format != kLearnedParamsFormat) {
    top.fail("armd_learned_params", "format " + std::to_string(format) + " is not supported (expected " +
                                        std::to_string(kLearnedParamsFormat) + ")");
  }
  p.armd_version = top.text("armd_version", "");
  p.source_config = top.text("source_config", "");
  p.trained_s = top.number("trained_s", 0.0, Range::nonNegative());
  if (!top.has("parameters")) top.fail("parameters", "missing dimension");
  if (top.integer("parameters", 0, Range::any()) != kParams) top.fail("parameters", "expected 9 parameters");
  if (!top.has("joints")) top.fail("joints", "missing dimension");
  if (top.integer("joints", 0, Range::any()) != kJoints) top.fail("joints", "expected 2 joints");
  p.desired_path_feedforward =
      top.choice("hinge_feedforward", "measured", {"measured", "desired"}) == "desired";  // absent before issue 28
  p.torque_scale_calibrated = top.has("torque_scale");  // absent: uncalibrated (and before issue 28 item 6)
  p.torque_scale = top.vec2("torque_scale", p.torque_scale, Range::between(kMinTorqueScale, kMaxTorqueScale));
  if (!top.has("a_hat")) top.fail("a_hat", "missing");
  // The same limits as the configuration's controller.initial_a_hat (issue 11).
  const std::vector<double> a = top.numbers("a_hat", {}, kParams, Range::between(-kMaxAHat, kMaxAHat));
  for (int k = 0; k < kParams; ++k) p.a_hat[k] = a[k];
  for (int i = 0; i < kJoints; ++i) {
    const std::string key = "joint" + std::to_string(i + 1);
    if (!top.has(key)) top.fail(key, "missing");
    const YamlSection j = top.section(key);
    p.lattice[i].h = j.requiredNumber("rbf_h", Range::between(0.1, 1000.0));
    if (!j.has("rbf_k_min")) j.fail("rbf_k_min", "missing");
    if (!j.has("rbf_k_max")) j.fail("rbf_k_max", "missing");
    p.lattice[i].k_min = j.integer("rbf_k_min", 0, Range::between(-1000, 1000));
    p.lattice[i].k_max = j.integer("rbf_k_max", 0, Range::between(-1000, 1000));
    const int nodes = p.lattice[i].nodeCount();
    if (nodes < 1 || nodes > kMaxRbfNodes) j.fail("rbf_k_max", "lattice size out of range");
    const YAML::Node c = j.raw("rbf_coefficients_nm");
    if (!c || !c.IsSequence()) j.fail("rbf_coefficients_nm", "missing or not a list");
    p.rbf[i] = j.numbers("rbf_coefficients_nm", {}, static_cast<std::size_t>(nodes),
                         Range::between(-kMaxLearnedTorqueNm, kMaxLearnedTorqueNm));
    const std::vector<double> h =
        j.numbers("hinge_nm", {0.0, 0.0}, 2, Range::between(-kMaxLearnedTorqueNm, kMaxLearnedTorqueNm));
    p.hinge[i][0] = h[0];
    p.hinge[i][1] = h[1];
    p.presliding_rad[i] = j.number("presliding_rad", 0.0, Range::between(0.0, 0.01));  // absent before issue 28
    j.finish();
  }
  top.finish();
  return p;
}

void applyLearnedParams(const LearnedParams& p, const std::string& path, AdaptiveController* controller) {
  for (int i = 0; i < kJoints; ++i) {
    const RbfLattice& want = controller->rbf(i).lattice();
    if (want.h != p.lattice[i].h || want.k_min != p.lattice[i].k_min || want.k_max != p.lattice[i].k_max) {
      throw ConfigError(path + ": joint" + std::to_string(i + 1) + ": RBF lattice (h " +
                        fmt::format("{}", p.lattice[i].h) + ", k " + std::to_string(p.lattice[i].k_min) + ".." +
                        std::to_string(p.lattice[i].k_max) + ") does not match controller.rbf (h " +
                        fmt::format("{}", want.h) + ", k " + std::to_string(want.k_min) + ".." +
                        std::to_string(want.k_max) + ")");
    }
  }
  controller->setAHat(p.a_hat);
  for (int i = 0; i < kJoints; ++i) {
    for (int n = 0; n < controller->rbf(i).nodeCount(); ++n) controller->rbf(i).setCoefficient(n, p.rbf[i][n]);
    controller->hinge(i).set(p.hinge[i][0], p.hinge[i][1]);
    controller->setPresliding(i, p.presliding_rad[i]);  // the model's, whatever the config says
  }
  controller->setDesiredPathFeedforward(p.desired_path_feedforward);
}

}  // namespace armd
