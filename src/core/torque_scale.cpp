#include "armd/core/torque_scale.hpp"

#include <cmath>

namespace armd {

const char* torqueScaleProblem(TorqueScaleStatus status) noexcept {
  switch (status) {
    case TorqueScaleStatus::kOk:
      return "calibrated";
    case TorqueScaleStatus::kNoPushes:
      return "no pushed sample (JR3 torque above the minimum while the joint slides) with a free sample one period "
             "away: no pushes to fit";
    case TorqueScaleStatus::kTooFewSamples:
      return "too few pushed samples with a free sample one period away";
    case TorqueScaleStatus::kNotPositive:
      return "the residual does not rise with the JR3's torque (slope not positive: a sign or wiring error)";
    case TorqueScaleStatus::kUncertain:
      return "the pushes do not determine the ratio (its standard error is above the limit)";
  }
  return "unknown";
}

JointTorqueScale fitJointTorqueScale(const Eigen::Ref<const Eigen::VectorXd>& residual_nm,
                                     const Eigen::Ref<const Eigen::VectorXd>& external_nm,
                                     const Eigen::Ref<const Eigen::VectorXd>& force_n,
                                     const Eigen::Ref<const Eigen::VectorXd>& speed_rad_s, Eigen::Index period,
                                     Eigen::Index stride, const TorqueScaleSettings& settings) noexcept {
  JointTorqueScale out;
  const Eigen::Index n = residual_nm.size();
  if (period <= 0 || stride <= 0 || external_nm.size() != n || force_n.size() != n || speed_rad_s.size() != n) {
    return out;  // kNoPushes: nothing could be paired
  }
  const auto usable = [&](Eigen::Index k) {
    return k >= 0 && k < n && std::isfinite(residual_nm[k]) && std::isfinite(external_nm[k]) &&
           std::isfinite(force_n[k]);
  };
  const auto free = [&](Eigen::Index k) { return usable(k) && force_n[k] < settings.max_free_n; };
  // Two passes over the pairs: the sums, then the residual of the line.
  const auto partner = [&](Eigen::Index i) -> Eigen::Index {
    if (!usable(i) || !std::isfinite(speed_rad_s[i])) return -1;
    if (std::abs(external_nm[i]) < settings.min_push_nm || speed_rad_s[i] < settings.min_speed_rad_s) return -1;
    if (free(i - period)) return i - period;
    if (free(i + period)) return i + period;
    return -1;
  };
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < n; i += stride) {
    const Eigen::Index k = partner(i);
    if (k < 0) continue;
    const double x = external_nm[i] - external_nm[k], y = residual_nm[i] - residual_nm[k];
    sxx += x * x;
    sxy += x * y;
    syy += y * y;
    ++count;
  }
  out.samples = count;
  if (count == 0 || !(sxx > 0.0)) {
    out.status = TorqueScaleStatus::kNoPushes;
    return out;
  }
  out.push_rms_nm = std::sqrt(sxx / count);
  if (count < settings.min_samples || count < 2) {
    out.status = TorqueScaleStatus::kTooFewSamples;
    return out;
  }
  const double s = sxy / sxx;
  double sse = 0.0;
  for (Eigen::Index i = 0; i < n; i += stride) {
    const Eigen::Index k = partner(i);
    if (k < 0) continue;
    const double e = (residual_nm[i] - residual_nm[k]) - s * (external_nm[i] - external_nm[k]);
    sse += e * e;
  }
  out.slope = s;
  out.slope_std_error = std::sqrt(sse / (count - 1) / sxx);
  out.r_squared = syy > 0.0 ? 1.0 - sse / syy : 0.0;
  if (!(s > 0.0)) {
    out.status = TorqueScaleStatus::kNotPositive;
    return out;
  }
  const double ratio = 1.0 / s, se = out.slope_std_error / (s * s);
  if (!(se <= settings.max_rel_std_error * ratio)) {
    out.status = TorqueScaleStatus::kUncertain;
    out.ratio_std_error = se;
    return out;
  }
  out.status = TorqueScaleStatus::kOk;
  out.ratio = ratio;
  out.ratio_std_error = se;
  return out;
}

}  // namespace armd
