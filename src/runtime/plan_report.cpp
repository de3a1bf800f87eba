#include "armd/runtime/plan_report.hpp"

#include <cmath>
#include <cstdio>

namespace armd {

namespace {
std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[400];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}
}  // namespace

PlanReport analyzePlan(const Config& config) {
  PlanReport report;
  Vec2 position = config.arm.home_position_rad;
  double t = 0.0;
  for (int i = 0; i < config.plan.count; ++i) {
    const PhaseSpec& p = config.plan.phases[i];
    double duration = p.duration_s;
    std::string what;
    Vec2 end = position;
    if (p.type == PhaseType::kMoveTo) {
      duration = moveToDuration(p, position);
      end = p.target_rad;
      const double peak = std::sqrt(p.accel_rad_s2 * (p.target_rad - position).cwiseAbs().maxCoeff());
      if (peak > config.safety.max_speed_rad_s || p.accel_rad_s2 > config.safety.max_accel_rad_s2) {
        report.errors.push_back("phase " + std::to_string(i) + " (" + config.phase_names[i] +
                                fmt("): the move needs %.3g rad/s and %.3g rad/s^2,", peak, p.accel_rad_s2) +
                                fmt(" beyond safety.max_speed_rad_s %.3g or max_accel_rad_s2 %.3g",
                                    config.safety.max_speed_rad_s, config.safety.max_accel_rad_s2));
      }
      what = fmt("move_to [%.4f, %.4f] rad", p.target_rad[0], p.target_rad[1]) +
             fmt(" at %.3g rad/s^2, settle %.3g s", p.accel_rad_s2, p.settle_s);
    } else if (p.type == PhaseType::kSinusoids) {
      PhaseSpec q = p;
      if (!q.has_origin) q.origin_rad = position;
      const DesiredState start = sampleSinusoids(q, 0.0);
      const DesiredState stop = sampleSinusoids(q, p.duration_s);
      end = stop.q;
      what = fmt("sinusoids about [%.4f, %.4f] rad", q.origin_rad[0], q.origin_rad[1]);
      for (int j = 0; j < kJoints; ++j) {
        what += fmt("; joint %.0f:", j + 1.0);
        for (int k = 0; k < p.term_count[j]; ++k) {
          what += fmt(" %.3g rad @ %.3g Hz", p.terms[j][k].amplitude_rad, p.terms[j][k].frequency_hz);
        }
      }
      if ((start.q - position).norm() > 1e-6) {
        report.errors.push_back("phase " + std::to_string(i) + " (" + config.phase_names[i] +
                                "): starts away from where the previous phase ends; add a move_to");
      }
      if (stop.dq.norm() > 1e-6) {
        report.errors.push_back("phase " + std::to_string(i) + " (" + config.phase_names[i] +
                                  fmt("): ends with desired velocity [%.3g, %.3g] rad/s; the next phase "
                                      "starts from rest, so the reference jumps",
                                      stop.dq[0], stop.dq[1]));
      }
      for (int j = 0; j < kJoints; ++j) {
        double lo = q.origin_rad[j], hi = q.origin_rad[j], speed = 0.0, accel = 0.0;
        for (double s = 0.0; s <= std::min(p.duration_s, 1200.0); s += 0.005) {
          const DesiredState d = sampleSinusoids(q, s);
          lo = std::min(lo, d.q[j]);
          hi = std::max(hi, d.q[j]);
          speed = std::max(speed, std::abs(d.dq[j]));
          accel = std::max(accel, std::abs(d.ddq[j]));
        }
        const std::string where = "phase " + std::to_string(i) + " (" + config.phase_names[i] + "): ";
        if (std::max(std::abs(lo), std::abs(hi)) > config.arm.soft_limit_rad[j] - kSoftLimitMarginRad) {
          report.errors.push_back(where + fmt("joint %.0f reaches %.3f rad, within 0.01 rad of (or beyond) its soft "
                                              "limit %.3f rad", j + 1.0,
                                              std::abs(lo) > std::abs(hi) ? lo : hi, config.arm.soft_limit_rad[j]));
        }
        if (speed > config.safety.max_speed_rad_s || accel > config.safety.max_accel_rad_s2) {
          report.errors.push_back(where + fmt("joint %.0f needs %.3g rad/s and %.3g rad/s^2,", j + 1.0, speed, accel) +
                                  fmt(" beyond safety.max_speed_rad_s %.3g or max_accel_rad_s2 %.3g",
                                      config.safety.max_speed_rad_s, config.safety.max_accel_rad_s2));
        }
      }
      if (p.adapts()) {
        PhaseExcitation pe;
        pe.phase = i;
        pe.name = config.phase_names[i];
        PhaseSpec analysed = q;  // an average over a long horizon; beyond it adds nothing new
        analysed.duration_s = std::min(q.duration_s, config.excitation.horizon_s);
        pe.report = excitationOfPhase(analysed, q.origin_rad, config.excitation.significant.data(),
                                      static_cast<int>(config.excitation.significant.size()),
                                      config.controller.rbf, config.run.dof, config.excitation.step_s);
        pe.poorly_exciting = pe.report.min_eigenvalue < config.excitation.min_eigenvalue ||
                             pe.report.condition_number > config.excitation.max_condition;
        report.excitation.push_back(pe);
      }
    } else {
      if (p.has_target && (p.target_rad - position).norm() > 1e-6) {
        report.errors.push_back("phase " + std::to_string(i) + " (" + config.phase_names[i] +
                                "): holds a target away from where the previous phase ends; add a move_to");
      }
      if (p.has_target) end = p.target_rad;
      what = fmt("hold at [%.4f, %.4f] rad", end[0], end[1]);
    }
    const std::string until = duration >= kUntilStopped ? fmt(": t = %.3f s .. until stopped, ", t)
                                                        : fmt(": t = %.3f .. %.3f s, ", t, t + duration);
    report.lines.push_back(fmt("phase %.0f ", i) + config.phase_names[i] + until +
                           (p.mode == ControlMode::kTrain ? "train gains" : "test gains") +
                           (p.adapts() ? ", adapting, " : ", frozen, ") + what);
    t += duration;
    position = end;
  }
  report.planned_duration_s = plannedDuration(config.plan, config.arm.home_position_rad);
  std::string sig;
  for (int k : config.excitation.significant) sig += (sig.empty() ? "a" : ", a") + std::to_string(k + 1);
  for (const PhaseExcitation& pe : report.excitation) {
    report.lines.push_back("excitation of phase " + std::to_string(pe.phase) + " (" + pe.name + ") over " + sig +
                           fmt(" given the other adapted terms: min eigenvalue %.4g, condition number %.4g",
                               pe.report.min_eigenvalue, pe.report.condition_number) +
                           fmt(" (alone: %.4g, %.4g;", pe.report.plain_min_eigenvalue,
                               pe.report.plain_condition_number) +
                           fmt(" %.0f RBF nodes visited)", pe.report.visited_nodes));
    if (pe.poorly_exciting) {
      report.warnings.push_back(
          "phase " + std::to_string(pe.phase) + " (" + pe.name + ") is poorly exciting" +
          fmt(" (min eigenvalue %.4g < %.4g or condition number %.4g", pe.report.min_eigenvalue,
              config.excitation.min_eigenvalue, pe.report.condition_number) +
          fmt(" > %.4g): some of the significant parameters will converge slowly or to wrong values; "
              "use different frequencies per joint and a second harmonic on joint 1",
              config.excitation.max_condition));
    }
  }
  if (report.excitation.empty()) report.lines.push_back("no training phase: parameters stay as loaded");
  if (config.estimator.enabled) {
    const EllipticSpec& f = config.estimator.filter;
    SosCoefficients c;
    designEllipticLowpass(f, config.run.rate_hz, &c);
    report.lines.push_back(fmt("force filter: elliptic order %.0f, %.4g dB ripple,", f.order, f.passband_ripple_db) +
                           fmt(" %.4g dB stopband, %.4g Hz cut-off", f.stopband_attenuation_db, f.cutoff_hz) +
                           fmt(" at %.6g Hz: %.0f sections (b0 b1 b2 a0 a1 a2), group delay at DC %.3f ms",
                               config.run.rate_hz, c.count, 1e3 * c.groupDelayS(0.0, config.run.rate_hz)));
    for (int s = 0; s < c.count; ++s) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "  section %d: %.15g %.15g %.15g %.15g %.15g %.15g", s + 1, c.sections[s][0],
                    c.sections[s][1], c.sections[s][2], c.sections[s][3], c.sections[s][4], c.sections[s][5]);
      report.lines.push_back(buf);
    }
    report.lines.push_back("force estimator: main " + estimatorName(config.estimator.main) + ", shadow " +
                           estimatorName(config.estimator.shadow) + ", scored against " +
                           referenceName(config.estimator.reference));
  }
  return report;
}

}  // namespace armd
