#include "sim/plant.hpp"

#include <Eigen/LU>
#include <cmath>

#include "armd/core/arm_model.hpp"

namespace armd::sim {

double FrictionModel::velocityTorque(double v) const {
  switch (kind) {
    case Kind::kNone: return 0.0;
    case Kind::kSmooth: {
      const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
      return coulomb_nm * (1.0 - std::exp(-std::abs(v) / velocity_scale_rad_s)) * sign +
             viscous_nm_s_rad * v;  // (3-8)
    }
    case Kind::kStribeck: {
      const double r = v / stribeck_velocity_rad_s;
      return (coulomb_nm + (static_nm - coulomb_nm) * std::exp(-r * r)) *
                 std::tanh(v / smoothing_velocity_rad_s) +
             viscous_nm_s_rad * v;
    }
  }
  return 0.0;
}

double FrictionModel::torque(double q, double v) const {
  if (ripple_nm == 0.0) return velocityTorque(v);  // no sin() for a term that is zero
  return velocityTorque(v) + ripple_nm * std::sin(ripple_cycles_per_rev * q + ripple_phase_rad);
}

void Plant::configure(const PlantSettings& settings) {
  settings_ = settings;
  reset();
}

void Plant::reset() {
  q_ = settings_.initial_q_rad;
  dq_.setZero();
}

Vec2 Plant::acceleration(const Vec2& q_rad, const Vec2& dq, const Vec2& tau, const Vec3& f_ext) const noexcept {
  const Vec9& a = settings_.a_true;
  const JointAngles q(q_rad);  // sin/cos once for every term below
  Vec2 rhs = tau - coriolisTorque(a, q, dq) - gravityTorque(a, q);  // solved for ddq
  const Vec3 f = settings_.wall.enabled ? Vec3(f_ext + wallForce(q, dq)) : f_ext;
  if (f.squaredNorm() > 0.0) rhs += translationalJacobian(settings_.links, q).transpose() * f;
  for (int i = 0; i < kJoints; ++i) rhs[i] -= settings_.friction[i].torque(q_rad[i], dq[i]);
  return inertiaMatrix(a, q).inverse() * rhs;
}

Vec3 Plant::wallForce(const JointAngles& q, const Vec2& dq) const noexcept {
  const WallSettings& w = settings_.wall;
  if (!w.enabled || time_s_ < w.active_from_s) return Vec3::Zero();
  const double penetration = -w.normal.dot(forwardKinematics(settings_.links, q) - w.point_m);
  if (penetration <= 0.0) return Vec3::Zero();
  const double normal_speed = w.normal.dot(translationalJacobian(settings_.links, q) * dq);
  const double push = w.stiffness_n_m * penetration - w.damping_ns_m * normal_speed;
  return push > 0.0 ? Vec3(push * w.normal) : Vec3::Zero();
}

void Plant::step(const Vec2& tau, const Vec3& f_ext, double dt_s) noexcept {
  const int n = settings_.substeps;
  const double h = dt_s / n;
  for (int k = 0; k < n; ++k) {  // classic RK4 on (q, dq)
    const Vec2 k1v = dq_;
    const Vec2 k1a = acceleration(q_, dq_, tau, f_ext);
    const Vec2 k2v = dq_ + 0.5 * h * k1a;
    const Vec2 k2a = acceleration(q_ + 0.5 * h * k1v, k2v, tau, f_ext);
    const Vec2 k3v = dq_ + 0.5 * h * k2a;
    const Vec2 k3a = acceleration(q_ + 0.5 * h * k2v, k3v, tau, f_ext);
    const Vec2 k4v = dq_ + h * k3a;
    const Vec2 k4a = acceleration(q_ + h * k3v, k4v, tau, f_ext);
    q_ += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    dq_ += h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a);
  }
}

}  // namespace armd::sim
