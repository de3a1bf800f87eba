// Low-velocity "hinge" friction terms of the old rig (SPEC 4): per joint, a coefficient
// B+ active for dq in [band_low, band_high] and B- for dq in [-band_high, -band_low]
// (with coulomb_step, for dq >= band_low and dq <= -band_low).
//
// Symbols: B [N m], gamma_B learning gain, band [rad/s].
#pragma once

namespace armd {

struct HingeSettings {
  bool enabled = false;
  double gamma = 2000.0;
  double band_low_rad_s = 0.002;
  double band_high_rad_s = 0.02;
  // A learned Coulomb step: B+ / B- act for every |dq| >= band_low, not only inside the band,
  // so the RBF network is left with the continuous rest of the friction.
  bool coulomb_step = false;
};

class HingeFriction {
 public:
  void configure(const HingeSettings& settings);

  // Output torque [N m]: B+ or B- if dq is in its band, else 0.
  double evaluate(double velocity_rad_s) const noexcept;

  // One trapezoidal step of dB/dt = -gamma_B g s_delta for the active term (g = 1 in band).
  void adapt(double velocity_rad_s, double s_delta, double dt_s) noexcept;
  void resetIntegrator() noexcept { previous_rate_ = 0.0; previous_term_ = -1; }

  double positive() const { return b_positive_; }
  double negative() const { return b_negative_; }
  void set(double b_positive, double b_negative) {
    b_positive_ = b_positive;
    b_negative_ = b_negative;
  }

 private:
  // 0 = B+, 1 = B-, -1 = none.
  int activeTerm(double velocity_rad_s) const noexcept;

  HingeSettings settings_;
  double b_positive_ = 0.0;
  double b_negative_ = 0.0;
  double previous_rate_ = 0.0;
  int previous_term_ = -1;
};

}  // namespace armd
