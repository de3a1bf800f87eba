// The estimate's torque scale, calibrated against the JR3 (issue 28 item 6, docs/friction.md).
//
// The model is learned in the controller's units (its data-sheet torque constant Km_c), so
// with true motors Km the estimators' residual (model - measured torque) is the external
// joint torque divided by the ratio k_j = Km_j / Km_c,j:
//   r_j = (J^T f)_j / k_j + e_j                        e_j: the model's own error
// During hand pushes, with f measured by the JR3, each joint's 1 / k_j is the slope of r_j on
// (J^T f_JR3)_j through the origin. The model error e_j is taken out by a baseline: the
// free-motion residual at the same point of a periodic motion one period earlier (or
// later), where the JR3 reads no force; so each pushed sample i pairs with a free sample
// i -+ period and the regression is of the differences:
//   y = r(i) - r(i -+ P),  x = (J^T f)(i) - (J^T f)(i -+ P)
//   s_j = sum x y / sum x^2,  k_j = 1 / s_j
//   se(s_j) = sqrt(sum (y - s_j x)^2 / (n - 1) / sum x^2),  se(k_j) = se(s_j) / s_j^2
//   R^2 = 1 - sum (y - s_j x)^2 / sum y^2  (uncentred: the line goes through the origin)
// A pushed sample of joint j: |(J^T f)_j| >= min_push_nm and |dq_j| >= min_speed_rad_s (the
// joint slides: a stuck joint's friction takes up part of the push, the model cannot say
// how much). A free sample: |f_JR3| < max_free_n. The scale applied to the estimators'
// torque is k_j (ControlCycle::estimateForce): k_j r_j = (J^T f)_j.
//
// Symbols: r, J^T f [N m] (controller units), f [N], dq [rad/s], k, s [1].
// Pure and allocation-free; the caller gives the series (NaN where a sample is not usable).
#pragma once

#include <Eigen/Core>

#include "armd/core/types.hpp"

namespace armd {

struct TorqueScaleSettings {
  double min_push_nm = 1.0;       // |(J^T f_JR3)_j| of a pushed sample of joint j [N m]
  double max_free_n = 1.0;        // |f_JR3| of a free (baseline) sample [N]
  double min_speed_rad_s = 0.05;  // |dq_j| of a pushed sample: sliding, above the Stribeck region
  int min_samples = 20;           // pairs per joint, at least
  double max_rel_std_error = 0.05;  // se(k) / k above this: the pushes do not determine k
};

enum class TorqueScaleStatus {
  kOk,
  kNoPushes,        // no pushed sample with a free partner one period away
  kTooFewSamples,   // fewer than min_samples pairs
  kNotPositive,     // the slope is not positive: the residual does not follow the JR3 (sign, wiring)
  kUncertain,       // se(k) / k above max_rel_std_error
};

// A sentence for a status (what the data lacked), without file names.
const char* torqueScaleProblem(TorqueScaleStatus status) noexcept;

struct JointTorqueScale {
  TorqueScaleStatus status = TorqueScaleStatus::kNoPushes;
  double ratio = 1.0;            // k_j; 1 unless status is kOk
  double ratio_std_error = 0.0;  // se(k_j)
  double slope = 0.0;            // s_j = 1 / k_j
  double slope_std_error = 0.0;
  double r_squared = 0.0;        // uncentred
  int samples = 0;               // pairs
  double push_rms_nm = 0.0;      // RMS of x over the pairs
};

// One joint. `residual_nm`, `external_nm` (J^T f_JR3, this joint's row), `force_n` (|f_JR3|)
// and `speed_rad_s` (|dq_j|) are the same samples at a uniform rate, NaN where a sample is
// not usable; `period` is the motion's period in samples (> 0); only every `stride`-th
// sample (index % stride == 0) is a candidate, so that the pairs are nearly independent
// (the caller's decimation; period a multiple of it).
JointTorqueScale fitJointTorqueScale(const Eigen::Ref<const Eigen::VectorXd>& residual_nm,
                                     const Eigen::Ref<const Eigen::VectorXd>& external_nm,
                                     const Eigen::Ref<const Eigen::VectorXd>& force_n,
                                     const Eigen::Ref<const Eigen::VectorXd>& speed_rad_s, Eigen::Index period,
                                     Eigen::Index stride, const TorqueScaleSettings& settings) noexcept;

}  // namespace armd
