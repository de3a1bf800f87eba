// Scores the compliance loop (issue 4): per push, the steady deflection against F/k, the
// fitted slow time constant against the m-c-k model's, and the return to nominal after
// release; without pushes, the drift and whether the arm sits in a limit cycle; against a
// wall, the contact losses and the settled force against k x the nominal's penetration.
// Non-real-time.
#pragma once

#include <vector>

#include "armd/core/admittance.hpp"
#include "armd/runtime/records.hpp"

namespace armd {

struct PushWindow {
  double start_s = 0.0;
  double rise_s = 0.0;
  double hold_s = 0.0;
};

struct PushScore {
  double start_s = 0.0;
  double force_n = 0.0;                // |mean reference force| over the steady window
  double steady_deflection_m = 0.0;    // measured, along the force
  double expected_deflection_m = 0.0;  // F/k along the force
  double deflection_error_pct = 0.0;
  double fitted_time_constant_s = 0.0;
  double model_time_constant_s = 0.0;
  double time_constant_error_pct = 0.0;
  double residual_after_release_m = 0.0;  // |p(q) - p(q_n)| at the end of the quiet time after release
  double release_window_s = 0.0;
};

struct WallContactSettings {
  bool enabled = false;
  Vec3 point_m = Vec3::Zero();
  Vec3 normal = Vec3(0.0, -1.0, 0.0);
};

struct WallScore {
  bool contact = false;
  double first_contact_s = 0.0;
  int contact_losses = 0;                // contact -> no contact after the first contact
  double settled_force_n = 0.0;          // mean normal force over the last 2 s
  double expected_force_n = 0.0;         // k along the normal x nominal penetration
  double nominal_penetration_m = 0.0;
};

// A limit cycle in a hold: a sustained oscillation of the tool point. Each axis of the
// displacement, less its straight-line fit (the drift is scored apart), is searched for
// its strongest sinusoid between min_frequency_hz and the records' Nyquist rate (a Hann-
// windowed DFT, then refined by a least-squares sine fit); the amplitude is that fit's over
// the second half of the window only, so an oscillation that decays (the response to the
// enabling ramp) is not counted, while one that persists is. Flagged when that amplitude
// reaches threshold_m. Assumes evenly spaced samples (the compliance records are).
struct LimitCycleSettings {
  double min_frequency_hz = 0.5;  // slower motion is drift or the admittance's own (tau ~ 10 s)
  // 0.1 mm: 20 x below the 2 mm drift bound, ~300 x above the tool-point resolution of the
  // rig's encoders (0.26 m x 1.08e-6 rad per count = 0.3 um).
  double threshold_m = 1e-4;
};

struct LimitCycleScore {
  double window_s = 0.0;
  double peak_to_peak_m = 0.0;         // largest max - min of a detrended axis, whole window
  double dominant_frequency_hz = 0.0;  // of the strongest sinusoid in the second half
  double dominant_amplitude_m = 0.0;   // its amplitude (half its peak-to-peak)
  int dominant_axis = -1;              // 0 = x, 1 = y, 2 = z
  double threshold_m = 0.0;
  bool limit_cycle = false;            // dominant_amplitude_m >= threshold_m
};

// Pure: t_s and displacement_m of equal length, t_s increasing, evenly spaced.
LimitCycleScore scoreLimitCycle(const std::vector<double>& t_s, const std::vector<Vec3>& displacement_m,
                                const LimitCycleSettings& settings);

struct ComplianceScore {
  std::vector<PushScore> pushes;
  double no_push_drift_m = 0.0;   // max |p(q) - p(q_n)| while active before the first push
  double no_push_window_s = 0.0;
  LimitCycleScore no_push_limit_cycle;  // over the same window as the drift
  WallScore wall;
};

ComplianceScore scoreCompliance(const std::vector<ComplianceRecord>& records, const std::vector<PushWindow>& pushes,
                                const AdmittanceSettings& admittance, const WallContactSettings& wall,
                                const LimitCycleSettings& limit_cycle = LimitCycleSettings{});

}  // namespace armd
