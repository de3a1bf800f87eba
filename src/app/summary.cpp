#include "summary.hpp"

#include "armd/runtime/mode_machine.hpp"

#include "log_drain.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "armd/core/arm_model.hpp"
#include "armd/scoring/compliance_scoring.hpp"
#include "armd/scoring/force_scoring.hpp"
#include "armd/scoring/training_scoring.hpp"

namespace armd {

namespace {

using Json = nlohmann::ordered_json;  // keys in insertion order; NaN and Inf become null

std::vector<double> toVector(const Vec9& v) { return std::vector<double>(v.data(), v.data() + kParams); }
std::vector<double> axes(const double v[3]) { return {v[0], v[1], v[2]}; }

// The figures both the summary and the log report.
struct ModelScores {
  Vec9 a_reference = Vec9::Zero();  // a_true in simulation, the model on the rig
  std::vector<double> a_error_pct;
  // Over the whole visited velocity range, and outside the plant's dry-friction band (a
  // step no network follows: MuJoCo's frictionloss; 0 for the plant).
  std::vector<double> friction_error_pct, velocity_lo, velocity_hi;
  std::vector<double> friction_outside_dry_band_pct, dry_band_rad_s;
  // In the controller's units (the truth divided by the Km ratio), simulation only.
  Vec9 a_controller_units = Vec9::Zero();
  std::vector<double> a_controller_units_error_pct;
  double stiction_band_rad_s = 0.0;  // the hinge band's upper edge
  std::vector<double> friction_outside_band_pct, friction_outside_band_peak_nm;
  std::vector<double> hinge_positive_nm, hinge_negative_nm, coulomb_nm, hinge_positive_pct, hinge_negative_pct;
  // Validation phases: the frozen model's torque against the command.
  std::vector<double> validation_pct, validation_lowpass_pct;  // unfiltered; through estimator.filter
  std::uint64_t validation_samples = 0;
  ReversalWindowSums reversal_window[kJoints];  // within ±0.1 s of the nominal's reversals, all phases
};

double coulombLevel(const sim::FrictionModel& f) {
  return f.kind == sim::FrictionModel::Kind::kNone ? 0.0 : f.coulomb_nm;
}

// The RMS error in the reversal windows [N m]; NaN (null) without a sample in one.
double reversalWindowRmsNm(const ReversalWindowSums& w) { return torqueRmsErrorNm(w.error_sq_sum, w.samples); }

ModelScores modelScores(const RunSummaryInputs& in) {
  ModelScores s;
  const CycleStats& st = in.cycle.stats();
  const Vec9& a_hat = in.cycle.controller().aHat();
  s.a_reference = in.truth ? in.truth->a_true : nominalParameters();
  for (int k = 0; k < kParams; ++k) {
    s.a_error_pct.push_back(100.0 * (a_hat[k] - s.a_reference[k]) / std::abs(s.a_reference[k]));
  }
  for (int i = 0; i < kJoints; ++i) {
    const bool trained = st.adapting_cycles > 0;
    const double lo = trained ? st.train_dq_d_min[i] : std::nan("");
    const double hi = trained ? st.train_dq_d_max[i] : std::nan("");
    s.velocity_lo.push_back(lo);
    s.velocity_hi.push_back(hi);
    // In N m, over the visited range, and leaving out |v| < the plant's dry-friction band.
    const auto truth_nm = [&](double v) { return in.truth->friction[i].velocityTorque(v); };
    const double band = in.truth ? in.truth->dry_friction_band_rad_s[i] : std::nan("");
    s.dry_band_rad_s.push_back(band);
    s.friction_error_pct.push_back(
        in.truth ? frictionErrorOutsideBand(in.cycle.controller(), i, truth_nm, lo, hi, 0.0).error_pct_of_peak
                 : std::nan(""));
    s.friction_outside_dry_band_pct.push_back(
        in.truth ? frictionErrorOutsideBand(in.cycle.controller(), i, truth_nm, lo, hi, band).error_pct_of_peak
                 : std::nan(""));
  }
  const AdaptiveController& c = in.cycle.controller();
  s.stiction_band_rad_s = in.cfg.controller.hinge.band_high_rad_s;
  if (in.truth) {
    const Vec2 ratio(in.truth->torque_constant_ratio[0], in.truth->torque_constant_ratio[1]);
    s.a_controller_units = parametersInControllerUnits(in.truth->a_true, ratio);
    for (int k = 0; k < kParams; ++k) {
      s.a_controller_units_error_pct.push_back(100.0 * (a_hat[k] - s.a_controller_units[k]) /
                                               std::abs(s.a_controller_units[k]));
    }
    for (int i = 0; i < kJoints; ++i) {
      const sim::FrictionModel& truth = in.truth->friction[i];
      const auto truth_nm = [&](double v) { return truth.velocityTorque(v) / ratio[i]; };
      const FrictionBandScore fb =
          frictionErrorOutsideBand(c, i, truth_nm, s.velocity_lo[i], s.velocity_hi[i], s.stiction_band_rad_s);
      s.friction_outside_band_pct.push_back(fb.error_pct_of_peak);
      s.friction_outside_band_peak_nm.push_back(fb.peak_nm);
      const double fc = coulombLevel(truth) / ratio[i];
      s.coulomb_nm.push_back(fc);
      s.hinge_positive_nm.push_back(c.hinge(i).positive());
      s.hinge_negative_nm.push_back(c.hinge(i).negative());
      s.hinge_positive_pct.push_back(fc > 0.0 ? 100.0 * c.hinge(i).positive() / fc : std::nan(""));
      s.hinge_negative_pct.push_back(fc > 0.0 ? -100.0 * c.hinge(i).negative() / fc : std::nan(""));
    }
  }
  const CycleScores& sc = in.logs.cycleScores();
  double err_sq[kJoints] = {0, 0}, cmd_sq[kJoints] = {0, 0}, err_lp_sq[kJoints] = {0, 0}, cmd_lp_sq[kJoints] = {0, 0};
  for (int p = 0; p < kMaxPhases; ++p) {
    s.validation_samples += sc.validation_samples[p];
    for (int i = 0; i < kJoints; ++i) {
      err_sq[i] += sc.validation_error_sq_sum[p][i];
      cmd_sq[i] += sc.validation_command_sq_sum[p][i];
      err_lp_sq[i] += sc.validation_error_lowpass_sq_sum[p][i];
      cmd_lp_sq[i] += sc.validation_command_lowpass_sq_sum[p][i];
      const ReversalWindowSums& w = sc.reversal_window[p][i];
      s.reversal_window[i].error_sq_sum += w.error_sq_sum;
      s.reversal_window[i].command_sq_sum += w.command_sq_sum;
      s.reversal_window[i].samples += w.samples;
      s.reversal_window[i].reversals += w.reversals;
    }
  }
  for (int i = 0; i < kJoints; ++i) {
    s.validation_pct.push_back(torqueRmsErrorPct(err_sq[i], cmd_sq[i]));
    s.validation_lowpass_pct.push_back(torqueRmsErrorPct(err_lp_sq[i], cmd_lp_sq[i]));
  }
  return s;
}

Json scoreJson(const ForceScore& s, EstimatorKind kind) {
  Json j;
  j["estimator"] = estimatorName(kind);
  j["rms_n"] = axes(s.rms_n);
  j["max_n"] = axes(s.max_n);
  j["p95_n"] = axes(s.p95_n);
  j["delay_ms"] = s.delay_ms;
  j["zero_force_rms_n"] = axes(s.zero_force_rms_n);
  j["nonzero_force_rms_n"] = axes(s.nonzero_force_rms_n);
  j["samples"] = s.samples;
  j["nonzero_force_samples"] = s.nonzero_force_samples;
  j["zero_force_samples"] = s.zero_force_samples;
  return j;
}

Json forceEstimateJson(const RunSummaryInputs& in) {
  const EstimatorSettings& est = in.cfg.estimator;
  Json j;
  if (!est.enabled || est.reference == ForceReference::kNone || in.logs.estimateSamples() == 0) {
    j["reference"] = "none";
    return j;
  }
  // The main estimator's numbers at the top level (SPEC 13), both in detail below.
  const ForceScore main = in.logs.mainScore();
  j["reference"] = referenceName(est.reference);
  j["rms_n"] = axes(main.rms_n);
  j["max_n"] = axes(main.max_n);
  j["p95_n"] = axes(main.p95_n);
  j["delay_ms"] = main.delay_ms;
  j["zero_force_rms_n"] = axes(main.zero_force_rms_n);
  j["main"] = scoreJson(main, est.main);
  if (est.shadow != EstimatorKind::kNone) j["shadow"] = scoreJson(in.logs.shadowScore(), est.shadow);
  if (in.logs.hasTruthScores()) {  // simulation with the JR3 as the reference: also against the truth
    Json t;
    t["reference"] = "sim_truth";
    t["main"] = scoreJson(in.logs.mainTruthScore(), est.main);
    if (est.shadow != EstimatorKind::kNone) t["shadow"] = scoreJson(in.logs.shadowTruthScore(), est.shadow);
    j["truth"] = t;
  }
  return j;
}

// estimator.torque_scale (issue 28 item 6): calibrated against the JR3 or not, where from;
// a simulated plant's truth beside it (true Km / the controller's, never used by the run).
Json torqueScaleJson(const RunSummaryInputs& in) {
  const EstimatorSettings& est = in.cfg.estimator;
  Json j;
  j["calibrated"] = est.torque_scale_calibrated;
  j["value"] = {est.torque_scale[0], est.torque_scale[1]};
  j["source"] = est.torque_scale_calibrated ? Json(est.torque_scale_source) : Json(nullptr);
  j["truth"] = in.truth != nullptr ? Json{in.truth->torque_constant_ratio[0], in.truth->torque_constant_ratio[1]}
                                   : Json(nullptr);
  return j;
}

ComplianceScore complianceScore(const RunSummaryInputs& in) {
  const std::vector<PushWindow> no_pushes;
  const std::vector<PushWindow>& pushes = in.truth ? in.truth->pushes : no_pushes;
  const WallContactSettings wall = in.truth ? in.truth->wall : WallContactSettings{};
  return scoreCompliance(in.logs.compliance(), pushes, in.cfg.compliance.admittance, wall);
}

Json complianceJson(const RunSummaryInputs& in) {
  const Config& cfg = in.cfg;
  const WallContactSettings wall = in.truth ? in.truth->wall : WallContactSettings{};
  const ComplianceScore score = complianceScore(in);
  const AdmittanceSettings& a = cfg.compliance.admittance;
  double slow = 0.0, fast = 0.0;
  admittanceTimeConstants(a.mass_kg[0], a.damping_ns_m[0], a.stiffness_n_m[0], &slow, &fast);
  Json j;
  j["source"] = cfg.compliance.source == ComplianceSource::kSensor ? "sensor" : "estimate";
  j["model_time_constants_s"] = {slow, fast};
  Json list = Json::array();
  for (const PushScore& p : score.pushes) {
    Json push;
    push["start_s"] = p.start_s;
    push["force_n"] = p.force_n;
    push["steady_deflection_m"] = p.steady_deflection_m;
    push["expected_deflection_m"] = p.expected_deflection_m;
    push["deflection_error_pct"] = p.deflection_error_pct;
    push["fitted_time_constant_s"] = p.fitted_time_constant_s;
    push["model_time_constant_s"] = p.model_time_constant_s;
    push["time_constant_error_pct"] = p.time_constant_error_pct;
    push["residual_after_release_m"] = p.residual_after_release_m;
    push["release_window_s"] = p.release_window_s;
    list.push_back(push);
  }
  j["pushes"] = list;
  j["no_push_drift_m"] = score.no_push_drift_m;
  j["no_push_window_s"] = score.no_push_window_s;
  const LimitCycleScore& lc = score.no_push_limit_cycle;
  j["no_push_limit_cycle"] = {{"window_s", lc.window_s},
                              {"peak_to_peak_m", lc.peak_to_peak_m},
                              {"dominant_frequency_hz", lc.dominant_frequency_hz},
                              {"dominant_amplitude_m", lc.dominant_amplitude_m},
                              {"dominant_axis", lc.dominant_axis < 0 ? "none" : std::string(1, "xyz"[lc.dominant_axis])},
                              {"threshold_m", lc.threshold_m},
                              {"limit_cycle", lc.limit_cycle}};
  if (wall.enabled) {
    const WallScore& w = score.wall;
    j["wall"] = {{"contact", w.contact},
                 {"first_contact_s", w.first_contact_s},
                 {"contact_losses", w.contact_losses},
                 {"settled_force_n", w.settled_force_n},
                 {"expected_force_n", w.expected_force_n},
                 {"nominal_penetration_m", w.nominal_penetration_m}};
  }
  return j;
}

Json histogramJson(const TimingHistogram& h) {
  const TimingHistogram::LogBins bins = h.logBins();
  Json upper = Json::array();  // the overflow bin's edge, +inf, as null
  for (double u : bins.upper_us) upper.push_back(std::isfinite(u) ? Json(u) : Json(nullptr));
  // No sample: the percentiles are not known (null), not 0.
  const auto known = [&h](double v) { return h.count() > 0 ? Json(v) : Json(nullptr); };
  return {{"p50", known(h.percentile(50))},
          {"p99", known(h.percentile(99))},
          {"p99_9", known(h.percentile(99.9))},
          {"p99.9", known(h.percentile(99.9))},  // deprecated (a dot in a key): removed in the next release
          {"max", known(h.max())},
          {"samples", h.count()},
          {"histogram", {{"lower_us", bins.lower_us}, {"upper_us", upper}, {"count", bins.count}}}};
}

Json excitationJson(const PlanReport& plan) {
  Json j = Json::object();
  for (const PhaseExcitation& pe : plan.excitation) {
    j[pe.name] = {{"phase", pe.phase},
                  {"min_eigenvalue", pe.report.min_eigenvalue},
                  {"condition_number", pe.report.condition_number},
                  {"plain_min_eigenvalue", pe.report.plain_min_eigenvalue},
                  {"plain_condition_number", pe.report.plain_condition_number},
                  {"visited_rbf_nodes", pe.report.visited_nodes},
                  {"poorly_exciting", pe.poorly_exciting}};
  }
  return j;
}

Json timingJson(const RunSummaryInputs& in) {
  Json j;
  j["rate_hz"] = in.cfg.run.rate_hz;
  if (in.realtime_run) {
    const RealtimeLoop& loop = in.realtime_run->loop();
    const RealtimeResult& r = loop.result();
    j["realtime_scheduling"] = r.realtime_scheduling;
    j["compute_us"] = histogramJson(loop.computeUs());
    j["wakeup_latency_us"] = histogramJson(loop.wakeupLatencyUs());
    j["overruns"] = r.overruns;
    j["deadline_tolerance_us"] = in.cfg.realtime.deadline_tolerance_us;
    j["deadline_misses"] = r.deadline_misses;
    j["max_consecutive_misses"] = r.max_consecutive_misses;
    j["minor_faults_after_warmup"] = static_cast<std::int64_t>(r.minor_faults_after_warmup);
  } else if (in.virtual_run) {
    Json compute = histogramJson(in.virtual_run->computeUs());
    compute["includes"] = "simulated plant (virtual clock)";
    j["compute_us"] = compute;
    j["overruns"] = in.virtual_run->overruns();
    if (in.virtual_run->simulatedTiming()) {  // sim.timing.wakeup_latency (issue 30)
      const DeadlinePolicy& d = in.virtual_run->deadlines();
      Json wakeup = histogramJson(in.virtual_run->wakeupLatencyUs());
      wakeup["simulated"] = true;
      j["wakeup_latency_us"] = wakeup;
      j["deadline_tolerance_us"] = in.cfg.realtime.deadline_tolerance_us;
      j["deadline_misses"] = d.misses();
      j["max_consecutive_misses"] = d.maxConsecutive();
      j["worst_lateness_us"] = d.worstLatenessS() * 1e6;
    }
  }
  return j;
}


}  // namespace

std::string faultText(const CycleStats& st) {
  std::string s = st.fault_what;
  if (st.fault_joint >= 0) s += " (joint " + std::to_string(st.fault_joint + 1) + ")";
  if (st.fault_errno != 0) s += std::string(": ") + std::strerror(st.fault_errno);
  return s;
}

const char* statusReason(CycleStatus s) {
  switch (s) {
    case CycleStatus::kFinished: return "completed";
    case CycleStatus::kSafetyStop: return "safety_stop";
    case CycleStatus::kHardwareFault: return "hardware_fault";
    case CycleStatus::kRunning: break;
  }
  return "running";
}

nlohmann::ordered_json collisionJson(const RunSummaryInputs& in) {
  const CollisionConfig& cc = in.cfg.collision;
  const CycleStats& st = in.cycle.stats();
  const CycleScores& sc = in.logs.cycleScores();
  nlohmann::ordered_json j;
  j["enabled"] = cc.detection.enabled;
  j["reaction"] = collisionReactionName(cc.reaction);
  j["adaptation_gate"] = contactGateName(cc.gate);
  j["count"] = st.collisions;
  j["contacts"] = st.contacts;
  // With reaction none, the contacts that crossed the collision thresholds (each would have
  // been reacted to); otherwise the collisions again.
  j["would_react"] = in.cycle.collisionDetector().wouldReact();
  j["would_react_first_s"] = in.cycle.collisionDetector().wouldReactFirstS();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double first_s = nan, latency_ms = nan;
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (int k = 0; k < st.collision_event_count; ++k) {
    const CollisionEvent& e = st.collision_events[k];
    const double onset = sc.collision_onset_s[k];
    const double latency = std::isfinite(onset) ? 1e3 * (e.t_s - onset) : nan;
    const bool collision = e.level == ContactLevel::kCollision;
    if (collision && !std::isfinite(first_s)) {
      first_s = e.t_s;
      latency_ms = latency;
    }
    nlohmann::ordered_json ev;
    ev["t_s"] = e.t_s;
    ev["level"] = contactLevelName(e.level);
    ev["joint_or_axis"] = collisionChannelName(e.channel);
    ev["value"] = e.value;
    ev["threshold"] = e.threshold;
    ev["peak"] = e.peak;
    ev["latency_ms"] = latency;  // null on the rig: no true onset there
    events.push_back(ev);
  }
  j["first_s"] = first_s;
  j["latency_ms"] = latency_ms;
  j["events"] = events;
  j["events_not_listed"] = st.collision_events_dropped;
  j["recoveries"] = st.recoveries;
  // The collision.comply bound that ended a comply reaction (braked to rest, held, latched).
  if (*st.comply_end_reason != '\0') {
    j["comply_ended"] = {{"bound", st.comply_end_reason}, {"t_s", st.comply_end_t_s}};
  } else {
    j["comply_ended"] = nullptr;
  }
  // The largest true contact force of the run (simulation; null on the rig).
  j["true_force_peak_n"] = in.truth != nullptr ? sc.true_force_peak_n : nan;
  j["adaptation_gated_cycles"] = st.gated_cycles;
  j["quiet_max"] = {{"joint_nm", {sc.quiet_max_joint_nm[0][0], sc.quiet_max_joint_nm[0][1]}},
                    {"cartesian_n", sc.quiet_max_cartesian_n[0]},
                    {"raised_joint_nm", {sc.quiet_max_joint_nm[1][0], sc.quiet_max_joint_nm[1][1]}},
                    {"raised_cartesian_n", sc.quiet_max_cartesian_n[1]}};
  return j;
}

// One joint's reversal-window figures: N m and % of the command's RMS in the windows,
// null without a sample in a window.
void addReversalWindowJoint(const ReversalWindowSums& w, Json* j) {
  (*j)["torque_rms_error_nm"].push_back(reversalWindowRmsNm(w));
  (*j)["torque_rms_error_pct"].push_back(torqueRmsErrorPct(w.error_sq_sum, w.command_sq_sum));
  (*j)["reversals"].push_back(w.reversals);
  (*j)["samples"].push_back(w.samples);
}

// validation.reversal_window: over all validation phases and per phase (issue 28, item 5).
Json reversalWindowJson(const RunSummaryInputs& in, const ModelScores& scores) {
  const CycleScores& sc = in.logs.cycleScores();
  Json all = Json::object(), phases = Json::object();
  all["window_s"] = ReversalWindow::kWindowS;
  all["velocity_floor_rad_s"] = ReversalWindow::kVelocityFloorRadS;
  for (int i = 0; i < kJoints; ++i) addReversalWindowJoint(scores.reversal_window[i], &all);
  for (int p = 0; p < in.cfg.plan.count && p < kMaxPhases; ++p) {
    if (sc.validation_samples[p] == 0) continue;
    Json phase = Json::object();
    for (int i = 0; i < kJoints; ++i) addReversalWindowJoint(sc.reversal_window[p][i], &phase);
    phases[in.cfg.phase_names[p]] = phase;
  }
  all["phases"] = phases;
  return all;
}

Json validationJson(const RunSummaryInputs& in, const ModelScores& scores) {
  const CycleScores& sc = in.logs.cycleScores();
  Json phases = Json::object(), phases_lowpass = Json::object();
  for (int p = 0; p < in.cfg.plan.count && p < kMaxPhases; ++p) {
    if (sc.validation_samples[p] == 0) continue;
    std::vector<double> pct, pct_lp;
    for (int i = 0; i < kJoints; ++i) {
      pct.push_back(torqueRmsErrorPct(sc.validation_error_sq_sum[p][i], sc.validation_command_sq_sum[p][i]));
      pct_lp.push_back(
          torqueRmsErrorPct(sc.validation_error_lowpass_sq_sum[p][i], sc.validation_command_lowpass_sq_sum[p][i]));
    }
    phases[in.cfg.phase_names[p]] = pct;
    phases_lowpass[in.cfg.phase_names[p]] = pct_lp;
  }
  // torque_rms_error_pct as the torques are; the low-passed figure under its own name,
  // with its cut-off (estimator.filter): above it the command is the position loop's
  // reply to encoder quantisation and chatter, which no model of the arm predicts.
  return {{"torque_rms_error_pct", scores.validation_pct},
          {"torque_rms_error_lowpass_pct", scores.validation_lowpass_pct},
          {"lowpass_cutoff_hz", in.cfg.estimator.filter.cutoff_hz},
          {"phases_lowpass", phases_lowpass},
          {"phases", phases},
          {"samples", scores.validation_samples},
          {"reversal_window", reversalWindowJson(in, scores)}};
}

// The scores in the controller's units, where the plant's truth is known (simulation).
void addControllerUnitsScores(const RunSummaryInputs& in, const ModelScores& scores, Json* out) {
  Json& s = *out;
  s["a_true_controller_units"] = toVector(scores.a_controller_units);
  s["a_error_controller_units_pct"] = scores.a_controller_units_error_pct;
  Json sig = Json::object();
  for (int k : in.cfg.excitation.significant) sig["a" + std::to_string(k + 1)] = scores.a_controller_units_error_pct[k];
  s["significant_error_controller_units_pct"] = sig;
  s["friction_outside_stiction_band"] = {{"band_rad_s", scores.stiction_band_rad_s},
                                         {"error_pct_of_peak", scores.friction_outside_band_pct},
                                         {"peak_nm", scores.friction_outside_band_peak_nm}};
  s["hinge"] = {{"positive_nm", scores.hinge_positive_nm},
                {"negative_nm", scores.hinge_negative_nm},
                {"coulomb_controller_units_nm", scores.coulomb_nm},
                {"positive_pct_of_coulomb", scores.hinge_positive_pct},
                {"negative_pct_of_coulomb", scores.hinge_negative_pct}};
}

std::string summaryJson(const RunSummaryInputs& in) {
  const CycleStats& st = in.cycle.stats();
  const AdaptiveController& controller = in.cycle.controller();
  const ModelScores scores = modelScores(in);
  Json s;
  s["armd_version"] = ARMD_VERSION;
  s["exit_code"] = in.exit_code;
  s["exit_reason"] = in.exit_reason;
  if (st.faults != kFaultNone) s["fault"] = faultText(st);
  if (!in.outcome.stop_detail.empty()) s["stop"] = in.outcome.stop_detail;
  s["config"] = in.cfg.source_file;
  s["config_files"] = in.cfg.source_files;
  s["backend"] = in.backend_name;
  s["clock"] = in.cfg.realtime_clock ? "realtime" : "virtual";
  s["sim_time_s"] = in.cycle.timeS();
  s["wall_time_s"] = in.wall_s;
  s["cycles"] = st.cycles;
  // The plan's training phase (planTrainingPhase: what retrain runs, and what makes a run a
  // training run for armd-report), null without one.
  const int training_phase = planTrainingPhase(in.cfg.plan);
  s["training_phase"] = training_phase >= 0 ? Json(training_phase) : Json(nullptr);
  s["arm_mode_at_end"] = armModeName(in.cycle.mode());
  s["a_hat"] = toVector(controller.aHat());
  s[in.truth ? "a_true" : "a_model"] = toVector(scores.a_reference);
  s["a_error_pct"] = scores.a_error_pct;
  Json significant = Json::object();
  for (int k : in.cfg.excitation.significant) significant["a" + std::to_string(k + 1)] = scores.a_error_pct[k];
  s["significant_error_pct"] = significant;
  s["friction_error_pct_of_peak"] = scores.friction_error_pct;  // the whole visited range (SPEC 13)
  s["friction_error_outside_dry_band"] = {{"band_rad_s", scores.dry_band_rad_s},
                                          {"error_pct_of_peak", scores.friction_outside_dry_band_pct}};
  s["friction_velocity_range_rad_s"] = {{"joint1", {scores.velocity_lo[0], scores.velocity_hi[0]}},
                                        {"joint2", {scores.velocity_lo[1], scores.velocity_hi[1]}}};
  if (in.truth) addControllerUnitsScores(in, scores, &s);
  if (scores.validation_samples > 0) s["validation"] = validationJson(in, scores);
  std::vector<double> rms, mx;
  for (int i = 0; i < kJoints; ++i) {
    rms.push_back(st.tracking_samples ? std::sqrt(st.tracking_sq_sum[i] / st.tracking_samples) : 0.0);
    mx.push_back(st.tracking_max[i]);
  }
  s["tracking_rms_rad"] = rms;
  s["tracking_max_rad"] = mx;
  s["force_estimate"] = forceEstimateJson(in);
  s["torque_scale"] = torqueScaleJson(in);
  if (in.cfg.compliance.enabled) s["compliance"] = complianceJson(in);
  s["collision"] = collisionJson(in);
  s["excitation"] = excitationJson(in.plan);
  s["rbf_out_of_range_visits"] = {controller.rbf(0).outOfRangeVisits(), controller.rbf(1).outOfRangeVisits()};
  s["output_clamped_cycles"] = st.clamped_cycles;
  s["dither"] = {{"cycles", st.dither_cycles}, {"capped_cycles", st.dither_capped_cycles}};
  s["encoder_rereads"] = st.encoder_rereads;
  s["encoder_glitches_kept"] = st.encoder_glitches_kept;
  s["pinv_damped_cycles"] = st.pinv_damped_cycles;
  s["timing"] = timingJson(in);
  if (in.realtime_run) {
    const RssTracker& rss = in.realtime_run->rss();
    s["memory"] = {{"rss_start_mib", rss.first()},
                   {"rss_after_10s_mib", rss.samples() > 10 ? Json(rss.afterWarmup()) : Json(nullptr)},
                   {"rss_end_mib", rss.last()},
                   {"rss_max_mib", rss.max()},
                   {"samples", rss.samples()}};
  }
  if (in.cfg.telemetry.enabled) {  // docs/telemetry.md
    const UdpTelemetry& t = in.logs.telemetry();
    s["telemetry"] = {{"udp",
                       {{"host", in.cfg.telemetry.host},
                        {"port", in.cfg.telemetry.port},
                        {"rate_hz", in.cfg.telemetry.rate_hz},
                        {"datagrams_sent", t.sent()},
                        {"datagrams_dropped", t.dropped()},
                        {"datagrams_oversized", t.oversized()},
                        {"max_datagram_bytes", t.maxBytes()}}}};
  }
  s["log"] = {{"rows", in.logs.controlRows()},
              {"params_rows", in.logs.paramsRows()},
              {"dropped", in.queue_rows_dropped},
              {"compliance_records_dropped", in.logs.complianceDropped()},
              {"rows_lost_to_write_errors", in.logs.lostRows()},
              {"write_failures", in.output_failures}};
  // How control.csv came below the cycle rate (run.control_log_decimation, ControlDecimator).
  const ControlDecimator& d = in.logs.decimator();
  s["log"]["control_rate_hz"] = in.cfg.run.rate_hz / std::max(1.0, std::round(in.cfg.run.rate_hz / in.cfg.run.control_log_rate_hz));
  s["log"]["control_decimation"] =
      in.cfg.run.control_log_decimation == ControlLogDecimation::kSample ? "sample" : "filtered";
  s["log"]["control_filter"] = d.filtering() ? Json{{"passband_hz", d.passbandHz()},
                                                    {"stopband_hz", d.stopbandHz()},
                                                    {"taps", d.taps()}}
                                             : Json(nullptr);
  return s.dump(2) + "\n";
}

void logRunResult(const RunSummaryInputs& in) {
  const Config& cfg = in.cfg;
  const ModelScores scores = modelScores(in);
  const Vec9& a = in.cycle.controller().aHat();
  spdlog::info("{} after {:.1f} s simulated in {:.2f} s wall; a_hat = [{:.4f} {:.4f} {:.4f} {:.4f} {:.4f} {:.4f} "
               "{:.4f} {:.4f} {:.4f}]",
               in.exit_reason, in.cycle.timeS(), in.wall_s, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]);
  for (int k : cfg.excitation.significant) spdlog::info("a{} error {:+.2f} %", k + 1, scores.a_error_pct[k]);
  spdlog::info("friction error {:.2f} % / {:.2f} % of peak over [{:.3f}, {:.3f}] / [{:.3f}, {:.3f}] rad/s; "
               "outside |dq| < {:.3f} / {:.3f} rad/s (the plant's dry-friction band) {:.2f} % / {:.2f} %",
               scores.friction_error_pct[0], scores.friction_error_pct[1], scores.velocity_lo[0],
               scores.velocity_hi[0], scores.velocity_lo[1], scores.velocity_hi[1], scores.dry_band_rad_s[0],
               scores.dry_band_rad_s[1], scores.friction_outside_dry_band_pct[0],
               scores.friction_outside_dry_band_pct[1]);
  if (in.truth) {
    std::string a_line;
    for (int k : cfg.excitation.significant) {
      a_line += fmt::format(" a{} {:+.2f} %", k + 1, scores.a_controller_units_error_pct[k]);
    }
    spdlog::info("in the controller's units (truth / Km ratio):{}; friction outside |dq| < {:.3f} rad/s "
                 "{:.2f} % / {:.2f} % of peak; hinge B+/B- {:.0f}/{:.0f} % and {:.0f}/{:.0f} % of Coulomb",
                 a_line, scores.stiction_band_rad_s, scores.friction_outside_band_pct[0],
                 scores.friction_outside_band_pct[1], scores.hinge_positive_pct[0], scores.hinge_negative_pct[0],
                 scores.hinge_positive_pct[1], scores.hinge_negative_pct[1]);
  }
  if (scores.validation_samples > 0) {
    spdlog::info("validation: frozen model's torque error {:.2f} % / {:.2f} % of the RMS command, {:.2f} % / {:.2f} % "
                 "both low-passed at {:g} Hz ({} samples)",
                 scores.validation_pct[0], scores.validation_pct[1], scores.validation_lowpass_pct[0],
                 scores.validation_lowpass_pct[1], cfg.estimator.filter.cutoff_hz, scores.validation_samples);
    const ReversalWindowSums* w = scores.reversal_window;
    spdlog::info("validation within ±{:g} s of the nominal's reversals: {:.3f} / {:.3f} N m RMS, {:.2f} % / {:.2f} % "
                 "of the RMS command there ({} / {} reversals)",
                 ReversalWindow::kWindowS, reversalWindowRmsNm(w[0]), reversalWindowRmsNm(w[1]),
                 torqueRmsErrorPct(w[0].error_sq_sum, w[0].command_sq_sum),
                 torqueRmsErrorPct(w[1].error_sq_sum, w[1].command_sq_sum), w[0].reversals, w[1].reversals);
  }
  if (cfg.compliance.enabled) {
    const ComplianceScore c = complianceScore(in);
    std::string pushes;
    for (const PushScore& p : c.pushes) pushes += fmt::format(" {:+.2f} %", p.deflection_error_pct);
    const LimitCycleScore& lc = c.no_push_limit_cycle;
    spdlog::info("compliance: deflection against F/k{}; no-push drift {:.3f} mm over {:.1f} s; limit cycle {} "
                 "(strongest oscillation {:.4f} mm at {:.2f} Hz, threshold {:.3f} mm; peak-to-peak {:.4f} mm)",
                 pushes.empty() ? " -" : pushes, 1e3 * c.no_push_drift_m, c.no_push_window_s,
                 lc.limit_cycle ? "FLAGGED" : "none", 1e3 * lc.dominant_amplitude_m, lc.dominant_frequency_hz,
                 1e3 * lc.threshold_m, 1e3 * lc.peak_to_peak_m);
  }
  if (!cfg.estimator.enabled || in.logs.estimateSamples() == 0) return;
  for (bool shadow : {false, true}) {
    if (shadow && cfg.estimator.shadow == EstimatorKind::kNone) continue;
    const ForceScore s = shadow ? in.logs.shadowScore() : in.logs.mainScore();
    spdlog::info("force estimate ({}, {}): rms [{:.3f} {:.3f} {:.3f}] N, max [{:.2f} {:.2f} {:.2f}] N, "
                 "delay {:.1f} ms, zero-force rms [{:.3f} {:.3f} {:.3f}] N",
                 shadow ? "shadow" : "main", estimatorName(shadow ? cfg.estimator.shadow : cfg.estimator.main),
                 s.rms_n[0], s.rms_n[1], s.rms_n[2], s.max_n[0], s.max_n[1], s.max_n[2], s.delay_ms,
                 s.zero_force_rms_n[0], s.zero_force_rms_n[1], s.zero_force_rms_n[2]);
  }
}

}  // namespace armd
