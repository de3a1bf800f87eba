#include "armd/core/hinge_friction.hpp"

#include <limits>

namespace armd {

void HingeFriction::configure(const HingeSettings& settings) {
  settings_ = settings;
  b_positive_ = 0.0;
  b_negative_ = 0.0;
  resetIntegrator();
}

int HingeFriction::activeTerm(double v) const noexcept {
  if (!settings_.enabled) return -1;
  const double high = settings_.coulomb_step ? std::numeric_limits<double>::infinity() : settings_.band_high_rad_s;
  if (v >= settings_.band_low_rad_s && v <= high) return 0;
  if (v <= -settings_.band_low_rad_s && v >= -high) return 1;
  return -1;
}

double HingeFriction::evaluate(double v) const noexcept {
  switch (activeTerm(v)) {
    case 0: return b_positive_;
    case 1: return b_negative_;
    default: return 0.0;
  }
}

void HingeFriction::adapt(double v, double s_delta, double dt_s) noexcept {
  const int term = activeTerm(v);
  const double rate = term < 0 ? 0.0 : -settings_.gamma * s_delta;
  // Trapezoidal rule, each half applied to the term that was active at its sample.
  if (previous_term_ == 0) b_positive_ += 0.5 * dt_s * previous_rate_;
  if (previous_term_ == 1) b_negative_ += 0.5 * dt_s * previous_rate_;
  if (term == 0) b_positive_ += 0.5 * dt_s * rate;
  if (term == 1) b_negative_ += 0.5 * dt_s * rate;
  previous_term_ = term;
  previous_rate_ = rate;
}

}  // namespace armd
