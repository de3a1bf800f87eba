#include "armd/core/admittance.hpp"

#include <cmath>

namespace armd {

void admittanceTimeConstants(double m, double c, double k, double* slow_s, double* fast_s) {
  const double disc = c * c - 4.0 * m * k;
  if (disc <= 0.0) {
    *slow_s = *fast_s = 2.0 * m / c;
    return;
  }
  const double root = std::sqrt(disc);
  *slow_s = 2.0 * m / (c - root);  // -1 / s1 with s1 = (-c + root) / 2m
  *fast_s = 2.0 * m / (c + root);
}

double admittanceStepNumber(double m, double c, double k, double dt_s) {
  const double disc = c * c - 4.0 * m * k;
  const double fastest = disc >= 0.0 ? (c + std::sqrt(disc)) / (2.0 * m) : std::sqrt(k / m);  // |s| of the fast mode
  return dt_s * fastest;  // with k = 0: dt c / m
}

bool Admittance::configure(const AdmittanceSettings& s) {
  if (!(s.mass_kg.minCoeff() > 0.0) || !(s.damping_ns_m.minCoeff() >= 0.0) || !(s.stiffness_n_m.minCoeff() >= 0.0) ||
      !(s.max_deflection_m > 0.0) || !(s.max_speed_m_s > 0.0) || !(s.ramp_s >= 0.0)) {
    return false;
  }
  settings_ = s;
  started_ = false;
  return true;
}

void Admittance::setParameters(const Vec3& m, const Vec3& c, const Vec3& k) noexcept {
  if (m.minCoeff() > 0.0 && c.minCoeff() >= 0.0 && k.minCoeff() >= 0.0) {
    settings_.mass_kg = m;
    settings_.damping_ns_m = c;
    settings_.stiffness_n_m = k;
  }
}

void Admittance::reset(const DesiredState& nominal) noexcept {
  deflection_.setZero();
  rate_.setZero();
  force_prev_.setZero();
  q_d_ = nominal.q;
  q_d_prev_nominal_ = nominal.q;
  dq_d_prev_ = nominal.dq;
  gain_ = 0.0;
  engaged_ = false;
  started_ = true;
}

AdmittanceOutput Admittance::update(const DesiredState& nominal, const Vec3& force_n, bool active,
                                    double dt_s) noexcept {
  if (!started_) reset(nominal);
  AdmittanceOutput out;
  // Idle and relaxed: pass the nominal through and keep the state on it.
  const bool relaxed = deflection_.norm() < 1e-7 && rate_.norm() < 1e-7;
  if (!active && relaxed) {
    reset(nominal);
    out.desired = nominal;
    return out;
  }
  engaged_ = true;

  // Force input with its enabling ramp and optional deadband.
  const double step = settings_.ramp_s > 0.0 ? dt_s / settings_.ramp_s : 1.0;
  gain_ = active ? std::min(1.0, gain_ + step) : 0.0;
  Vec3 f = gain_ * force_n;
  for (int k = 0; k < 3; ++k)
    if (std::abs(f[k]) < settings_.force_deadband_n) f[k] = 0.0;
  if (!f.allFinite()) f.setZero();
  out.force_used_n = f;

  // (5-2): m a + c v + k d = f per axis, one step of the trapezoidal rule: the
  // accelerations at both ends of the step, the new one at the new state,
  //   v1 = v0 + h/2 (a0 + a1),  d1 = d0 + h/2 (v0 + v1),
  // solved for v1 in closed form (implicit, A-stable; admittanceStepNumber).
  Vec3 rate, deflection;
  const double h = dt_s;
  for (int k = 0; k < 3; ++k) {
    const double m = settings_.mass_kg[k], c = settings_.damping_ns_m[k], kk = settings_.stiffness_n_m[k];
    const double v0 = rate_[k], d0 = deflection_[k];
    const double a0 = (force_prev_[k] - c * v0 - kk * d0) / m;
    rate[k] = (v0 + 0.5 * h * a0 + 0.5 * h / m * (f[k] - kk * d0 - 0.5 * kk * h * v0)) /
              (1.0 + 0.5 * h * c / m + 0.25 * h * h * kk / m);
    deflection[k] = d0 + 0.5 * h * (v0 + rate[k]);
  }
  if (rate.norm() > settings_.max_speed_m_s) {
    rate *= settings_.max_speed_m_s / rate.norm();
    out.clamped = true;
  }
  if (out.clamped) deflection = deflection_ + 0.5 * h * (rate + rate_);  // with the limited rate
  if (deflection.norm() > settings_.max_deflection_m) {
    deflection *= settings_.max_deflection_m / deflection.norm();
    const double outward = rate.dot(deflection.normalized());
    if (outward > 0.0) rate -= outward * deflection.normalized();  // no push further out
    out.clamped = true;
  }

  // Nominal in Cartesian space (5-6)-(5-7), then the desired Cartesian motion.
  const LinkLengths& links = settings_.links;
  const Vec3 x_n = forwardKinematics(links, nominal.q);
  const Vec3 dx_n = translationalJacobian(links, nominal.q) * nominal.dq;
  const Vec3 x_d = x_n + deflection;
  const Vec3 dx_d = dx_n + rate;

  // (5-4) as a Gauss-Newton step onto x_d, then (5-3) at the new q_d; both guarded near
  // cos q2 = 0 and limited in joint speed relative to the nominal.
  const double step_limit = settings_.max_joint_speed_rad_s * dt_s;
  const Mat23 j_prev = pseudoInverse(translationalJacobian(links, q_d_), settings_.pinv_min_singular_m,
                                     settings_.pinv_damping_m).value;
  Vec2 q_d = q_d_ + j_prev * (x_d - forwardKinematics(links, q_d_));
  const Vec2 nominal_step = nominal.q - q_d_prev_nominal_;
  for (int i = 0; i < kJoints; ++i) {
    const double extra = (q_d[i] - q_d_[i]) - nominal_step[i];
    if (std::abs(extra) > step_limit) {
      q_d[i] = q_d_[i] + nominal_step[i] + std::copysign(step_limit, extra);
      out.clamped = true;
    }
  }
  const Mat23 j_pinv = pseudoInverse(translationalJacobian(links, q_d), settings_.pinv_min_singular_m,
                                     settings_.pinv_damping_m).value;
  Vec2 dq_out = j_pinv * dx_d;  // (5-3)
  for (int i = 0; i < kJoints; ++i) {
    const double extra = dq_out[i] - nominal.dq[i];
    if (std::abs(extra) > settings_.max_joint_speed_rad_s) {
      dq_out[i] = nominal.dq[i] + std::copysign(settings_.max_joint_speed_rad_s, extra);
      out.clamped = true;
    }
  }

  // Joint soft limits: approaching one, the speed toward it is held to what the braking
  // acceleration can stop in the distance left (no velocity step at the limit); beyond
  // it, q_d is clamped. Either way the admittance state is recomputed from the limited
  // q_d, so nothing winds up.
  bool joint_clamped = false;
  const double brake = settings_.max_joint_accel_rad_s2;
  for (int i = 0; i < kJoints; ++i) {
    const double lim = settings_.soft_limit_rad[i] - settings_.soft_limit_margin_rad;
    const double toward = dq_out[i] >= 0.0 ? lim - q_d_[i] : lim + q_d_[i];  // distance left, this direction
    const double allowed = std::sqrt(2.0 * brake * std::max(0.0, toward));
    if (std::abs(dq_out[i]) > allowed) {
      dq_out[i] = std::copysign(allowed, dq_out[i]);
      q_d[i] = q_d_[i] + 0.5 * dt_s * (dq_out[i] + dq_d_prev_[i]);
      joint_clamped = true;
    }
    if (std::abs(q_d[i]) > lim) {
      q_d[i] = std::copysign(lim, q_d[i]);
      dq_out[i] = 0.0;
      joint_clamped = true;
    }
  }
  if (joint_clamped) {
    deflection = forwardKinematics(links, q_d) - x_n;
    rate = translationalJacobian(links, q_d) * dq_out - dx_n;
    out.clamped = true;
  }

  if (!q_d.allFinite() || !dq_out.allFinite() || !deflection.allFinite() || !rate.allFinite()) {
    // Never hand the controller a non-finite target: stay on the nominal.
    reset(nominal);
    out.desired = nominal;
    out.clamped = true;
    return out;
  }
  out.desired.q = q_d;
  out.desired.dq = dq_out;
  out.desired.ddq = (dq_out - dq_d_prev_) / dt_s;  // (5-5)
  for (int i = 0; i < kJoints; ++i) {  // bounded relative to the nominal: no feed-forward spike
    const double extra = out.desired.ddq[i] - nominal.ddq[i];
    if (std::abs(extra) > settings_.max_joint_accel_rad_s2) {
      out.desired.ddq[i] = nominal.ddq[i] + std::copysign(settings_.max_joint_accel_rad_s2, extra);
    }
  }
  deflection_ = deflection;
  rate_ = rate;
  force_prev_ = f;
  q_d_ = q_d;
  q_d_prev_nominal_ = nominal.q;
  dq_d_prev_ = dq_out;
  out.deflection_m = deflection;
  out.deflection_rate_m_s = rate;
  return out;
}

}  // namespace armd
