// Scores of a training on a plant whose truth is known (simulation), in the controller's
// units. A torque-constant error rescales everything the controller can learn: with
// km_ratio_i = true Km_i / the controller's Km_i, joint i's true torque is km_ratio_i times
// the torque the controller believes it commands, so the best it can learn is the truth
// divided by km_ratio_i. Non-real-time (the summary).
#pragma once

#include <cstdint>
#include <functional>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/types.hpp"

namespace armd {

// a_true in the controller's units: a parameter of joint 1's row of only (a1, a2,
// a5, a6, a8) divided by km_ratio_1, of joint 2's only (a3, a7) by km_ratio_2, of both
// rows (a4, a9) by their mean.
Vec9 parametersInControllerUnits(const Vec9& a_true, const Vec2& km_ratio);

struct FrictionBandScore {
  double error_pct_of_peak = 0.0;  // max |learned - truth| over the range outside the band, % of max |truth| there
  double peak_nm = 0.0;            // max |truth| there [N m, controller units]
  int samples = 0;                 // velocities that lay outside the band
};

// Friction of one joint over the visited velocity range [lo, hi] with |v| >= band_rad_s
// (the stiction band the hinge terms cover); truth_nm(v) already in controller units.
// NaN error if no velocity lies outside the band or the truth is zero there.
FrictionBandScore frictionErrorOutsideBand(const AdaptiveController& c, int joint,
                                           const std::function<double(double)>& truth_nm, double lo_rad_s,
                                           double hi_rad_s, double band_rad_s);

// 100 sqrt(sum err^2 / sum command^2): the RMS prediction error as % of the RMS command.
// NaN without samples or with a zero command.
double torqueRmsErrorPct(double error_sq_sum, double command_sq_sum);
// sqrt(sum err^2 / samples) [N m]; NaN without samples (null in summary.json, never 0).
double torqueRmsErrorNm(double error_sq_sum, std::uint64_t samples);

}  // namespace armd
