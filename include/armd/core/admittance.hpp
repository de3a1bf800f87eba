// Position-based impedance (admittance) control, the outer loop of the thesis's Chapter 5.
// The inner adaptive controller only ever sees a modified desired trajectory (Figure 5.1).
//
// Symbols (world frame, SI):
//   q_n, dq_n, ddq_n       nominal joint trajectory [rad, rad/s, rad/s^2]
//   x_n = p(q_n), dx_n = J dq_n, ddx_n = J ddq_n + dJ dq_n            (5-6)-(5-8)
//   x~ = x_d - x_n         Cartesian deflection [m]
//   M x~'' + C x~' + K x~ = F                                         (5-1)
//   x~'' = M^-1 (F - C x~' - K x~)   integrated each cycle (trapezoidal, A-2)   (5-2)
//   x_d = x_n + x~, dx_d = dx_n + x~'
//   dq_d = J^+(q_d) dx_d                                              (5-3)
//   q_d  = q_d,prev + J^+(q_d,prev) (x_d - p(q_d,prev))               (5-4)
//   ddq_d = d(dq_d)/dt by differencing                                (5-5)
// (5-4) is taken as one Gauss-Newton step per cycle onto the position target rather than
// an integral of (5-3): the same map, but q_d cannot drift or lag from p^-1(x_d) through
// integration error (with no force it stays on the nominal to rounding).
//
// Safety: |x~| <= max_deflection_m and |x~'| <= max_speed_m_s; q_d kept inside the joint
// soft limits minus a margin, with the admittance state recomputed from the clamped q_d so
// that nothing winds up; the force enters through a gain ramped over ramp_s when the loop
// becomes active, and the deflection decays through the same dynamics when it stops, so
// switching never makes q_d jump. Near cos q2 = 0 the pseudo-inverse is damped.
#pragma once

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/kinematics.hpp"
#include "armd/core/types.hpp"

namespace armd {

struct AdmittanceSettings {
  Vec3 mass_kg = Vec3::Constant(100.0);
  Vec3 damping_ns_m = Vec3::Constant(2000.0);
  Vec3 stiffness_n_m = Vec3::Constant(200.0);
  double max_deflection_m = 0.2;
  double max_speed_m_s = 0.1;
  double force_deadband_n = 0.0;      // |F_i| below -> 0 (Figure 5.8); 0 = off
  double ramp_s = 0.5;                // force gain 0 -> 1 when activated
  double max_joint_speed_rad_s = 0.5; // |dq_d - dq_n| limit of the modification (no sudden motion)
  double max_joint_accel_rad_s2 = 2.0; // |ddq_d - ddq_n| limit, and the braking before a soft limit
  Vec2 soft_limit_rad = Vec2(1.3089969389957472, 15.707963267948966);
  double soft_limit_margin_rad = 0.05;
  double pinv_min_singular_m = 0.02;  // damping starts below this smallest singular value of J [m]
  double pinv_damping_m = 0.02;       // its full value at the singularity [m]
  LinkLengths links;
};

struct AdmittanceOutput {
  DesiredState desired;            // what the inner controller tracks
  Vec3 deflection_m = Vec3::Zero();
  Vec3 deflection_rate_m_s = Vec3::Zero();
  Vec3 force_used_n = Vec3::Zero();
  bool clamped = false;            // a deflection, speed or joint limit acted this cycle
};

// Analytic slow and fast time constants of one axis's m-c-k system [s] (overdamped), or the
// envelope time constant 2m/c when underdamped (then slow = fast).
void admittanceTimeConstants(double m, double c, double k, double* slow_s, double* fast_s);

// The trapezoidal rule maps a mode s of an m-c-k axis to z = (1 + s h/2) / (1 - s h/2): it
// is stable for every step h, but a real mode with h |s| >= 2 lands at z <= 0 and alternates
// sign at the control rate instead of decaying. Returns h |s| of the fastest mode (dt c / m
// when k = 0); the configuration refuses 1 or more (z <= 1/3), see docs/config.md.
double admittanceStepNumber(double m, double c, double k, double dt_s);

class Admittance {
 public:
  bool configure(const AdmittanceSettings& settings);

  // Starts with no deflection at the nominal state.
  void reset(const DesiredState& nominal) noexcept;

  // One cycle. While `active`, F drives the deflection; while not, F = 0 and the deflection
  // relaxes back through the same dynamics (bumpless both ways).
  AdmittanceOutput update(const DesiredState& nominal, const Vec3& force_n, bool active, double dt_s) noexcept;

  // Changes M, C, K on the fly; the state (deflection, rate, q_d) is kept, so q_d is continuous.
  void setParameters(const Vec3& mass_kg, const Vec3& damping_ns_m, const Vec3& stiffness_n_m) noexcept;

  const AdmittanceSettings& settings() const { return settings_; }
  bool engaged() const { return engaged_; }

 private:
  AdmittanceSettings settings_;
  Vec3 deflection_ = Vec3::Zero();
  Vec3 rate_ = Vec3::Zero();
  Vec3 force_prev_ = Vec3::Zero();  // f of the previous step: a0 of the trapezoidal rule
  Vec2 q_d_ = Vec2::Zero();
  Vec2 dq_d_prev_ = Vec2::Zero();
  Vec2 q_d_prev_nominal_ = Vec2::Zero();
  double gain_ = 0.0;
  bool engaged_ = false;  // active, or still relaxing after becoming inactive
  bool started_ = false;
};

}  // namespace armd
