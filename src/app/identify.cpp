// armd identify RUN_DIR (issue 21, docs/identify.md): the base parameters and the friction
// of a logged run by weighted least squares (src/identify), printed beside the adaptive
// estimate and the truth, and written to RUN_DIR/identified.json.
//
// Inputs: RUN_DIR/effective_config.yaml (phases, lattices, hinge settings, the simulated
// plant's truth), control.csv (t_s, phase, adapting, q1_rad, q2_rad, the torque columns),
// params.csv (the adaptive estimate, its last row). Exit codes: 0 done, 2 a missing or
// corrupt input or too little data (nothing written), 5 identified.json could not be
// written (the table was printed), 1 internal error.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armd/app.hpp"
#include "armd/core/kinematics.hpp"
#include "armd/core/torque_scale.hpp"
#include "derived_outputs.hpp"
#include "armd/identify/identification.hpp"
#include "armd/identify/presliding.hpp"
#include "armd/runtime/config.hpp"
#include "armd/scoring/training_scoring.hpp"
#include "backends.hpp"
#include <yaml-cpp/yaml.h>

namespace armd {

namespace {

using Json = nlohmann::ordered_json;

struct InputError {
  std::string message;
};

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (!out.empty() && !out.back().empty() && out.back().back() == '\r') out.back().pop_back();
  return out;
}

double parseNumber(const std::string& text, const std::string& file, std::size_t line, const std::string& column,
                   bool allow_nan = false) {
  if (allow_nan && (text == "nan" || text == "NaN" || text == "-nan")) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw InputError{file + ": line " + std::to_string(line) + ", column " + column + ": '" + text +
                     "' is not a finite number"};
  }
  return v;
}

// Selected columns of a CSV file with a header row; every row must have the header's width.
// allow_nan: a part that is off logs NaN (docs/log_formats.md), read as NaN, not refused.
class CsvColumns {
 public:
  CsvColumns(const std::string& path, const std::vector<std::string>& wanted, bool allow_nan = false) : path_(path) {
    std::ifstream in(path);
    if (!in) throw InputError{path + ": cannot be opened (" + std::strerror(errno) + ")"};
    std::string line;
    if (!std::getline(in, line)) throw InputError{path + ": empty, no header row"};
    const std::vector<std::string> header = splitCsv(line);
    std::vector<int> index;
    for (const std::string& w : wanted) {
      int found = -1;
      for (std::size_t c = 0; c < header.size(); ++c)
        if (header[c] == w) found = static_cast<int>(c);
      if (found < 0) throw InputError{path + ": no column " + w + " in the header"};
      index.push_back(found);
    }
    values_.resize(wanted.size());
    std::size_t line_no = 1;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      const std::vector<std::string> cells = splitCsv(line);
      if (cells.size() != header.size()) {
        throw InputError{path + ": line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                         " fields, the header " + std::to_string(header.size())};
      }
      for (std::size_t k = 0; k < wanted.size(); ++k)
        values_[k].push_back(
            parseNumber(cells[static_cast<std::size_t>(index[k])], path, line_no, wanted[k], allow_nan));
    }
    if (values_.empty() || values_[0].empty()) throw InputError{path + ": no data rows"};
  }
  const std::vector<double>& operator[](std::size_t k) const { return values_[k]; }
  std::size_t rows() const { return values_[0].size(); }

 private:
  std::string path_;
  std::vector<std::vector<double>> values_;
};

double pct(double value, double truth) { return 100.0 * (value - truth) / std::abs(truth); }

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A controller holding a parameter vector's friction part, so that the scoring and the
// evaluation are the controller's own (RbfNetwork::evaluate, HingeFriction::evaluate).
AdaptiveController frictionModel(const ControllerSettings& settings, const identify::ModelLayout& layout,
                                 const Eigen::VectorXd& x) {
  AdaptiveController c;
  c.configure(settings);
  for (int j = 0; j < kJoints; ++j) {
    for (int n = 0; n < layout.rbf[j].nodeCount(); ++n) c.rbf(j).setCoefficient(n, x[layout.rbfColumn(j, n)]);
    if (layout.hinge.enabled) c.hinge(j).set(x[layout.hingeColumn(j, 0)], x[layout.hingeColumn(j, 1)]);
  }
  return c;
}

// The phase of hand pushes the torque scale is fitted on (config/identify_friction.yaml).
constexpr const char* kTorqueScalePhase = "jr3_pushes";

// The torque scale fitted (fitScale below), or why not.
struct ScaleOutcome {
  bool calibrated = false;
  std::string reason;  // why not, where not calibrated
  long period_samples = 0;
  JointTorqueScale joint[kJoints];
};

// --presliding: each joint's presliding distance by the fit's residual over the candidates
// (identify/presliding.hpp), printed, and written as RUN_DIR/friction.yaml: a config overlay
// of controller.hinge.presliding_rad that the rig's training composes (docs/friction.md).
int fitAndWritePresliding(const identify::ModelLayout& layout, const identify::LogSignals& log,
                          const identify::IdentifySettings& settings, const std::string& dir,
                          const std::string& control_path, const ScaleOutcome& scale) {
  identify::PreslidingFit fit;
  std::string error;
  if (!identify::fitPresliding(layout, log, settings, identify::defaultPreslidingCandidates(), &fit, &error)) {
    throw InputError{control_path + ": " + error};
  }
  std::printf("\n  presliding distance x_p (the hinge terms' direction state), training residual [N m]:\n");
  std::printf("    %12s %12s %12s\n", "x_p [rad]", "joint 1", "joint 2");
  for (std::size_t k = 0; k < fit.candidates_rad.size(); ++k) {
    const double x = fit.candidates_rad[k];
    std::printf("    %12s %12.5f %12.5f%s\n", k == 0 ? "0 (step)" : fmt("%.0e", x).c_str(), fit.residual_rms_nm[k][0],
                fit.residual_rms_nm[k][1],
                x == fit.minimum_rad[0] && x == fit.minimum_rad[1] ? "  <- least, both"
                : x == fit.minimum_rad[0]                          ? "  <- least, joint 1"
                : x == fit.minimum_rad[1]                          ? "  <- least, joint 2"
                                                                   : "");
  }
  std::string text =
      "# Written by armd identify --presliding " + dir +
      " (docs/friction.md): each joint's presliding\n"
      "# distance: the candidate whose inverse-dynamics fit left the least torque residual,\n"
      "# where that is an interior minimum, below the velocity step's and at least 10 encoder\n"
      "# counts (0 = not resolved: the velocity step). Compose it after the training config:\n"
      "#   armd --config config/train.yaml --config " + dir + "/friction.yaml\n";
  for (int j = 0; j < kJoints; ++j) {
    text += fmt("#   joint %.0f: ", j + 1.0) + fmt("residual %.5f N m", fit.best_residual_rms_nm[j]) +
            fmt(", velocity step %.5f N m\n", fit.step_residual_rms_nm[j]);
  }
  // Where a presliding distance is resolved, the law's step follows the nominal path too
  // (feedforward desired): the estimators and the law then share one path model. Where none
  // is, the estimators keep the velocity step, and so does the law, so that the hinge terms
  // are learned in the form the estimators evaluate (docs/friction.md gives both runs).
  const bool resolved = fit.best_rad.maxCoeff() > 0.0;
  text += "armd_config: 1\ncontroller:\n  hinge:\n    presliding_rad: [" + fmt("%.17g", fit.best_rad[0]) + ", " +
          fmt("%.17g", fit.best_rad[1]) + "]\n    feedforward: " + (resolved ? "desired" : "measured") + "\n";
  // The JR3 calibration of the estimators' torque (issue 28 item 6), beside the friction:
  // the training carries it into learned_params.yaml.
  if (scale.calibrated) {
    text += "# estimator.torque_scale: true Km / the controller's, fitted against the JR3 in the " +
            std::string(kTorqueScalePhase) + " phase (std. error " + fmt("%.2g", scale.joint[0].ratio_std_error) +
            " / " + fmt("%.2g", scale.joint[1].ratio_std_error) + ", R^2 " + fmt("%.4f", scale.joint[0].r_squared) +
            " / " + fmt("%.4f", scale.joint[1].r_squared) + ")\nestimator:\n  torque_scale: [" +
            fmt("%.6f", scale.joint[0].ratio) + ", " + fmt("%.6f", scale.joint[1].ratio) + "]\n";
  } else {
    text += "# estimator.torque_scale: not calibrated: " + scale.reason + "\n";
    std::fprintf(stderr, "armd identify: the torque scale is uncalibrated: %s\n", scale.reason.c_str());
  }
  const std::string out_path = dir + "/friction.yaml";
  if (!writeDerivedFile(dir, "friction.yaml", text, "armd identify", &error)) {
    std::fprintf(stderr, "armd identify: %s: not written\n", error.c_str());
    return kExitOutput;
  }
  std::printf("  presliding %.3g / %.3g rad; written: %s\n", fit.best_rad[0], fit.best_rad[1], out_path.c_str());
  return kExitCompleted;
}

// Everything identify reads from a run directory.
struct LoadedRun {
  std::string dir, config_path, control_path;
  bool measured = false;
  LoadedConfig loaded;
  std::unique_ptr<Backend> backend;
  const PlantTruth* truth = nullptr;
  identify::ModelLayout layout;
  std::vector<std::vector<double>> control;  // t_s, phase, adapting, q1, q2, tau1, tau2
  std::size_t rows = 0;
  std::string decimation;  // run.control_log_decimation of the run ("sample" where it predates the key)
  identify::LogSignals log;
  std::map<int, std::size_t> train_phase_rows, validate_phase_rows;
  Eigen::VectorXd x_adaptive;
  // The torque scale's phase (kTorqueScalePhase; -1 none), its motion's period, and why the
  // scale cannot be calibrated from this run ("" while it can).
  int scale_phase = -1;
  double scale_period_s = 0.0;
  std::string scale_reason;
  const Config& cfg() const { return loaded.config; }
};


// effective_config.yaml: phases, lattices, hinge terms, the plant's truth. The learned-
// parameter file it started from is not needed (and may have moved).
void loadRunConfig(LoadedRun* run) {
  run->config_path = run->dir + "/effective_config.yaml";
  if (::access(run->config_path.c_str(), R_OK) != 0) throw InputError{run->config_path + ": " + std::strerror(errno)};
  try {
    loadConfig({run->config_path}, {"params.load=\"\"", "params.save=\"\""}, &run->loaded);
    run->backend = readBackend(&run->loaded);
    // The file as written, not with today's defaults: a log older than the key was sampled.
    const YAML::Node written = YAML::LoadFile(run->config_path);
    const YAML::Node key = written["run"] ? written["run"]["control_log_decimation"] : YAML::Node();
    run->decimation = key && key.IsScalar() ? key.as<std::string>() : "sample";
  } catch (const ConfigError& e) {
    throw InputError{e.what()};
  } catch (const YAML::Exception& e) {
    throw InputError{run->config_path + ": " + e.what()};
  }
  run->truth = run->backend->truth();
  for (int j = 0; j < kJoints; ++j) run->layout.rbf[j] = run->cfg().controller.rbf[j];
  run->layout.hinge = run->cfg().controller.hinge;
}

// control.csv: the logged cycles, on a uniform time grid (no dropped rows).
void loadControl(LoadedRun* run) {
  const std::string tau1 = run->measured ? "tau_measured1_nm" : "tau_cmd1_nm";
  const std::string tau2 = run->measured ? "tau_measured2_nm" : "tau_cmd2_nm";
  run->control_path = run->dir + "/control.csv";
  const CsvColumns control(run->control_path, {"t_s", "phase", "adapting", "q1_rad", "q2_rad", tau1, tau2});
  const std::size_t n = control.rows();
  if (n < 3) throw InputError{run->control_path + ": " + std::to_string(n) + " rows: too few"};
  for (std::size_t k = 0; k < 7; ++k) run->control.push_back(control[k]);
  run->rows = n;
  const std::vector<double>& t = run->control[0];
  const double dt_s = (t[n - 1] - t[0]) / static_cast<double>(n - 1);
  if (!(dt_s > 0.0)) throw InputError{run->control_path + ": column t_s does not increase"};
  for (std::size_t i = 1; i < n; ++i) {
    const double step = t[i] - t[i - 1];
    if (std::abs(step - dt_s) > 0.25 * dt_s) {
      throw InputError{run->control_path + ": line " + std::to_string(i + 2) + ", column t_s: a step of " +
                       std::to_string(step) + " s against the mean " + std::to_string(dt_s) +
                       " s (rows dropped or out of order)"};
    }
  }
  run->log.rate_hz = 1.0 / dt_s;
  run->log.q[0] = run->control[3];
  run->log.q[1] = run->control[4];
  run->log.tau[0] = run->control[5];
  run->log.tau[1] = run->control[6];
}

// Which rows train and validate, and the segments: a new one wherever the phase or the
// adaptation gate changes, so that no filter runs across a boundary (issue 31).
void segmentRows(LoadedRun* run) {
  const Config& cfg = run->cfg();
  const std::size_t n = run->rows;
  identify::LogSignals& log = run->log;
  log.train.assign(n, false);
  log.validate.assign(n, false);
  log.segment.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double pv = run->control[1][i];
    const int phase = static_cast<int>(pv);
    if (pv != phase) throw InputError{run->control_path + ": line " + std::to_string(i + 2) + ", column phase: not an integer"};
    if (i > 0) {
      const bool same = pv == run->control[1][i - 1] && run->control[2][i] == run->control[2][i - 1];
      log.segment[i] = log.segment[i - 1] + (same ? 0 : 1);
    }
    if (phase < 0 || phase >= cfg.plan.count) continue;  // finished, or an operator override
    const PhaseSpec& spec = cfg.plan.phases[phase];
    // Training: the phases that adapt (PhaseSpec::adapts), while adaptation was on (not
    // gated by a detected contact), but for the torque scale's pushes (loadCalibration). Validation: validate: true.
    if (spec.adapts() && run->control[2][i] != 0.0 && cfg.phase_names[phase] != kTorqueScalePhase) {
      log.train[i] = true;
      ++run->train_phase_rows[phase];
    }
    if (spec.validate) {
      log.validate[i] = true;
      ++run->validate_phase_rows[phase];
    }
  }
  if (run->train_phase_rows.empty()) {
    throw InputError{run->control_path + ": no row of a training phase (an adapting phase of " + run->config_path + ")"};
  }
}

// The sinusoids phase's period: that of its lowest frequency, which every other must divide.
double phasePeriodS(const PhaseSpec& spec, const std::string& where) {
  if (spec.type != PhaseType::kSinusoids) {
    throw InputError{where + ": not a sinusoids phase: the torque scale's baseline is the same motion one period away"};
  }
  double f_min = std::numeric_limits<double>::infinity();
  for (int j = 0; j < kJoints; ++j)
    for (int k = 0; k < spec.term_count[j]; ++k)
      if (spec.terms[j][k].amplitude_rad != 0.0) f_min = std::min(f_min, spec.terms[j][k].frequency_hz);
  if (!std::isfinite(f_min) || !(f_min > 0.0)) throw InputError{where + ": the arm does not move in it"};
  const double period = 1.0 / f_min;
  for (int j = 0; j < kJoints; ++j) {
    for (int k = 0; k < spec.term_count[j]; ++k) {
      const double m = spec.terms[j][k].frequency_hz * period;
      if (spec.terms[j][k].amplitude_rad != 0.0 && std::abs(m - std::round(m)) > 1e-9 * std::max(1.0, m)) {
        throw InputError{where + ": joint" + std::to_string(j + 1) + " frequency " + fmt("%g", spec.terms[j][k].frequency_hz) +
                         " Hz is not a multiple of " + fmt("%g", f_min) +
                         " Hz: the motion is not periodic, and the torque scale's baseline is the same motion one "
                         "period away"};
      }
    }
  }
  return period;
}

// The torque scale's phase (issue 28 item 6): its rows, its period and, per row, the JR3's
// joint torque J^T f (the cycle's Jacobian of the logged q) and |f|. Without the phase or
// the JR3's data the run says why in scale_reason and no row is marked.
void loadCalibration(LoadedRun* run) {
  const Config& cfg = run->cfg();
  for (int p = 0; p < cfg.plan.count; ++p)
    if (cfg.phase_names[p] == kTorqueScalePhase) run->scale_phase = p;
  if (run->scale_phase < 0) {
    run->scale_reason = std::string("no phase named ") + kTorqueScalePhase + " in " + run->config_path +
                        " (the JR3 pushes of config/identify_friction.yaml)";
    return;
  }
  const std::string where =
      run->config_path + ": trajectory.phases." + std::to_string(run->scale_phase) + " (" + kTorqueScalePhase + ")";
  run->scale_period_s = phasePeriodS(cfg.plan.phases[run->scale_phase], where);
  if (!cfg.fts.enabled) {
    run->scale_reason = run->config_path + ": fts.enabled is false: no JR3 data";
    return;
  }
  if (cfg.fts.processing.threshold_n > 0.0) {
    run->scale_reason = run->config_path + ": fts.threshold_n is " + fmt("%g", cfg.fts.processing.threshold_n) +
                        " N: the logged JR3 force has its components below it set to 0; the calibration needs 0 "
                        "(config/identify_friction.yaml)";
    return;
  }
  const CsvColumns f(run->control_path, {"f_sensor_x_n", "f_sensor_y_n", "f_sensor_z_n"}, true);
  const std::size_t n = run->rows;
  identify::LogSignals& log = run->log;
  log.calibrate.assign(n, false);
  log.force_n.assign(n, 0.0);
  for (int j = 0; j < kJoints; ++j) log.external_nm[j].assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<int>(run->control[1][i]) != run->scale_phase) continue;
    const Vec3 force(f[0][i], f[1][i], f[2][i]);
    if (!force.allFinite()) {
      run->scale_reason = run->control_path + ": line " + std::to_string(i + 2) + ": f_sensor_*_n is NaN in the " +
                          kTorqueScalePhase + " phase: no JR3 data";
      log.calibrate.clear();
      return;
    }
    const Mat32 jac = translationalJacobian(cfg.arm.links, JointAngles(Vec2(log.q[0][i], log.q[1][i])));
    const Vec2 tau = jac.transpose() * force;  // (3-5)'s torque of the force
    log.external_nm[0][i] = tau[0];
    log.external_nm[1][i] = tau[1];
    log.force_n[i] = force.norm();
    log.calibrate[i] = true;
  }
  if (std::find(log.calibrate.begin(), log.calibrate.end(), true) == log.calibrate.end()) {
    run->scale_reason = run->control_path + ": no row of the " + std::string(kTorqueScalePhase) + " phase";
    log.calibrate.clear();
  }
}

// params.csv: the adaptive estimate at the end (its last row), in the same layout.
void loadAdaptive(LoadedRun* run) {
  const int cols = run->layout.columns();
  std::vector<std::string> names;
  for (int c = 0; c < cols; ++c) {
    const std::string name = run->layout.columnName(c);
    names.push_back(c < kParams ? name : name + "_nm");
  }
  const CsvColumns params(run->dir + "/params.csv", names);
  run->x_adaptive.resize(cols);
  for (int c = 0; c < cols; ++c) run->x_adaptive[c] = params[static_cast<std::size_t>(c)][params.rows() - 1];
}

// A log decimated by sampling below 1 kHz is aliased (docs/identify.md): said on stderr.
bool warnIfAliased(const LoadedRun& run) {
  const bool decimated = run.log.rate_hz < 0.99 * run.cfg().run.rate_hz;
  if (run.decimation != "sample" || !decimated || run.log.rate_hz >= 999.0) return false;
  std::fprintf(stderr,
               "armd identify: warning: %s is sampled at %.0f Hz without an anti-aliasing filter "
               "(run.control_log_decimation: sample, or an armd before the filter): the fit is aliased below 1 kHz; "
               "log with run.control_log_decimation: filtered or at 1000 Hz or more (docs/identify.md)\n",
               run.control_path.c_str(), run.log.rate_hz);
  return true;
}

// What the report needs besides the run: the settings, the fit, the truth.
struct Fit {
  identify::IdentifySettings settings;
  identify::Identification id;
  Vec2 ratio = Vec2(1.0, 1.0);
  Vec9 a_truth = Vec9::Constant(std::numeric_limits<double>::quiet_NaN());
  bool aliased = false;
};

void printHeader(const LoadedRun& run, const Fit& fit) {
  const identify::WlsResult& r = fit.id.wls;
  const Config& cfg = run.cfg();
  std::printf("armd identify %s: %zu rows at %.1f Hz (%s), %s torque; fit on", run.dir.c_str(), run.rows,
              run.log.rate_hz, run.decimation.c_str(), run.measured ? "measured" : "command");
  for (const auto& [p, rows] : run.train_phase_rows) std::printf(" %s (%zu rows)", cfg.phase_names[p].c_str(), rows);
  std::printf("\n  zero-phase low-pass %.1f Hz per segment (%d segments, each trimmed by %.2f s at both ends), "
              "decimated by %d to %.1f Hz: 2 x %d rows, %d columns, %d identifiable, condition %.3g\n",
              fit.settings.cutoff_hz, fit.id.segments, 3.0 / fit.settings.cutoff_hz, fit.id.decimation,
              run.log.rate_hz / fit.id.decimation, fit.id.train_rows[0], run.layout.columns(), r.rank, r.condition);
  if (fit.id.upsampling > 1) {
    std::printf("  the regressor on the log interpolated x %d to %.0f Hz (Catmull-Rom), its edges where the torque's "
                "are\n",
                fit.id.upsampling, run.log.rate_hz * fit.id.upsampling);
  }
  if (fit.settings.exclude_below_rad_s[0] > 0.0) {
    int fixed = 0;
    for (bool f : fit.id.fixed_by_first_pass) fixed += f ? 1 : 0;
    std::printf("  second pass on |dq| >= %g rad/s: %d + %d rows (joint 1 + 2); %d friction columns (the hat nodes "
                "inside the band, the hinge terms) kept from the first pass\n",
                fit.settings.exclude_below_rad_s[0], fit.id.train_rows_second_pass[0], fit.id.train_rows_second_pass[1],
                fixed);
  }
  std::printf("  weights 1/sigma_j: sigma = %.4g / %.4g N m (joint 1 / 2)\n", r.sigma_nm[0], r.sigma_nm[1]);
  if (run.truth) {
    std::printf("  truth: the plant's a_true in the controller's units (Km ratio %.4f / %.4f)\n", fit.ratio[0],
                fit.ratio[1]);
  } else {
    std::printf("  truth: not known (hal.backend %s)\n", cfg.backend.c_str());
  }
  std::printf("\n  %-5s %12s %11s %12s %12s %10s %10s\n", "param", "identified", "rel.std %", "adaptive", "truth",
              "err id %", "err ad %");
  for (int k = 0; k < kParams; ++k) {
    std::printf("  %-5s %12s %11s %12s %12s %10s %10s\n", run.layout.columnName(k).c_str(),
                r.identifiable[k] ? fmt("%.5f", r.x[k]).c_str() : "n/a", fmt("%.3f", r.rel_std_pct[k]).c_str(),
                fmt("%.5f", run.x_adaptive[k]).c_str(), fmt("%.5f", fit.a_truth[k]).c_str(),
                r.identifiable[k] ? fmt("%+.2f", pct(r.x[k], fit.a_truth[k])).c_str() : "-",
                fmt("%+.2f", pct(run.x_adaptive[k], fit.a_truth[k])).c_str());
  }
}

// Per joint: both models and the truth at a few velocities, the max error over the visited
// range, B+ / B-. Returns identified.json's "friction".
Json reportFriction(const LoadedRun& run, const Fit& fit) {
  const identify::ModelLayout& layout = run.layout;
  const identify::Identification& id = fit.id;
  const identify::WlsResult& r = id.wls;
  const PlantTruth* truth = run.truth;
  const Vec2& ratio = fit.ratio;
  const Eigen::VectorXd& x_adaptive = run.x_adaptive;
  const Config& cfg = run.cfg();
  const AdaptiveController f_id = frictionModel(cfg.controller, layout, r.x);
  const AdaptiveController f_ad = frictionModel(cfg.controller, layout, x_adaptive);
  const double band = layout.hinge.enabled ? layout.hinge.band_high_rad_s : 0.0;
  Json friction_json = Json::array();
  for (int j = 0; j < kJoints; ++j) {
    const double lo = id.velocity_min[j], hi = id.velocity_max[j];
    std::printf("\n  friction, joint %d: RBF h = %g, k = %d..%d; hinge %s; visited %.3f..%.3f rad/s\n", j + 1,
                layout.rbf[j].h, layout.rbf[j].k_min, layout.rbf[j].k_max,
                layout.hinge.enabled ? (layout.hinge.coulomb_step ? "Coulomb step" : "band") : "off", lo, hi);
    std::printf("  %10s %12s %12s %12s   [N m]\n", "v [rad/s]", "identified", "adaptive", "truth");
    for (double v : {-0.75, -0.5, -0.25, -0.05, 0.05, 0.25, 0.5, 0.75}) {
      if (v < lo || v > hi) continue;
      const double tv = truth ? truth->friction[j].velocityTorque(v) / ratio[j] : std::nan("");
      std::printf("  %10.2f %12.4f %12.4f %12s\n", v, f_id.learnedFriction(j, v), f_ad.learnedFriction(j, v),
                  fmt("%.4f", tv).c_str());
    }
    Json jj;
    jj["joint"] = j + 1;
    jj["visited_rad_s"] = {number(lo), number(hi)};
    jj["band_rad_s"] = band;
    if (truth) {
      const auto truth_nm = [&](double v) { return truth->friction[j].velocityTorque(v) / ratio[j]; };
      const FrictionBandScore s_id = frictionErrorOutsideBand(f_id, j, truth_nm, lo, hi, band);
      const FrictionBandScore s_ad = frictionErrorOutsideBand(f_ad, j, truth_nm, lo, hi, band);
      std::printf("  max error over the visited range%s: identified %.2f %%, adaptive %.2f %% of the peak %.3f N m\n",
                  band > 0.0 ? fmt(" with |v| >= %.3f rad/s", band).c_str() : "", s_id.error_pct_of_peak,
                  s_ad.error_pct_of_peak, s_id.peak_nm);
      jj["error_pct_of_peak"] = {{"identified", number(s_id.error_pct_of_peak)},
                                 {"adaptive", number(s_ad.error_pct_of_peak)}};
      jj["peak_nm"] = number(s_id.peak_nm);
    }
    if (layout.hinge.enabled) {
      const int cp = layout.hingeColumn(j, 0), cn = layout.hingeColumn(j, 1);
      std::printf("  hinge B+ / B-: identified %s / %s N m (rel. std %s / %s %%), adaptive %.4f / %.4f",
                  fmt("%.4f", r.x[cp]).c_str(), fmt("%.4f", r.x[cn]).c_str(), fmt("%.2f", r.rel_std_pct[cp]).c_str(),
                  fmt("%.2f", r.rel_std_pct[cn]).c_str(), x_adaptive[cp], x_adaptive[cn]);
      if (truth) std::printf(", true Coulomb %.4f", truth->friction[j].coulomb_nm / ratio[j]);
      std::printf("\n");
    }
    friction_json.push_back(jj);
  }

  return friction_json;
}

// The torque RMS on the training samples and on each validation phase: identified.json's
// "validation" (and the training numbers into *training).
Json reportTorqueRms(const LoadedRun& run, const Fit& fit, Json* training) {
  const identify::Identification& id = fit.id;
  const identify::WlsResult& r = id.wls;
  const Eigen::VectorXd& x_adaptive = run.x_adaptive;
  const Config& cfg = run.cfg();
  const int cols = run.layout.columns();
  const auto& control = run.control;
  const Vec2 fit_rms_ad = identify::torqueRmsError(id.w_train, id.tau_train, x_adaptive, id.train_rows[0]);
  const Vec2 fit_tau_rms = identify::torqueRms(id.tau_train, id.train_rows[0]);
  std::printf("\n  torque RMS error [N m] (%% of the torque's RMS), low-passed at %.1f Hz:\n", fit.settings.cutoff_hz);
  std::printf("    training samples:   identified %.4f / %.4f (%.2f / %.2f %%), adaptive %.4f / %.4f (%.2f / %.2f %%)\n",
              r.residual_rms_nm[0], r.residual_rms_nm[1], 100 * r.residual_rms_nm[0] / fit_tau_rms[0],
              100 * r.residual_rms_nm[1] / fit_tau_rms[1], fit_rms_ad[0], fit_rms_ad[1],
              100 * fit_rms_ad[0] / fit_tau_rms[0], 100 * fit_rms_ad[1] / fit_tau_rms[1]);
  Json validation;
  validation["samples"] = id.validate_rows;
  if (id.validate_rows > 0) {
    const Vec2 v_id = identify::torqueRmsError(id.w_validate, id.tau_validate, r.x, id.validate_rows);
    const Vec2 v_ad = identify::torqueRmsError(id.w_validate, id.tau_validate, x_adaptive, id.validate_rows);
    const Vec2 v_tau = identify::torqueRms(id.tau_validate, id.validate_rows);
    std::printf("    validation phases:  identified %.4f / %.4f (%.2f / %.2f %%), adaptive %.4f / %.4f (%.2f / %.2f %%)\n",
                v_id[0], v_id[1], 100 * v_id[0] / v_tau[0], 100 * v_id[1] / v_tau[1], v_ad[0], v_ad[1],
                100 * v_ad[0] / v_tau[0], 100 * v_ad[1] / v_tau[1]);
    // Per phase: the rows of each validation phase, joint 1 and joint 2.
    Json phases = Json::array();
    const Eigen::Index nv = id.validate_rows;
    for (const auto& [p, rows] : run.validate_phase_rows) {
      std::vector<Eigen::Index> sel;
      for (Eigen::Index k = 0; k < nv; ++k)
        if (static_cast<int>(control[1][id.validate_samples[static_cast<std::size_t>(k)]]) == p) sel.push_back(k);
      const Eigen::Index m = static_cast<Eigen::Index>(sel.size());
      if (m == 0) continue;
      Eigen::MatrixXd wp(2 * m, cols);
      Eigen::VectorXd tp(2 * m);
      for (int jj = 0; jj < kJoints; ++jj) {
        for (Eigen::Index k = 0; k < m; ++k) {
          wp.row(jj * m + k) = id.w_validate.row(jj * nv + sel[static_cast<std::size_t>(k)]);
          tp[jj * m + k] = id.tau_validate[jj * nv + sel[static_cast<std::size_t>(k)]];
        }
      }
      const Vec2 p_id = identify::torqueRmsError(wp, tp, r.x, m);
      const Vec2 p_ad = identify::torqueRmsError(wp, tp, x_adaptive, m);
      const Vec2 p_tau = identify::torqueRms(tp, m);
      std::printf("      %-16s  identified %.4f / %.4f (%.2f / %.2f %%), adaptive %.4f / %.4f (%.2f / %.2f %%)\n",
                  cfg.phase_names[p].c_str(), p_id[0], p_id[1], 100 * p_id[0] / p_tau[0], 100 * p_id[1] / p_tau[1],
                  p_ad[0], p_ad[1], 100 * p_ad[0] / p_tau[0], 100 * p_ad[1] / p_tau[1]);
      phases.push_back({{"name", cfg.phase_names[p]},
                        {"samples", m},
                        {"torque_rms_nm", {{"identified", {p_id[0], p_id[1]}}, {"adaptive", {p_ad[0], p_ad[1]}},
                                           {"torque", {p_tau[0], p_tau[1]}}}}});
    }
    validation["phases"] = phases;
    validation["torque_rms_nm"] = {{"identified", {v_id[0], v_id[1]}}, {"adaptive", {v_ad[0], v_ad[1]}},
                                   {"torque", {v_tau[0], v_tau[1]}}};
    validation["torque_rms_pct"] = {
        {"identified", {100 * v_id[0] / v_tau[0], 100 * v_id[1] / v_tau[1]}},
        {"adaptive", {100 * v_ad[0] / v_tau[0], 100 * v_ad[1] / v_tau[1]}}};
  } else {
    std::printf("    validation phases:  none in this run (no phase with validate: true)\n");
  }

  *training = {{"identified", {r.residual_rms_nm[0], r.residual_rms_nm[1]}},
               {"adaptive", {fit_rms_ad[0], fit_rms_ad[1]}},
               {"torque", {fit_tau_rms[0], fit_tau_rms[1]}}};
  return validation;
}

// The torque scale (issue 28 item 6, core/torque_scale.hpp): the identified model's residual
// (model - torque, the estimators' sign) on the jr3_pushes samples against J^T f_JR3, per
// joint through the origin, each pushed sample against the free one a period away.
ScaleOutcome fitScale(const LoadedRun& run, const Fit& fit) {
  ScaleOutcome s;
  s.reason = run.scale_reason;
  if (run.log.calibrate.empty()) return s;
  const identify::Identification& id = fit.id;
  const Eigen::Index nc = static_cast<Eigen::Index>(id.calibrate_samples.size());
  const double period = run.scale_period_s * run.log.rate_hz / id.decimation;  // in the fit's samples
  if (std::abs(period - std::round(period)) > 1e-6) {
    s.reason = std::string("the ") + kTorqueScalePhase + " phase's period " + fmt("%g", run.scale_period_s) +
               " s is not a whole number of the fit's samples (every " + std::to_string(id.decimation) + "th at " +
               fmt("%g", run.log.rate_hz) + " Hz): choose --fit-rate-hz so that it is";
    return s;
  }
  s.period_samples = std::lround(period);
  // The series on the fit's grid (every decimation-th log row), NaN where not a usable sample.
  const Eigen::Index grid = static_cast<Eigen::Index>(run.rows) / id.decimation + 1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd residual[kJoints], external[kJoints], speed[kJoints];
  Eigen::VectorXd force = Eigen::VectorXd::Constant(grid, nan);
  for (int j = 0; j < kJoints; ++j) {
    residual[j] = external[j] = speed[j] = Eigen::VectorXd::Constant(grid, nan);
    const Eigen::VectorXd r = id.w_calibrate.middleRows(j * nc, nc) * fit.id.wls.x - id.tau_calibrate.segment(j * nc, nc);
    for (Eigen::Index m = 0; m < nc; ++m) {
      const Eigen::Index k = static_cast<Eigen::Index>(id.calibrate_samples[static_cast<std::size_t>(m)]) / id.decimation;
      residual[j][k] = r[m];
      external[j][k] = id.external_calibrate[j][m];
      speed[j][k] = id.speed_calibrate[j][m];
      force[k] = id.force_calibrate[m];
    }
  }
  const TorqueScaleSettings settings;
  s.calibrated = true;
  for (int j = 0; j < kJoints; ++j) {
    s.joint[j] = fitJointTorqueScale(residual[j], external[j], force, speed[j], s.period_samples, 1, settings);
    if (s.joint[j].status != TorqueScaleStatus::kOk && s.calibrated) {
      s.calibrated = false;
      s.reason = run.control_path + ", phase " + kTorqueScalePhase + ": joint " + std::to_string(j + 1) + ": " +
                 torqueScaleProblem(s.joint[j].status);
    }
  }
  return s;
}

void printScale(const LoadedRun& run, const Fit& fit, const ScaleOutcome& s) {
  std::printf("\n  torque scale (true Km / the controller's, against the JR3; phase %s):\n", kTorqueScalePhase);
  if (run.log.calibrate.empty()) {
    std::printf("    not calibrated: %s\n", s.reason.c_str());
    return;
  }
  std::printf("    period %g s (%ld fit samples); %s\n", run.scale_period_s, s.period_samples,
              s.calibrated ? "calibrated" : ("not calibrated: " + s.reason).c_str());
  std::printf("    %6s %10s %10s %8s %7s %12s %10s %9s\n", "joint", "ratio", "std.err", "R^2", "pairs", "push RMS N m",
              "truth", "err %");
  for (int j = 0; j < kJoints; ++j) {
    const JointTorqueScale& k = s.joint[j];
    const bool ok = k.status == TorqueScaleStatus::kOk;
    const double truth = run.truth ? fit.ratio[j] : std::nan("");
    std::printf("    %6d %10s %10s %8s %7d %12s %10s %9s\n", j + 1, ok ? fmt("%.5f", k.ratio).c_str() : "-",
                ok ? fmt("%.5f", k.ratio_std_error).c_str() : "-", fmt("%.5f", k.r_squared).c_str(), k.samples,
                fmt("%.3f", k.push_rms_nm).c_str(), fmt("%.5f", truth).c_str(),
                ok ? fmt("%+.3f", pct(k.ratio, truth)).c_str() : "-");
  }
}

Json scaleJson(const LoadedRun& run, const Fit& fit, const ScaleOutcome& s) {
  Json j;
  j["phase"] = run.scale_phase >= 0 ? Json(kTorqueScalePhase) : Json(nullptr);
  j["calibrated"] = s.calibrated;
  j["reason"] = s.calibrated ? Json(nullptr) : Json(s.reason);
  j["period_s"] = run.scale_phase >= 0 ? Json(run.scale_period_s) : Json(nullptr);
  Json ratio = Json::array(), se = Json::array(), r2 = Json::array(), pairs = Json::array(), push = Json::array(),
       status = Json::array();
  for (const JointTorqueScale& k : s.joint) {
    const bool ok = k.status == TorqueScaleStatus::kOk;
    ratio.push_back(ok ? Json(k.ratio) : Json(nullptr));
    se.push_back(ok ? Json(k.ratio_std_error) : Json(nullptr));
    r2.push_back(k.samples > 1 ? number(k.r_squared) : Json(nullptr));
    pairs.push_back(k.samples);
    push.push_back(number(k.push_rms_nm));
    status.push_back(ok ? "ok" : torqueScaleProblem(k.status));
  }
  j["ratio"] = ratio;
  j["std_error"] = se;
  j["r_squared"] = r2;
  j["pairs"] = pairs;
  j["push_rms_nm"] = push;
  j["status"] = status;
  j["truth"] = run.truth ? Json{fit.ratio[0], fit.ratio[1]} : Json(nullptr);
  return j;
}

// identified.json's keys (docs/identify.md): the settings, the fit, both models.
Json identifiedJson(const LoadedRun& run, const Fit& fit, const Json& friction, const Json& training,
                    const Json& validation, const Json& scale) {
  const identify::Identification& id = fit.id;
  const identify::WlsResult& r = id.wls;
  const identify::ModelLayout& layout = run.layout;
  const int cols = layout.columns();
  Json j;
  j["armd_version"] = ARMD_VERSION;
  j["run_dir"] = run.dir;
  // Which log this came from: a later run into RUN_DIR with --replace leaves this file
  // (it is not in the run's manifest), and these then no longer match control.csv.
  struct stat control_stat {};
  j["control_csv_bytes"] =
      ::stat(run.control_path.c_str(), &control_stat) == 0 ? Json(control_stat.st_size) : Json(nullptr);
  j["control_rows"] = run.rows;
  j["log_rate_hz"] = run.log.rate_hz;
  j["log_decimation"] = run.decimation;
  j["aliasing_warning"] = fit.aliased;
  j["torque"] = run.measured ? "measured" : "cmd";
  j["cutoff_hz"] = fit.settings.cutoff_hz;
  j["decimation"] = id.decimation;
  j["fit_rate_hz"] = run.log.rate_hz / id.decimation;
  j["segments"] = id.segments;
  j["regressor_upsampling"] = id.upsampling;
  Json train_phases = Json::array();
  for (const auto& [p, rows] : run.train_phase_rows) train_phases.push_back(run.cfg().phase_names[p]);
  j["training_phases"] = train_phases;
  j["exclude_below_rad_s"] = {fit.settings.exclude_below_rad_s[0], fit.settings.exclude_below_rad_s[1]};
  j["training_rows"] = {id.train_rows[0], id.train_rows[1]};
  j["second_pass_rows"] = {id.train_rows_second_pass[0], id.train_rows_second_pass[1]};
  j["columns"] = cols;
  j["rank"] = r.rank;
  j["condition"] = number(r.condition);
  j["sigma_nm"] = {r.sigma_nm[0], r.sigma_nm[1]};
  j["truth_known"] = run.truth != nullptr;
  j["km_ratio"] = {fit.ratio[0], fit.ratio[1]};
  Json a = Json::object();
  for (int k = 0; k < kParams; ++k) {
    const bool ok = r.identifiable[k];
    a[layout.columnName(k)] = {{"identified", ok ? number(r.x[k]) : Json(nullptr)},
                               {"rel_std_pct", number(r.rel_std_pct[k])},
                               {"adaptive", run.x_adaptive[k]},
                               {"truth", number(fit.a_truth[k])},
                               {"identified_error_pct", ok ? number(pct(r.x[k], fit.a_truth[k])) : Json(nullptr)},
                               {"adaptive_error_pct", number(pct(run.x_adaptive[k], fit.a_truth[k]))}};
  }
  j["a"] = a;
  Json fr = Json::object();
  for (int c = kParams; c < cols; ++c) {
    fr[layout.columnName(c)] = {{"identified", r.identifiable[c] ? number(r.x[c]) : Json(nullptr)},
                                {"rel_std_pct", number(r.rel_std_pct[c])},
                                {"adaptive", run.x_adaptive[c]},
                                {"from_first_pass", static_cast<bool>(id.fixed_by_first_pass[static_cast<std::size_t>(c)])}};
  }
  j["friction_coefficients_nm"] = fr;
  j["friction"] = friction;
  j["training_torque_rms_nm"] = training;
  j["validation"] = validation;
  j["torque_scale"] = scale;
  return j;
}

// The stages: load, segment, fit (src/identify: filter per segment, trim, decimate,
// solve), report.
int identifyRun(const CliOptions& o) {
  LoadedRun run;
  run.dir = o.identify_run_dir;
  // The output rule, before any work (docs/config.md section 15): refused, nothing written.
  for (const char* name : {"identified.json", "friction.yaml"}) {
    if (!o.identify_presliding && std::string(name) == "friction.yaml") continue;
    if (const std::string problem = derivedTargetProblem(run.dir, name, "armd identify"); !problem.empty()) {
      throw InputError{problem};
    }
  }
  run.measured = o.identify_torque == "measured";
  if (!run.measured && o.identify_torque != "cmd") {
    throw InputError{"--torque: '" + o.identify_torque + "' is not cmd or measured"};
  }
  loadRunConfig(&run);
  loadControl(&run);
  segmentRows(&run);
  loadCalibration(&run);
  loadAdaptive(&run);

  Fit fit;
  fit.settings.cutoff_hz = o.identify_cutoff_hz;
  fit.settings.fit_rate_hz = o.identify_fit_rate_hz;
  fit.settings.exclude_below_rad_s = Vec2::Constant(o.identify_exclude_below_rad_s);
  fit.aliased = warnIfAliased(run);
  std::string error;
  if (!identify::identify(run.layout, run.log, fit.settings, &fit.id, &error)) {
    throw InputError{run.control_path + ": " + error};
  }
  // The truth in the controller's units (training_scoring.hpp, as summary.json's
  // a_true_controller_units): a_true divided by the Km ratio of its row.
  if (run.truth) {
    fit.ratio = Vec2(run.truth->torque_constant_ratio[0], run.truth->torque_constant_ratio[1]);
    fit.a_truth = parametersInControllerUnits(run.truth->a_true, fit.ratio);
  }

  printHeader(run, fit);
  const Json friction = reportFriction(run, fit);
  Json training;
  const Json validation = reportTorqueRms(run, fit, &training);
  const ScaleOutcome scale = fitScale(run, fit);
  printScale(run, fit, scale);
  const Json j = identifiedJson(run, fit, friction, training, validation, scaleJson(run, fit, scale));
  const std::string out_path = run.dir + "/identified.json";
  if (!writeDerivedFile(run.dir, "identified.json", j.dump(2) + "\n", "armd identify", &error)) {
    std::fprintf(stderr, "armd identify: %s: not written\n", error.c_str());
    return kExitOutput;
  }
  std::printf("\n  written: %s\n", out_path.c_str());
  if (o.identify_presliding) {
    return fitAndWritePresliding(run.layout, run.log, fit.settings, run.dir, run.control_path, scale);
  }
  return kExitCompleted;
}

}  // namespace

int runIdentify(const CliOptions& options) {
  try {
    return identifyRun(options);
  } catch (const InputError& e) {
    std::fprintf(stderr, "armd identify: %s\n", e.message.c_str());
    return kExitConfig;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armd identify: internal error: %s\n", e.what());
    return kExitInternal;
  }
}

}  // namespace armd
