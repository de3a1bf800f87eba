#include "armd/runtime/config.hpp"

#include "armd/runtime/control_decimator.hpp"
#include "armd/core/arm_model.hpp"

#include <arpa/inet.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/statfs.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "armd/runtime/config_extends.hpp"

namespace armd {

namespace {

Vec9 vec9(const YamlSection& s, const std::string& key, const Vec9& fallback, Range range) {
  std::vector<double> def(fallback.data(), fallback.data() + kParams);
  const std::vector<double> v = s.numbers(key, def, kParams, range);
  Vec9 out;
  for (int i = 0; i < kParams; ++i) out[i] = v[i];
  return out;
}

void readRun(const YamlSection& s, RunSettings* run) {
  run->name = s.text("name", run->name);
  run->rate_hz = s.number("rate_hz", run->rate_hz, Range::between(100.0, 20000.0));
  const std::string dof = s.choice("dof", "two", {"two", "pitch", "roll"});
  run->dof = dof == "pitch" ? DofMode::kPitchOnly : dof == "roll" ? DofMode::kRollOnly : DofMode::kTwoDof;
  run->log_dir = s.text("log_dir", run->log_dir);
  if (run->log_dir.empty()) s.fail("log_dir", "must not be empty (give \".\" for the current directory)");
  run->replace_outputs = s.boolean("replace_outputs", run->replace_outputs);
  run->control_log_rate_hz = s.number("control_log_rate_hz", run->control_log_rate_hz, Range::between(0.1, 20000.0));
  if (run->control_log_rate_hz > run->rate_hz) s.fail("control_log_rate_hz", "must not exceed run.rate_hz");
  run->control_log_decimation = s.choice("control_log_decimation",
                                             run->control_log_decimation == ControlLogDecimation::kSample ? "sample"
                                                                                                          : "filtered",
                                             {"filtered", "sample"}) == "sample"
                                    ? ControlLogDecimation::kSample
                                    : ControlLogDecimation::kFiltered;
  const int taps = ControlDecimator::tapsFor(run->rate_hz, run->control_log_rate_hz, run->control_log_decimation);
  if (taps > ControlDecimator::kMaxTaps) {
    s.fail("control_log_rate_hz", "needs a " + std::to_string(taps) + "-tap anti-aliasing filter at run.rate_hz (at most " +
                                      std::to_string(ControlDecimator::kMaxTaps) +
                                      "); raise the log rate or set run.control_log_decimation: sample");
  }
  run->params_log_period_s = s.number("params_log_period_s", run->params_log_period_s, Range::between(0.01, 1e6));
  run->max_duration_s = s.number("max_duration_s", run->max_duration_s, Range::nonNegative());
  s.finish();
}

void readArm(const YamlSection& s, ArmSettings* arm) {
  const Vec2 links = s.vec2("link_lengths_m", Vec2(arm->links.l1_m, arm->links.l2_m), Range::positive());
  arm->links.l1_m = links[0];
  arm->links.l2_m = links[1];
  const Vec2 gear = s.vec2("gear_ratio", Vec2(161.0, 160.0), Range::positive());
  const Vec2 cpr = s.vec2("encoder_counts_per_motor_rev", Vec2(36000.0, 36000.0), Range::positive());
  const Vec2 km = s.vec2("torque_constant_nm_per_a", Vec2(0.0855, 0.0855), Range::positive());
  const Vec2 mon = s.vec2("current_monitor_a_per_v", Vec2(2.0, 2.0), Range::positive());
  const Vec2 cmd = s.vec2("command_a_per_v", Vec2(0.5, 0.5), Range::positive());
  const Vec2 lim = s.vec2("output_limit_v", Vec2(5.0, 5.0), Range::between(0.1, 10.0));
  for (int i = 0; i < kJoints; ++i) {
    arm->drive[i] = DriveConstants{gear[i], km[i], cpr[i], mon[i], cmd[i], lim[i]};
  }
  arm->home_position_rad = s.vec2("home_position_rad", arm->home_position_rad, Range::between(-20.0, 20.0));
  arm->soft_limit_rad = s.vec2("soft_limit_rad", arm->soft_limit_rad, Range::positive());
  arm->counter_bits = s.integer("counter_bits", arm->counter_bits, Range::between(8, 32));
  for (int j = 0; j < kJoints; ++j) {
    if (std::abs(arm->home_position_rad[j]) > arm->soft_limit_rad[j] - kSoftLimitMarginRad) {
      s.fail("home_position_rad", "joint " + std::to_string(j + 1) +
                                      " is within 0.01 rad of (or beyond) arm.soft_limit_rad: noise alone would stop it");
    }
  }
  s.finish();
}

void readState(const YamlSection& s, JointStateSettings* st) {
  st->velocity_smoothing = s.number("velocity_smoothing", st->velocity_smoothing, Range{0.0, 1.0, false});
  if (st->velocity_smoothing >= 1.0) s.fail("velocity_smoothing", "must be below 1");
  st->glitch_accel_limit_rad_s2 = s.number("glitch_accel_limit_rad_s2", st->glitch_accel_limit_rad_s2, Range::positive());
  // At most 4 re-reads per joint and cycle: each is a DAQ round trip inside the period.
  st->glitch_max_rereads = s.integer("glitch_max_rereads", st->glitch_max_rereads, Range::between(0, 4));
  st->glitch_is_motion = s.choice("glitch_response", st->glitch_is_motion ? "motion" : "fault", {"fault", "motion"}) ==
                         "motion";
  s.finish();
}

PdGains readGains(const YamlSection& s, const PdGains& fallback) {
  PdGains g;
  // Bounds two orders above the thesis's test gains (Table A.3): beyond them the loop
  // saturates at the first cycle.
  g.kp = s.vec2("kp", fallback.kp, Range{0.0, 1e7, true});
  g.kd = s.vec2("kd", fallback.kd, Range{0.0, 1e5, true});
  s.finish();
  return g;
}

void readController(const YamlSection& s, double rate_hz, ControllerSettings* c, Vec9* initial_a_hat,
                    bool* dither_on_hardware) {
  c->train = readGains(s.section("train"), c->train);
  c->test = readGains(s.section("test"), c->test);
  c->deadzone_phi = s.number("deadzone_phi", c->deadzone_phi, Range{0.0, 0.1, true});
  c->gamma = vec9(s, "gamma", c->gamma, Range::between(0.0, 1e6));
  *initial_a_hat = vec9(s, "initial_a_hat", Vec9::Zero(), Range::between(-1e3, 1e3));  // = kMaxAHat of learned files

  const YamlSection rbf = s.section("rbf");
  c->gamma_c = rbf.number("gamma_c", c->gamma_c, Range::between(0.0, 1e6));
  const Vec2 h = rbf.vec2("h", Vec2(c->rbf[0].h, c->rbf[1].h), Range::between(0.1, 1000.0));  // nodes per rad/s
  const Vec2 kmin = rbf.vec2("k_min", Vec2(c->rbf[0].k_min, c->rbf[1].k_min), Range::between(-1000, 1000));
  const Vec2 kmax = rbf.vec2("k_max", Vec2(c->rbf[0].k_max, c->rbf[1].k_max), Range::between(-1000, 1000));
  for (int i = 0; i < kJoints; ++i) {
    if (kmin[i] != std::floor(kmin[i])) rbf.fail("k_min", "node indices must be integers");
    if (kmax[i] != std::floor(kmax[i])) rbf.fail("k_max", "node indices must be integers");
    c->rbf[i] = RbfLattice{h[i], static_cast<int>(kmin[i]), static_cast<int>(kmax[i])};
    if (c->rbf[i].k_max < c->rbf[i].k_min) rbf.fail("k_max", "must not be below k_min");
    if (c->rbf[i].nodeCount() < 3) rbf.fail("k_max", "a friction network needs at least 3 nodes per joint");
    if (c->rbf[i].nodeCount() > kMaxRbfNodes) {
      rbf.fail("k_max", "at most " + std::to_string(kMaxRbfNodes) + " nodes per joint");
    }
  }
  rbf.finish();

  const YamlSection hinge = s.section("hinge");
  c->hinge.enabled = hinge.boolean("enabled", c->hinge.enabled);
  c->hinge.gamma = hinge.number("gamma", c->hinge.gamma, Range::nonNegative());
  const Vec2 band = hinge.vec2("band_rad_s", Vec2(c->hinge.band_low_rad_s, c->hinge.band_high_rad_s),
                               Range::positive());
  if (band[1] <= band[0]) hinge.fail("band_rad_s", "expected [low, high] with low < high");
  c->hinge.band_low_rad_s = band[0];
  c->hinge.band_high_rad_s = band[1];
  c->hinge.coulomb_step = hinge.boolean("coulomb_step", c->hinge.coulomb_step);
  const Vec2 presliding = hinge.vec2("presliding_rad", Vec2(c->hinge.presliding_rad[0], c->hinge.presliding_rad[1]),
                                     Range::between(0.0, 0.01));
  c->hinge.presliding_rad[0] = presliding[0];
  c->hinge.presliding_rad[1] = presliding[1];
  const std::string feedforward =
      hinge.choice("feedforward", c->hinge.desired_path_feedforward ? "desired" : "measured", {"measured", "desired"});
  c->hinge.desired_path_feedforward = feedforward == "desired";
  hinge.finish();

  const YamlSection dither = s.section("dither");
  c->dither.amplitude_nm = dither.vec2("amplitude_nm", c->dither.amplitude_nm, Range::between(0.0, 50.0));
  // The frequency's bound (below Nyquist of run.rate_hz) holds where the dither is used or the
  // frequency is given: an unused default must not refuse `--set run.rate_hz=100` (issue 29).
  // (A dither through hinge_fraction alone is checked below, once that is read.)
  const Range frequency_range = c->dither.amplitude_nm.maxCoeff() > 0.0 || dither.has("frequency_hz")
                                    ? Range{0.0, 0.45 * rate_hz, true}
                                    : Range::positive();
  c->dither.frequency_hz = dither.number("frequency_hz", c->dither.frequency_hz, frequency_range);
  c->dither.moving = dither.boolean("moving", c->dither.moving);
  c->dither.hinge_fraction = dither.number("hinge_fraction", c->dither.hinge_fraction, Range::between(0.0, 5.0));
  if (c->dither.hinge_fraction > 0.0 && !(c->dither.frequency_hz < 0.45 * rate_hz)) {
    dither.fail("frequency_hz", "the dither is used (hinge_fraction), so its frequency must be below 0.45 run.rate_hz (" +
                                    std::to_string(0.45 * rate_hz) + " Hz)");
  }
  *dither_on_hardware = dither.boolean("allow_on_hardware", false);
  dither.finish();
  s.finish();
}

ControlMode readMode(const YamlSection& s, const std::string& fallback) {
  return s.choice("mode", fallback, {"train", "test"}) == "train" ? ControlMode::kTrain : ControlMode::kTest;
}

void readSinusoidTerms(const YamlSection& s, const std::string& key, int joint, PhaseSpec* p) {
  const std::vector<YamlSection> terms = s.list(key);
  if (static_cast<int>(terms.size()) > kMaxSinusoidTerms) {
    s.fail(key, "at most " + std::to_string(kMaxSinusoidTerms) + " terms");
  }
  p->term_count[joint] = static_cast<int>(terms.size());
  for (std::size_t k = 0; k < terms.size(); ++k) {
    p->terms[joint][k].amplitude_rad = terms[k].requiredNumber("amplitude_rad", Range::between(-10.0, 10.0));
    p->terms[joint][k].frequency_hz = terms[k].requiredNumber("frequency_hz", Range::between(0.0, 50.0));
    terms[k].finish();
  }
}

void readTrajectory(const YamlSection& s, Config* cfg) {
  const std::vector<YamlSection> phases = s.list("phases");
  if (phases.empty()) s.fail("phases", "at least one phase is required");
  if (static_cast<int>(phases.size()) > kMaxPhases) {
    s.fail("phases", "at most " + std::to_string(kMaxPhases) + " phases");
  }
  cfg->plan.count = static_cast<int>(phases.size());
  cfg->phase_names.clear();
  for (std::size_t i = 0; i < phases.size(); ++i) {
    const YamlSection& ps = phases[i];
    PhaseSpec& p = cfg->plan.phases[i];
    p = PhaseSpec{};
    const std::string type = ps.choice("type", "hold", {"move_to", "sinusoids", "hold"});
    cfg->phase_names.push_back(ps.text("name", type + "_" + std::to_string(i)));
    if (type == "move_to") {
      p.type = PhaseType::kMoveTo;
      p.mode = readMode(ps, "test");
      if (!ps.has("target_rad")) ps.fail("target_rad", "a move_to needs target_rad");
      p.target_rad = ps.vec2("target_rad", Vec2::Zero(), Range::between(-20.0, 20.0));
      p.has_target = true;
      p.accel_rad_s2 = ps.number("accel_rad_s2", 0.1, Range{0.0, 10.0, true});
      p.settle_s = ps.number("settle_s", p.settle_s, Range::nonNegative());
    } else if (type == "sinusoids") {
      p.type = PhaseType::kSinusoids;
      p.mode = readMode(ps, "train");
      p.duration_s = ps.requiredNumber("duration_s", Range::positive());
      p.has_origin = ps.has("origin_rad");
      if (p.has_origin) p.origin_rad = ps.vec2("origin_rad", Vec2::Zero(), Range::between(-20.0, 20.0));
      readSinusoidTerms(ps, "joint1", 0, &p);
      readSinusoidTerms(ps, "joint2", 1, &p);
      p.validate = ps.boolean("validate", false);
      const DofMode dof = cfg->run.dof;
      if (dof == DofMode::kPitchOnly && p.term_count[1] > 0) ps.fail("joint2", "run.dof is pitch: joint 2 is held, give it no terms");
      if (dof == DofMode::kRollOnly && p.term_count[0] > 0) ps.fail("joint1", "run.dof is roll: joint 1 is held, give it no terms");
    } else {
      p.type = PhaseType::kHold;
      p.mode = readMode(ps, "test");
      p.duration_s = ps.requiredNumber("duration_s", Range::nonNegative());
      if (p.duration_s == 0.0) {  // hold until stopped: nothing can come after it
        if (i + 1 != phases.size()) ps.fail("duration_s", "0 (until stopped) is only allowed for the last phase");
        p.duration_s = kUntilStopped;
      }
      p.has_target = ps.has("target_rad");
      if (p.has_target) p.target_rad = ps.vec2("target_rad", Vec2::Zero(), Range::between(-20.0, 20.0));
    }
    for (const char* key : {"target_rad", "origin_rad"}) {
      const bool present = std::string(key) == "target_rad" ? p.has_target : p.has_origin;
      const Vec2& v = std::string(key) == "target_rad" ? p.target_rad : p.origin_rad;
      for (int j = 0; present && j < kJoints; ++j) {
        if (std::abs(v[j]) > cfg->arm.soft_limit_rad[j] - kSoftLimitMarginRad) {
          ps.fail(key, "joint " + std::to_string(j + 1) + " is within 0.01 rad of (or beyond) arm.soft_limit_rad");
        }
      }
    }
    ps.finish();
  }
  s.finish();
}

void readExcitation(const YamlSection& s, ExcitationSettings* e) {
  std::vector<double> def;
  for (int k : e->significant) def.push_back(k + 1);
  const YAML::Node n = s.raw("significant_parameters");
  std::size_t len = def.size();
  if (n && n.IsSequence()) len = n.size();
  if (len < 1 || len > kParams) s.fail("significant_parameters", "expected 1 to 9 parameter numbers");
  const std::vector<double> v = s.numbers("significant_parameters", def, len, Range::between(1, kParams));
  e->significant.clear();
  for (double x : v) {
    if (x != std::floor(x)) s.fail("significant_parameters", "parameter numbers are integers 1..9");
    e->significant.push_back(static_cast<int>(x) - 1);
  }
  for (std::size_t a = 0; a < e->significant.size(); ++a)
    for (std::size_t b = a + 1; b < e->significant.size(); ++b)
      if (e->significant[a] == e->significant[b]) s.fail("significant_parameters", "a parameter is listed twice");
  e->min_eigenvalue = s.number("warn_min_eigenvalue", e->min_eigenvalue, Range::nonNegative());
  e->max_condition = s.number("warn_max_condition", e->max_condition, Range::positive());
  e->step_s = s.number("step_s", e->step_s, Range::between(1e-4, 1.0));
  e->horizon_s = s.number("horizon_s", e->horizon_s, Range::positive());
  s.finish();
}

EstimatorKind readEstimatorKind(const YamlSection& s, const std::string& key, const std::string& fallback,
                                bool allow_none) {
  std::vector<std::string> allowed{"residual", "momentum"};
  if (allow_none) allowed.push_back("none");
  const std::string v = s.choice(key, fallback, allowed);
  return v == "residual" ? EstimatorKind::kResidual : v == "momentum" ? EstimatorKind::kMomentum : EstimatorKind::kNone;
}

void readEstimator(const YamlSection& s, double rate_hz, EstimatorSettings* e) {
  e->enabled = s.boolean("enabled", e->enabled);
  e->torque_scale_calibrated = s.has("torque_scale");
  if (e->torque_scale_calibrated) {
    e->torque_scale_source = s.source().overridden.count("estimator.torque_scale") ? "--set" : s.source().fileOf("estimator.torque_scale");
  }
  e->torque_scale = s.vec2("torque_scale", e->torque_scale, Range::between(kMinTorqueScale, kMaxTorqueScale));
  e->main = readEstimatorKind(s, "main", "residual", false);
  e->shadow = readEstimatorKind(s, "shadow", "momentum", true);
  if (e->shadow == e->main) s.fail("shadow", "must differ from estimator.main (or be none)");
  const YamlSection f = s.section("filter");
  e->filter.order = f.integer("order", e->filter.order, Range::between(1, 2 * kMaxSosSections));
  e->filter.passband_ripple_db = f.number("passband_ripple_db", e->filter.passband_ripple_db, Range::between(0.001, 10.0));
  e->filter.stopband_attenuation_db =
      f.number("stopband_attenuation_db", e->filter.stopband_attenuation_db, Range::between(1.0, 150.0));
  e->filter.cutoff_hz = f.number("cutoff_hz", e->filter.cutoff_hz, Range{0.0, 0.5 * rate_hz, true});
  SosCoefficients probe;
  if (!designEllipticLowpass(e->filter, rate_hz, &probe)) {
    f.fail("", "no usable elliptic filter with these numbers at run.rate_hz (need stopband > ripple, cut-off below " +
                   std::to_string(rate_hz / 2) + " Hz and not so far below the rate that the design loses its "
                   "pass-band, stopband or stability in double precision)");
  }
  f.finish();
  const YamlSection m = s.section("momentum");
  e->momentum.gain_per_s = e->momentum.gain_per_s.cwiseMin(0.25 * rate_hz);  // default fits any rate
  e->momentum.gain_per_s = m.vec2("gain_per_s", e->momentum.gain_per_s, Range{0.0, 0.5 * rate_hz, true});
  e->momentum.velocity_cutoff_hz = m.number("velocity_cutoff_hz", std::min(e->momentum.velocity_cutoff_hz, 0.3 * rate_hz),
                                            Range{0.0, 0.45 * rate_hz, true});
  e->momentum.filter_torque = m.boolean("filter_torque", e->momentum.filter_torque);
  e->momentum.reversal_ramp_rad_s = m.number("reversal_ramp_rad_s", e->momentum.reversal_ramp_rad_s, Range::between(0.0, 1.0));
  e->momentum.align_torque = m.boolean("align_torque", e->momentum.align_torque);
  e->momentum.reversal_hold = m.boolean("reversal_hold", e->momentum.reversal_hold);
  const bool measured = e->momentum.friction_velocity == FrictionVelocity::kMeasured;
  const std::string fv = m.choice(
      "friction_velocity",
      e->momentum.friction_velocity == FrictionVelocity::kByMotion ? "by_motion" : measured ? "measured" : "filtered",
      {"measured", "filtered", "by_motion"});
  e->momentum.friction_velocity = fv == "measured"    ? FrictionVelocity::kMeasured
                                  : fv == "by_motion" ? FrictionVelocity::kByMotion
                                                      : FrictionVelocity::kFiltered;
  m.finish();
  const YamlSection rh = s.section("reversal_hold");
  ReversalHoldSettings& hold = e->reversal_hold;
  hold.enabled = rh.boolean("enabled", hold.enabled);
  const Vec2 hv = rh.vec2("velocity_rad_s", Vec2(hold.approach_velocity_rad_s, hold.leave_velocity_rad_s),
                          Range::positive());
  hold.approach_velocity_rad_s = hv[0];
  hold.leave_velocity_rad_s = hv[1];
  hold.min_acceleration_rad_s2 =
      rh.number("min_acceleration_rad_s2", hold.min_acceleration_rad_s2, Range::nonNegative());
  hold.max_s = rh.number("max_s", hold.max_s, Range{0.0, kMaxReversalHoldS, true});
  hold.release_nm = rh.vec2("release_nm", hold.release_nm, Range::nonNegative());
  rh.finish();
  const YamlSection t = s.section("threshold");
  ThresholdSettings& th = e->post.threshold;
  th.enabled = t.boolean("enabled", th.enabled);
  const Vec2 v = t.vec2("velocity_band_rad_s", Vec2(th.low_velocity_rad_s, th.high_velocity_rad_s), Range::positive());
  if (v[1] <= v[0]) t.fail("velocity_band_rad_s", "expected [low, high] with low < high");
  th.low_velocity_rad_s = v[0];
  th.high_velocity_rad_s = v[1];
  const Vec2 nm = t.vec2("torque_nm", Vec2(th.low_velocity_nm, th.high_velocity_nm), Range::nonNegative());
  th.low_velocity_nm = nm[0];
  th.high_velocity_nm = nm[1];
  t.finish();
  const YamlSection a = s.section("low_velocity_average");
  LowVelocityAverageSettings& av = e->post.average;
  av.enabled = a.boolean("enabled", av.enabled);
  av.velocity_rad_s = a.number("velocity_rad_s", av.velocity_rad_s, Range::positive());
  av.window_s = a.number("window_s", av.window_s, Range{0.0, 60.0, true});
  a.finish();
  e->post.force_deadband_n = s.number("force_deadband_n", e->post.force_deadband_n, Range::nonNegative());
  const YamlSection p = s.section("pinv");
  e->post.pinv_min_singular_m = p.number("min_singular_value_m", e->post.pinv_min_singular_m, Range::positive());
  e->post.pinv_damping_m = p.number("damping_m", e->post.pinv_damping_m, Range::positive());
  p.finish();
  const std::string ref = s.choice("reference", "sim_truth", {"sim_truth", "sensor", "none"});
  e->reference = ref == "sensor" ? ForceReference::kSensor
               : ref == "none"   ? ForceReference::kNone
                                 : ForceReference::kSimTruth;
  e->score_rate_hz = s.number("score_rate_hz", std::min(e->score_rate_hz, rate_hz), Range{0.0, rate_hz, true});
  // Scoring samples every round(rate / score_rate) cycles: that is the rate it runs at.
  e->score_rate_hz = rate_hz / std::max(1.0, std::round(rate_hz / e->score_rate_hz));
  e->zero_force_below_n = s.number("zero_force_below_n", e->zero_force_below_n, Range::positive());
  s.finish();
}

Vec3 vec3(const YamlSection& s, const std::string& key, const Vec3& fallback, Range range) {
  const std::vector<double> v = s.numbers(key, {fallback[0], fallback[1], fallback[2]}, 3, range);
  return Vec3(v[0], v[1], v[2]);
}

void readFts(const YamlSection& s, FtsConfig* f) {
  f->enabled = s.boolean("enabled", f->enabled);
  FtsSettings& p = f->processing;
  p.flip_y = s.boolean("flip_y", p.flip_y);
  p.force_offset_n = vec3(s, "force_offset_n", p.force_offset_n, Range::between(-1e4, 1e4));
  p.moment_offset_nm = vec3(s, "moment_offset_nm", p.moment_offset_nm, Range::between(-1e4, 1e4));
  p.end_effector_weight_n = s.number("end_effector_weight_n", p.end_effector_weight_n, Range::between(0.0, 1e3));
  p.threshold_n = s.number("threshold_n", p.threshold_n, Range::nonNegative());
  s.finish();
}

void readCompliance(const YamlSection& s, ComplianceSettings* c) {
  c->enabled = s.boolean("enabled", c->enabled);
  c->allow_estimator_reversal_hold = s.boolean("allow_estimator_reversal_hold", c->allow_estimator_reversal_hold);
  c->source = s.choice("source", "sensor", {"sensor", "estimate"}) == "estimate" ? ComplianceSource::kEstimate
                                                                                : ComplianceSource::kSensor;
  AdmittanceSettings& a = c->admittance;
  a.mass_kg = vec3(s, "mass_kg", a.mass_kg, Range::positive());
  a.damping_ns_m = vec3(s, "damping_ns_m", a.damping_ns_m, Range::nonNegative());
  a.stiffness_n_m = vec3(s, "stiffness_n_m", a.stiffness_n_m, Range::nonNegative());
  a.max_deflection_m = s.number("max_deflection_m", a.max_deflection_m, Range::positive());
  a.max_speed_m_s = s.number("max_speed_m_s", a.max_speed_m_s, Range::positive());
  a.max_joint_speed_rad_s = s.number("max_joint_speed_rad_s", a.max_joint_speed_rad_s, Range::positive());
  a.max_joint_accel_rad_s2 = s.number("max_joint_accel_rad_s2", a.max_joint_accel_rad_s2, Range::positive());
  a.force_deadband_n = s.number("force_deadband_n", a.force_deadband_n, Range::nonNegative());
  a.ramp_s = s.number("ramp_s", a.ramp_s, Range::nonNegative());
  a.soft_limit_margin_rad = s.number("soft_limit_margin_rad", a.soft_limit_margin_rad, Range::nonNegative());
  s.finish();
}

void readRealtime(const YamlSection& s, RealtimeSettings* r) {
  r->enforce = s.choice("policy", r->enforce ? "enforce" : "warn", {"enforce", "warn"}) == "enforce";
  r->priority = s.integer("priority", r->priority, Range::between(1, 99));
  r->cpu = s.integer("cpu", r->cpu, Range::between(-1, 1023));
  r->deadline_tolerance_us = s.number("deadline_tolerance_us", r->deadline_tolerance_us, Range::positive());
  r->max_consecutive_misses = s.integer("max_consecutive_misses", r->max_consecutive_misses, Range::between(1, 1000000));
  r->hard_limit_us = s.number("hard_limit_us", r->hard_limit_us, Range::positive());
  if (r->hard_limit_us < r->deadline_tolerance_us) s.fail("hard_limit_us", "must not be below deadline_tolerance_us");
  r->logger_period_ms = s.number("logger_period_ms", r->logger_period_ms, Range::between(0.1, 1000.0));
  r->status_period_s = s.number("status_period_s", r->status_period_s, Range::between(0.01, 3600.0));
  r->socket_path = s.text("socket", r->socket_path);
  if (r->socket_path.size() > 100) s.fail("socket", "path longer than a Unix socket allows (100 characters)");
  const std::string mode = s.text("socket_mode", "0660");
  char* end = nullptr;
  const long m = std::strtol(mode.c_str(), &end, 8);
  if (mode.empty() || *end != '\0' || m < 0 || m > 0777) s.fail("socket_mode", "expected an octal mode such as 0660");
  r->socket_mode = static_cast<int>(m);
  r->socket_group = s.text("socket_group", r->socket_group);
  r->stack_prefault_kib = s.integer("stack_prefault_kib", r->stack_prefault_kib, Range::between(16, 64));
  r->cpu_dma_latency_us = s.integer("cpu_dma_latency_us", r->cpu_dma_latency_us, Range::between(-1, 1000000));
  s.finish();
}

// telemetry.udp (docs/telemetry.md). The datagrams are drawn from the control records, so
// the rate cannot exceed theirs; the host is a numeric IPv4 address (no name lookup).
void readTelemetry(const YamlSection& telemetry, const RunSettings& run, TelemetrySettings* t) {
  const YamlSection s = telemetry.section("udp");
  t->enabled = s.boolean("enabled", t->enabled);
  t->host = s.text("host", t->host);
  in_addr address{};
  if (t->host != "localhost" && inet_pton(AF_INET, t->host.c_str(), &address) != 1) {
    s.fail("host", "'" + printableText(t->host) + "' is not a numeric IPv4 address (e.g. 127.0.0.1) or localhost");
  }
  // Issue 29: a destination the datagrams reach. Broadcast, "this network" (0/8) and the
  // reserved 240/4 drop every datagram (sendto fails, or nobody listens); multicast
  // (224/4) needs its hop count.
  const std::uint32_t host = t->host == "localhost" ? 0x7f000001u : ntohl(address.s_addr);
  t->multicast_ttl = s.integer("multicast_ttl", t->multicast_ttl, Range::between(0, 255));
  if ((host >> 24) == 0 || (host >> 28) == 0xf) {
    s.fail("host", "'" + printableText(t->host) + "' is " + (host == 0xffffffffu ? "the broadcast address" :
                   (host >> 24) == 0 ? "in 0.0.0.0/8 (this network)" : "in the reserved 240.0.0.0/4") +
                       ": give a unicast or loopback address, or a multicast group with telemetry.udp.multicast_ttl");
  }
  if ((host >> 28) == 0xe && t->multicast_ttl == 0) {
    s.fail("multicast_ttl", "required for the multicast host '" + printableText(t->host) +
                                "': the hops its datagrams may take (1 for the local network)");
  }
  if ((host >> 28) != 0xe && t->multicast_ttl != 0) {
    s.fail("multicast_ttl", "only for a multicast host (224.0.0.0/4), not '" + printableText(t->host) + "'");
  }
  t->port = s.integer("port", t->port, Range::between(1, 65535));
  t->rate_hz = s.number("rate_hz", t->rate_hz, Range::between(0.1, 20000.0));
  if (t->enabled && t->rate_hz > run.control_log_rate_hz) {
    char record_rate[32];
    std::snprintf(record_rate, sizeof record_rate, "%g", run.control_log_rate_hz);
    s.fail("rate_hz", std::string("must not exceed run.control_log_rate_hz (") + record_rate +
                          " Hz): the datagrams are drawn from the control records");
  }
  s.finish();
  telemetry.finish();
}

void readParams(const YamlSection& s, ParamsSettings* p) {
  p->load = s.text("load", p->load);
  p->save = s.text("save", p->save);
  if (!p->save.empty()) {
    // Refused now rather than after the whole run (issue 11); nothing is created.
    const std::string::size_type slash = p->save.rfind('/');
    const std::string parent = slash == std::string::npos ? "." : slash == 0 ? "/" : p->save.substr(0, slash);
    struct stat st;
    if (slash + 1 == p->save.size()) s.fail("save", "'" + p->save + "' names a directory, not a file");
    if (::stat(parent.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      s.fail("save", "directory '" + parent + "' does not exist");
    }
    if (::access(parent.c_str(), W_OK | X_OK) != 0) s.fail("save", "directory '" + parent + "' is not writable");
    struct statfs fs;
    if (::statfs(parent.c_str(), &fs) == 0 &&
        (fs.f_type == PROC_SUPER_MAGIC || fs.f_type == SYSFS_MAGIC || fs.f_type == DEVPTS_SUPER_MAGIC ||
         fs.f_type == DEBUGFS_MAGIC || fs.f_type == CGROUP2_SUPER_MAGIC)) {
      s.fail("save", "'" + parent + "' is a kernel file system (/proc, /sys), not a place for a file");
    }
    if (::lstat(p->save.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
      s.fail("save", "'" + p->save + "' exists and is not a regular file");
    }
  }
  p->save_on_stop = s.boolean("save_on_stop", p->save_on_stop);
  s.finish();
}

}  // namespace

std::string modelBeyondTheDrives(const ArmSettings& arm, const Vec9& a_hat) {
  // The starting model must not ask for more than the drives give at any pose: its gravity
  // torque is at most |a8| + |a9| on joint 1 and |a9| on joint 2.
  const double gravity_nm[kJoints] = {std::abs(a_hat[7]) + std::abs(a_hat[8]), std::abs(a_hat[8])};
  for (int j = 0; j < kJoints; ++j) {
    const DriveConstants& d = arm.drive[j];
    const double max_torque_nm = d.output_limit_v * d.km_nm_per_a * d.gear * d.command_a_per_v;
    if (gravity_nm[j] > max_torque_nm) {
      return "joint " + std::to_string(j + 1) + ": its gravity terms ask for up to " + std::to_string(gravity_nm[j]) +
             " N m, beyond the " + std::to_string(max_torque_nm) + " N m the drive gives at arm.output_limit_v";
    }
  }
  return "";
}

std::string modelInertiaNotPositive(const ArmSettings& arm, const Vec9& a_hat) {
  constexpr int kSteps = 1440;
  const double range_rad = std::min(arm.soft_limit_rad[1], M_PI);
  for (int k = 0; k <= kSteps; ++k) {
    const double q2 = -range_rad + 2.0 * range_rad * k / kSteps;
    const Mat22 h = inertiaMatrix(a_hat, JointAngles(Vec2(0.0, q2)));
    const double det = h(0, 0) * h(1, 1) - h(0, 1) * h(1, 0);
    if (!(h(0, 0) > 0.0) || !(h(1, 1) > 0.0) || !(det > 0.0)) {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "the inertia matrix H(q) is not positive definite at q2 = %.4f rad (H = [[%.6g, %.6g], [%.6g, "
                    "%.6g]], det %.6g; a1 = %.6g, a2 = %.6g, a3 = %.6g, a4 = %.6g), inside arm.soft_limit_rad",
                    q2, h(0, 0), h(0, 1), h(1, 0), h(1, 1), det, a_hat[0], a_hat[1], a_hat[2], a_hat[3]);
      return buf;
    }
  }
  return "";
}

std::string dofName(DofMode mode) {
  switch (mode) {
    case DofMode::kPitchOnly: return "pitch";
    case DofMode::kRollOnly: return "roll";
    case DofMode::kTwoDof: break;
  }
  return "two";
}

std::string referenceName(ForceReference reference) {
  switch (reference) {
    case ForceReference::kSensor: return "sensor";
    case ForceReference::kNone: return "none";
    case ForceReference::kSimTruth: break;
  }
  return "sim_truth";
}

std::string estimatorName(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::kResidual: return "residual";
    case EstimatorKind::kMomentum: return "momentum";
    case EstimatorKind::kNone: break;
  }
  return "none";
}

namespace {

void readCollisionLevels(const YamlSection& s, CollisionLevels* l) {
  l->joint_nm = s.vec2("joint_nm", l->joint_nm, Range{0.0, 1e3, true});
  l->cartesian_n = s.number("cartesian_n", l->cartesian_n, Range{0.0, 1e4, true});
  s.finish();
}

void readCollision(const YamlSection& s, bool fts_enabled, double rate_hz, CollisionConfig* c) {
  CollisionSettings& d = c->detection;
  d.enabled = s.boolean("enabled", d.enabled);
  readCollisionLevels(s.section("contact_threshold"), &d.contact);
  readCollisionLevels(s.section("collision_threshold"), &d.collision);
  if ((d.collision.joint_nm - d.contact.joint_nm).minCoeff() < 0.0 || d.collision.cartesian_n < d.contact.cartesian_n) {
    s.fail("collision_threshold", "must not be below collision.contact_threshold");
  }
  const YamlSection a = s.section("raised");
  d.accelerating_factor = a.number("accelerating_factor", d.accelerating_factor, Range::between(1.0, 100.0));
  d.reversal_factor = a.number("reversal_factor", d.reversal_factor, Range::between(1.0, 100.0));
  d.accelerating_rad_s2 = a.number("accelerating_rad_s2", d.accelerating_rad_s2, Range{0.0, 1e3, true});
  d.reversal_velocity_rad_s = a.number("reversal_velocity_rad_s", d.reversal_velocity_rad_s, Range::between(0.0, 10.0));
  a.finish();
  d.debounce_s = s.number("debounce_s", d.debounce_s, Range::between(0.0, 0.1));
  d.clear_s = s.number("clear_s", d.clear_s, Range::between(0.0, 60.0));
  d.arm_after_s = s.number("arm_after_s", d.arm_after_s, Range::between(0.0, 600.0));
  d.rearm_after_s = s.number("rearm_after_s", d.rearm_after_s, Range::between(0.0, 600.0));
  c->observer_gain_per_s = s.number("observer_gain_per_s", std::min(c->observer_gain_per_s, 0.5 * rate_hz),
                                    Range{0.0, rate_hz, true});  // K_O dt <= 1
  c->observer_velocity_cutoff_hz =
      s.number("observer_velocity_cutoff_hz", std::min(c->observer_velocity_cutoff_hz, 0.3 * rate_hz),
               Range{0.0, 0.45 * rate_hz, true});
  const std::string r = s.choice("reaction", "stop", {"none", "stop", "comply", "retreat"});
  c->reaction = r == "none"      ? CollisionReaction::kNone
               : r == "comply"  ? CollisionReaction::kComply
               : r == "retreat" ? CollisionReaction::kRetreat
                                : CollisionReaction::kStop;
  d.contact_only = c->reaction == CollisionReaction::kNone;
  const YamlSection rt = s.section("retreat");
  c->retreat_distance_rad = rt.number("distance_rad", c->retreat_distance_rad, Range::between(0.0, 0.5));
  c->retreat_accel_rad_s2 = rt.number("accel_rad_s2", c->retreat_accel_rad_s2, Range{0.0, 20.0, true});
  rt.finish();
  const YamlSection cp = s.section("comply");
  c->comply_damping_nm_s_rad = cp.number("damping_nm_s_rad", c->comply_damping_nm_s_rad, Range::between(0.0, 1e3));
  c->comply_max_drift_rad = cp.number("max_drift_rad", c->comply_max_drift_rad, Range{0.0, 3.2, true});
  c->comply_max_time_s = cp.number("max_time_s", c->comply_max_time_s, Range{0.0, 3600.0, true});
  cp.finish();
  const YamlSection g = s.section("adaptation_gate");
  const std::string src = g.choice("source", "estimate", {"off", "estimate", "sensor"});
  c->gate = src == "off" ? ContactGate::kOff : src == "sensor" ? ContactGate::kSensor : ContactGate::kEstimate;
  if (c->gate == ContactGate::kSensor && !fts_enabled) g.fail("source", "'sensor' needs fts.enabled: true");
  c->gate_holdoff_s = g.number("holdoff_s", c->gate_holdoff_s, Range::between(0.0, 600.0));
  c->gate_sensor_n = g.number("sensor_n", c->gate_sensor_n, Range{0.0, 1e4, true});
  g.finish();
  s.finish();
}

}  // namespace

const char* collisionReactionName(CollisionReaction reaction) {
  switch (reaction) {
    case CollisionReaction::kStop: return "stop";
    case CollisionReaction::kComply: return "comply";
    case CollisionReaction::kRetreat: return "retreat";
    case CollisionReaction::kNone: break;
  }
  return "none";
}

const char* contactGateName(ContactGate gate) {
  switch (gate) {
    case ContactGate::kEstimate: return "estimate";
    case ContactGate::kSensor: return "sensor";
    case ContactGate::kOff: break;
  }
  return "off";
}

std::string phaseTypeName(PhaseType type) {
  switch (type) {
    case PhaseType::kLine: return "line";
    case PhaseType::kMoveTo: return "move_to";
    case PhaseType::kSinusoids: return "sinusoids";
    case PhaseType::kBrake: return "brake";
    case PhaseType::kHold: break;
  }
  return "hold";
}

void loadConfig(const std::string& path, const std::vector<std::string>& overrides, LoadedConfig* out) {
  loadConfig(std::vector<std::string>{path}, overrides, out);
}

// "a.yaml + b.yaml": the files as given (--config), without the files they extend.
static std::string joinedPaths(const std::vector<std::string>& paths) {
  std::string out;
  for (const std::string& p : paths) out += (out.empty() ? "" : " + ") + p;
  return out;
}

void composeConfigTree(const std::vector<std::string>& paths, const std::vector<std::string>& overrides,
                       LoadedConfig* out) {
  if (paths.empty()) throw ConfigError("no configuration given: use --config FILE");
  out->source = ConfigSource{};
  // Composition (issue 17): each later file overrides the earlier ones key by key; the
  // files a file extends come before it (issue 27).
  const std::vector<ComposedFile> files = expandExtends(paths);
  for (const ComposedFile& f : files) out->source.files.push_back(f.path);
  // An empty value is an error in every file (issue 29); a later file's over a map is
  // named by the merge first, with the earlier file's line.
  refuseEmptyValues(files.front().root, files.front().path);
  out->root = files.front().root;
  for (std::size_t i = 1; i < files.size(); ++i) {
    mergeOverlay(out->root, files[i].root, static_cast<int>(i), out->source);
    refuseEmptyValues(files[i].root, files[i].path);
  }
  for (const std::string& o : overrides) applyOverride(out->root, o, out->source);
  out->comedi_node = YAML::Node();
  if (out->root["hal"] && out->root["hal"].IsMap()) out->comedi_node = out->root["hal"]["comedi"];
}

void loadConfig(const std::vector<std::string>& paths, const std::vector<std::string>& overrides, LoadedConfig* out) {
  composeConfigTree(paths, overrides, out);

  Config& cfg = out->config;
  {
    // Reset through a named default: GCC 12 warns of an uninitialised std::string when a
    // temporary Config is move-assigned (a false positive of its -Wmaybe-uninitialized).
    Config defaults;
    std::swap(cfg, defaults);
  }
  cfg.source_file = joinedPaths(paths);
  cfg.source_files = out->source.files;
  YamlSection top(out->source, out->root, "", out->source.effective);
  const int version = top.integer("armd_config", kConfigSchemaVersion, Range::between(1, 1000));
  if (version != kConfigSchemaVersion) {
    top.fail("armd_config", "schema version " + std::to_string(version) + " is not supported (this armd reads " +
                                std::to_string(kConfigSchemaVersion) + ")");
  }
  readRun(top.section("run"), &cfg.run);
  readArm(top.section("arm"), &cfg.arm);
  readState(top.section("state_estimation"), &cfg.state);
  const YamlSection controller = top.section("controller");
  readController(controller, cfg.run.rate_hz, &cfg.controller, &cfg.initial_a_hat, &cfg.dither_on_hardware);
  const std::string beyond = modelBeyondTheDrives(cfg.arm, cfg.initial_a_hat);
  if (!beyond.empty()) controller.fail("initial_a_hat", beyond);
  cfg.controller.dof = cfg.run.dof;
  readTrajectory(top.section("trajectory"), &cfg);
  readExcitation(top.section("excitation"), &cfg.excitation);
  readParams(top.section("params"), &cfg.params);
  readEstimator(top.section("estimator"), cfg.run.rate_hz, &cfg.estimator);
  readFts(top.section("fts"), &cfg.fts);
  readRealtime(top.section("realtime"), &cfg.realtime);
  readTelemetry(top.section("telemetry"), cfg.run, &cfg.telemetry);
  const YamlSection compliance = top.section("compliance");
  readCompliance(compliance, &cfg.compliance);
  readCollision(top.section("collision"), cfg.fts.enabled, cfg.run.rate_hz, &cfg.collision);
  cfg.compliance.admittance.links = cfg.arm.links;
  cfg.compliance.admittance.soft_limit_rad = cfg.arm.soft_limit_rad;
  if (!(cfg.compliance.admittance.soft_limit_margin_rad < cfg.arm.soft_limit_rad.minCoeff())) {
    compliance.fail("soft_limit_margin_rad", "must be below arm.soft_limit_rad of both joints (" +
                                                 std::to_string(cfg.arm.soft_limit_rad.minCoeff()) + " rad)");
  }
  cfg.compliance.admittance.pinv_min_singular_m = cfg.estimator.post.pinv_min_singular_m;
  cfg.compliance.admittance.pinv_damping_m = cfg.estimator.post.pinv_damping_m;
  if (cfg.compliance.enabled) {  // the trapezoidal admittance step must resolve the fastest mode
    const AdmittanceSettings& a = cfg.compliance.admittance;
    for (int k = 0; k < 3; ++k) {
      const double n = admittanceStepNumber(a.mass_kg[k], a.damping_ns_m[k], a.stiffness_n_m[k], 1.0 / cfg.run.rate_hz);
      if (n >= 1.0) {
        compliance.fail(
            "damping_ns_m", "axis " + std::to_string(k) + ": dt |s| of the fastest mode is " + std::to_string(n) +
                                " at run.rate_hz (dt c/m for k = 0); the trapezoidal step needs < 1: raise mass_kg, "
                                "lower damping_ns_m / stiffness_n_m, or raise the rate");
      }
    }
  }
  if (cfg.compliance.enabled && cfg.compliance.source == ComplianceSource::kSensor && !cfg.fts.enabled) {
    compliance.fail("source", "'sensor' needs fts.enabled: true");
  }
  if (cfg.compliance.enabled && cfg.compliance.source == ComplianceSource::kEstimate && !cfg.estimator.enabled) {
    compliance.fail("source", "'estimate' needs estimator.enabled: true");
  }
  cfg.fts.processing.pinv_min_singular_m = cfg.estimator.post.pinv_min_singular_m;
  cfg.fts.processing.pinv_damping_m = cfg.estimator.post.pinv_damping_m;
  if (cfg.estimator.enabled && cfg.estimator.reference == ForceReference::kSensor && !cfg.fts.enabled) {
    throw ConfigError(out->source.fileOf("estimator.reference") + ": estimator.reference: 'sensor' needs fts.enabled: true");
  }

  const YamlSection safety = top.section("safety");
  cfg.safety.max_tracking_error_rad =
      safety.number("max_tracking_error_rad", cfg.safety.max_tracking_error_rad, Range{0.0, 2.0, true});
  cfg.safety.max_saturated_s = safety.number("max_saturated_s", cfg.safety.max_saturated_s, Range{0.0, 1.0, true});
  cfg.safety.saturation_window_s =
      safety.number("saturation_window_s", cfg.safety.saturation_window_s, Range{0.0, 10.0, true});
  cfg.safety.max_saturated_fraction =
      safety.number("max_saturated_fraction", cfg.safety.max_saturated_fraction, Range{0.0, 1.0, true});
  const double window_cycles = std::round(cfg.safety.saturation_window_s * cfg.run.rate_hz);
  if (std::ceil(cfg.safety.max_saturated_fraction * window_cycles) < 2.0) {
    safety.fail("saturation_window_s", "with max_saturated_fraction that is fewer than 2 cycles at run.rate_hz: "
                                       "every saturated cycle would stop the arm");
  }
  if (cfg.safety.max_saturated_s > cfg.safety.saturation_window_s * cfg.safety.max_saturated_fraction) {
    safety.fail("max_saturated_s", "longer than saturation_window_s x max_saturated_fraction: the window rule would "
                                   "always stop a run of saturation first (raise the window or lower this)");
  }
  if (cfg.safety.saturation_window_s * cfg.run.rate_hz > static_cast<double>(kMaxSaturationWindowCycles)) {
    safety.fail("saturation_window_s", "at most " + std::to_string(kMaxSaturationWindowCycles) +
                                           " cycles at run.rate_hz");
  }
  cfg.safety.brake_decel_rad_s2 =
      safety.number("brake_decel_rad_s2", cfg.safety.brake_decel_rad_s2, Range{0.0, 20.0, true});
  cfg.safety.max_speed_rad_s = safety.number("max_speed_rad_s", cfg.safety.max_speed_rad_s, Range{0.0, 10.0, true});
  cfg.safety.max_accel_rad_s2 =
      safety.number("max_accel_rad_s2", cfg.safety.max_accel_rad_s2, Range{0.0, 100.0, true});
  safety.finish();

  const YamlSection hal = top.section("hal");
  cfg.backend = hal.choice("backend", cfg.backend, {"sim", "comedi", "mujoco"});
  const bool simulated = cfg.backend == "sim" || cfg.backend == "mujoco";  // the arm's truth is known
  hal.raw("comedi");
  hal.raw("jr3");
  hal.finish();
  if (out->root["hal"]) {
    out->comedi_node = out->root["hal"]["comedi"];
    out->jr3_node = out->root["hal"]["jr3"];
  }

  // On the real arm the deadline policy's limits are bounded by the period (issue 18): a
  // wake-up 10 periods late, or late for 0.1 s in a row, is a stop whatever the file says.
  if (!simulated) {
    const YamlSection rt = top.section("realtime");
    const double period_us = 1e6 / cfg.run.rate_hz;
    if (cfg.realtime.hard_limit_us > 10.0 * period_us) {
      rt.fail("hard_limit_us", "at most 10 periods (" + std::to_string(10.0 * period_us) +
                                   " us at run.rate_hz) on hal.backend " + cfg.backend);
    }
    const double max_misses = std::floor(0.1 * cfg.run.rate_hz);
    if (cfg.realtime.max_consecutive_misses > max_misses) {
      rt.fail("max_consecutive_misses", "at most 0.1 s of cycles (" + std::to_string(static_cast<int>(max_misses)) +
                                            " at run.rate_hz) on hal.backend " + cfg.backend);
    }
  }
  // What the rig-like tuning added, on the real arm only where a key says so (issue 17).
  const DitherSettings& dither = cfg.controller.dither;
  const bool dithers = dither.amplitude_nm.maxCoeff() > 0.0 || dither.hinge_fraction > 0.0;
  if (!simulated && dithers && cfg.estimator.enabled && !cfg.dither_on_hardware) {
    // Blamed on the key that decided it: an explicit false, else the amplitude given.
    const YamlSection d = controller.section("dither");
    const char* key = d.has("allow_on_hardware") ? "allow_on_hardware"
                      : d.has("hinge_fraction")  ? "hinge_fraction"
                                                 : "amplitude_nm";
    d.fail(key, "a torque dither on hal.backend " + cfg.backend +
                    " shakes the real arm; set controller.dither.allow_on_hardware: true to allow it");
  }
  if (!simulated && cfg.compliance.enabled && cfg.compliance.source == ComplianceSource::kEstimate &&
      cfg.estimator.reversal_hold.enabled && !cfg.compliance.allow_estimator_reversal_hold) {
    const bool explicit_no = compliance.has("allow_estimator_reversal_hold");
    const YamlSection hold = top.section("estimator").section("reversal_hold");
    const std::string message = "with compliance on the estimate on hal.backend " + cfg.backend +
                                " the held estimate (estimator.reversal_hold) can hide a real force for up to max_s; "
                                "set compliance.allow_estimator_reversal_hold: true to allow it";
    if (explicit_no) compliance.fail("allow_estimator_reversal_hold", message);
    hold.fail("enabled", message);
  }
  if (!simulated && cfg.estimator.enabled && cfg.estimator.reference == ForceReference::kSimTruth) {
    throw ConfigError(out->source.fileOf("estimator.reference") +
                      ": estimator.reference: 'sim_truth' exists only in simulation; use sensor or none");
  }
  if (!simulated && out->root["sim"] && !out->root["sim"].IsNull()) {
    throw ConfigError(out->source.fileOf("sim") + ":" + std::to_string(out->root["sim"].Mark().line + 1) +
                      ": sim: a simulation section in a configuration for hal.backend " + cfg.backend);
  }
  top.raw("sim");
  out->sim_node = out->root["sim"];
  if (cfg.backend != "mujoco" && out->root["mujoco"] && !out->root["mujoco"].IsNull()) {
    throw ConfigError(out->source.fileOf("mujoco") + ":" + std::to_string(out->root["mujoco"].Mark().line + 1) +
                      ": mujoco: a MuJoCo section in a configuration for hal.backend " + cfg.backend);
  }
  top.raw("mujoco");
  out->mujoco_node = out->root["mujoco"];
  top.finish();

}

namespace {
YamlSection halSubsection(LoadedConfig& loaded, const char* key, YAML::Node node) {
  if (!loaded.source.effective["hal"].IsMap()) loaded.source.effective["hal"] = YAML::Node(YAML::NodeType::Map);
  if (!loaded.source.effective["hal"][key].IsMap()) {
    loaded.source.effective["hal"][key] = YAML::Node(YAML::NodeType::Map);
  }
  return YamlSection(loaded.source, node, std::string("hal.") + key, loaded.source.effective["hal"][key]);
}
}  // namespace

DeadlineLimits deadlineLimits(const RealtimeSettings& realtime) {
  DeadlineLimits limits;
  limits.tolerance_s = realtime.deadline_tolerance_us * 1e-6;
  limits.hard_limit_s = realtime.hard_limit_us * 1e-6;
  limits.max_consecutive_misses = static_cast<std::uint64_t>(realtime.max_consecutive_misses);
  return limits;
}

YamlSection comediSection(LoadedConfig& loaded) { return halSubsection(loaded, "comedi", loaded.comedi_node); }
YamlSection jr3Section(LoadedConfig& loaded) { return halSubsection(loaded, "jr3", loaded.jr3_node); }

YamlSection mujocoSection(LoadedConfig& loaded) {
  if (!loaded.source.effective["mujoco"].IsMap()) loaded.source.effective["mujoco"] = YAML::Node(YAML::NodeType::Map);
  return YamlSection(loaded.source, loaded.mujoco_node, "mujoco", loaded.source.effective["mujoco"]);
}

YamlSection simSection(LoadedConfig& loaded) {
  YAML::Node eff = loaded.source.effective["sim"];
  if (!eff.IsMap()) {
    loaded.source.effective["sim"] = YAML::Node(YAML::NodeType::Map);
  }
  return YamlSection(loaded.source, loaded.sim_node, "sim", loaded.source.effective["sim"]);
}

}  // namespace armd
