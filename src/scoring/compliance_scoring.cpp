#include "armd/scoring/compliance_scoring.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <complex>

namespace armd {

namespace {

Vec3 v3(const double* p) { return Vec3(p[0], p[1], p[2]); }

// Mean of f(record) over records with t in [t0, t1].
template <typename F>
Vec3 meanOver(const std::vector<ComplianceRecord>& rs, double t0, double t1, F f, int* count) {
  Vec3 sum = Vec3::Zero();
  *count = 0;
  for (const ComplianceRecord& r : rs) {
    if (r.t_s < t0 || r.t_s > t1) continue;
    sum += f(r);
    ++*count;
  }
  return *count ? Vec3(sum / *count) : Vec3::Zero();
}

// x less its least-squares straight line in t.
std::vector<double> detrended(const std::vector<double>& t, const std::vector<double>& x) {
  const std::size_t n = x.size();
  double st = 0, sx = 0, stt = 0, stx = 0;
  for (std::size_t k = 0; k < n; ++k) {
    st += t[k];
    sx += x[k];
    stt += t[k] * t[k];
    stx += t[k] * x[k];
  }
  const double den = n * stt - st * st;
  const double slope = den > 0.0 ? (n * stx - st * sx) / den : 0.0;
  const double offset = (sx - slope * st) / n;
  std::vector<double> out(n);
  for (std::size_t k = 0; k < n; ++k) out[k] = x[k] - offset - slope * t[k];
  return out;
}

// Amplitude of the least-squares fit c + d t + a cos(w t) + b sin(w t) to x[from, n).
double sineFitAmplitude(const std::vector<double>& t, const std::vector<double>& x, std::size_t from, double f_hz) {
  Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
  Eigen::Vector4d atx = Eigen::Vector4d::Zero();
  const double t0 = t[from];
  for (std::size_t k = from; k < x.size(); ++k) {
    const double tt = t[k] - t0, ph = 2.0 * M_PI * f_hz * tt;
    const Eigen::Vector4d row(1.0, tt, std::cos(ph), std::sin(ph));
    ata += row * row.transpose();
    atx += row * x[k];
  }
  const Eigen::Vector4d c = ata.ldlt().solve(atx);
  return std::hypot(c[2], c[3]);
}

}  // namespace

LimitCycleScore scoreLimitCycle(const std::vector<double>& t, const std::vector<Vec3>& disp, const LimitCycleSettings& s) {
  LimitCycleScore out;
  out.threshold_m = s.threshold_m;
  const std::size_t n = std::min(t.size(), disp.size());
  if (n < 16) return out;
  out.window_s = t[n - 1] - t[0];
  const double dt = out.window_s / (n - 1);
  if (!(dt > 0.0)) return out;
  const std::size_t half = n / 2;
  const std::size_t m = n - half;  // samples in the second half
  const double span = m * dt;
  const double nyquist = 0.5 / dt;
  const double step = 0.5 / span;  // half a DFT bin of the second half
  std::vector<double> tt(t.begin(), t.begin() + n);
  std::vector<double> hann(m);
  double hann_sum = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    hann[k] = 0.5 - 0.5 * std::cos(2.0 * M_PI * k / (m - 1));
    hann_sum += hann[k];
  }
  double best_amp = -1.0;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> x(n);
    for (std::size_t k = 0; k < n; ++k) x[k] = disp[k][axis];
    const std::vector<double> y = detrended(tt, x);
    const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
    out.peak_to_peak_m = std::max(out.peak_to_peak_m, *hi - *lo);
    // Strongest line of the second half (itself detrended) on a half-bin grid.
    const std::vector<double> t2(tt.begin() + half, tt.end());
    const std::vector<double> y2 = detrended(t2, std::vector<double>(y.begin() + half, y.end()));
    double peak_f = 0.0, peak = -1.0;
    for (double f = s.min_frequency_hz; f < nyquist; f += step) {
      const std::complex<double> rot = std::polar(1.0, -2.0 * M_PI * f * dt);
      std::complex<double> phasor(1.0, 0.0), sum(0.0, 0.0);
      for (std::size_t k = 0; k < m; ++k) {
        sum += hann[k] * y2[k] * phasor;
        phasor *= rot;
      }
      const double a = 2.0 * std::abs(sum) / hann_sum;
      if (a > peak) {
        peak = a;
        peak_f = f;
      }
    }
    if (peak < 0.0) continue;
    // Refine within +-1 grid step by the exact sine fit.
    double f_best = peak_f, a_best = -1.0;
    for (int i = -10; i <= 10; ++i) {
      const double f = peak_f + 0.1 * i * step;
      if (f < s.min_frequency_hz || f >= nyquist) continue;
      const double a = sineFitAmplitude(tt, y, half, f);
      if (a > a_best) {
        a_best = a;
        f_best = f;
      }
    }
    if (a_best > best_amp) {
      best_amp = a_best;
      out.dominant_amplitude_m = a_best;
      out.dominant_frequency_hz = f_best;
      out.dominant_axis = axis;
    }
  }
  out.limit_cycle = out.dominant_amplitude_m >= s.threshold_m;
  return out;
}

ComplianceScore scoreCompliance(const std::vector<ComplianceRecord>& records, const std::vector<PushWindow>& pushes,
                                const AdmittanceSettings& a, const WallContactSettings& wall,
                                const LimitCycleSettings& limit_cycle) {
  ComplianceScore score;
  if (records.empty()) return score;
  const double t_end = records.back().t_s;
  std::vector<PushWindow> sorted = pushes;
  std::sort(sorted.begin(), sorted.end(), [](const PushWindow& l, const PushWindow& r) { return l.start_s < r.start_s; });

  for (std::size_t p = 0; p < sorted.size(); ++p) {
    const PushWindow& w = sorted[p];
    const double hold_start = w.start_s + w.rise_s, hold_end = hold_start + w.hold_s;
    if (hold_end > t_end) continue;  // not covered by the compliance phases
    PushScore s;
    s.start_s = w.start_s;
    const double steady_from = hold_end - std::min(2.0, 0.1 * w.hold_s);
    int n = 0;
    const Vec3 f = meanOver(records, steady_from, hold_end, [](const ComplianceRecord& r) { return v3(r.f_reference_n); }, &n);
    const Vec3 disp = meanOver(records, steady_from, hold_end, [](const ComplianceRecord& r) { return v3(r.displacement_m); }, &n);
    if (n == 0 || f.norm() < 1e-9) continue;
    const Vec3 u = f.normalized();
    s.force_n = f.norm();
    s.steady_deflection_m = disp.dot(u);
    s.expected_deflection_m = f.cwiseQuotient(a.stiffness_n_m).dot(u);
    s.deflection_error_pct = 100.0 * (s.steady_deflection_m - s.expected_deflection_m) / s.expected_deflection_m;
    // Slow time constant: ln(1 - y/y_ss) is linear in t with slope -1/tau once the fast
    // pole has died; fit it where 0.1 < y/y_ss < 0.9, time from the middle of the rise.
    const double t0 = w.start_s + 0.5 * w.rise_s;
    double st = 0, sy = 0, stt = 0, sty = 0;
    int m = 0;
    for (const ComplianceRecord& r : records) {
      if (r.t_s < hold_start || r.t_s > hold_end) continue;
      const double ratio = v3(r.displacement_m).dot(u) / s.steady_deflection_m;
      if (ratio <= 0.1 || ratio >= 0.9) continue;
      const double t = r.t_s - t0, y = std::log(1.0 - ratio);
      st += t;
      sy += y;
      stt += t * t;
      sty += t * y;
      ++m;
    }
    if (m > 10) {
      const double slope = (m * sty - st * sy) / (m * stt - st * st);
      s.fitted_time_constant_s = -1.0 / slope;
    }
    const Vec3 uu = u.cwiseProduct(u);
    double slow = 0.0, fast = 0.0;
    admittanceTimeConstants(a.mass_kg.dot(uu), a.damping_ns_m.dot(uu), a.stiffness_n_m.dot(uu), &slow, &fast);
    s.model_time_constant_s = slow;
    s.time_constant_error_pct = 100.0 * (s.fitted_time_constant_s - slow) / slow;
    // Return: the quiet time after release, up to the next push or the end.
    const double release_end = hold_end + w.rise_s;
    const double quiet_end = p + 1 < sorted.size() ? std::min(sorted[p + 1].start_s, t_end) : t_end;
    s.release_window_s = quiet_end - release_end;
    for (const ComplianceRecord& r : records) {
      if (r.t_s >= release_end && r.t_s <= quiet_end) s.residual_after_release_m = v3(r.displacement_m).norm();
    }
    score.pushes.push_back(s);
  }

  // Drift while active and unpushed: the last 60 s before the first push (or the end),
  // after the enabling ramp.
  double first_active = -1.0;
  for (const ComplianceRecord& r : records) {
    if (r.active) {
      first_active = r.t_s;
      break;
    }
  }
  if (first_active >= 0.0) {
    const double until = sorted.empty() ? t_end : std::min(sorted.front().start_s, t_end);
    const double from = std::max(first_active + a.ramp_s, until - 60.0);
    std::vector<double> t;
    std::vector<Vec3> disp;
    for (const ComplianceRecord& r : records) {
      if (!r.active || r.t_s < from || r.t_s >= until) continue;
      score.no_push_drift_m = std::max(score.no_push_drift_m, v3(r.displacement_m).norm());
      t.push_back(r.t_s);
      disp.push_back(v3(r.displacement_m));
    }
    score.no_push_window_s = std::max(0.0, until - from);
    score.no_push_limit_cycle = scoreLimitCycle(t, disp, limit_cycle);
  }

  if (wall.enabled) {
    WallScore& ws = score.wall;
    bool in_contact = false;
    for (const ComplianceRecord& r : records) {
      const bool contact = v3(r.f_true_n).dot(wall.normal) > 1e-9;
      if (contact && !ws.contact) {
        ws.contact = true;
        ws.first_contact_s = r.t_s;
      }
      if (ws.contact && in_contact && !contact) ++ws.contact_losses;
      in_contact = contact;
    }
    int n = 0;
    ws.settled_force_n = meanOver(records, t_end - 2.0, t_end, [](const ComplianceRecord& r) { return v3(r.f_true_n); }, &n)
                             .dot(wall.normal);
    const ComplianceRecord& last = records.back();
    ws.nominal_penetration_m = -wall.normal.dot(v3(last.x_nominal_m) - wall.point_m);
    ws.expected_force_n = a.stiffness_n_m.dot(wall.normal.cwiseProduct(wall.normal)) * ws.nominal_penetration_m;
  }
  return score;
}

}  // namespace armd
