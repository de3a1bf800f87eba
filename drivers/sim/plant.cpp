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
    case Kind::kLugre: {  // steady state of LuGre (dz/dt = 0): g(v) sign(v) + sigma2 v
      const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
      return stribeckCurve(v) * sign + viscous_nm_s_rad * v;
    }
  }
  return 0.0;
}

double FrictionModel::torque(double q, double v) const {
  // LuGre's memoryless part is sigma2 v; its bristle part is the plant's state.
  const double memoryless = kind == Kind::kLugre ? viscous_nm_s_rad * v : velocityTorque(v);
  if (ripple_nm == 0.0) return memoryless;  // no sin() for a term that is zero
  return memoryless + ripple_nm * std::sin(ripple_cycles_per_rev * q + ripple_phase_rad);
}

double FrictionModel::stribeckCurve(double v) const {
  const double r = v / stribeck_velocity_rad_s;
  return coulomb_nm + (static_nm - coulomb_nm) * std::exp(-r * r);  // g(v), 1995 paper, exponent 2
}

BristleStep FrictionModel::bristleStep(double z_rad, double v, double h_s) const {
  // With v held over the step, dz/dt = v - (sigma0 |v| / g(v)) z is linear in z: z relaxes
  // to z_ss = sign(v) g(v) / sigma0 at the rate r = sigma0 |v| / g(v), exactly
  //   z(h) = z_ss + (z - z_ss) exp(-r h)            (zero-order hold).
  // |z(h) - z_ss| <= |z - z_ss| for every h: no overshoot and no instability however stiff
  // sigma0 is (explicit Euler would need r h < 2). expm1 keeps v h exact as |v| -> 0.
  const double g = stribeckCurve(v);
  const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
  const double z_ss = sign * g / bristle_stiffness_nm_rad;
  const double approach = -std::expm1(-bristle_stiffness_nm_rad * std::abs(v) * h_s / g);  // 1 - e^(-r h)
  BristleStep out;
  out.z_rad = z_rad + (z_ss - z_rad) * approach;
  out.dz_rad_s = (out.z_rad - z_rad) / h_s;  // the step's own mean dz/dt for the sigma1 term
  out.torque_nm = bristle_stiffness_nm_rad * out.z_rad + bristle_damping_nm_s_rad * out.dz_rad_s;
  return out;
}

void Plant::configure(const PlantSettings& settings) {
  settings_ = settings;
  reset();
}

void Plant::reset() {
  q_ = settings_.initial_q_rad;
  dq_.setZero();
  bristle_z_rad_.setZero();
  bristle_torque_nm_.setZero();
}

bool Plant::anyLugre() const noexcept {
  for (const FrictionModel& f : settings_.friction) {
    if (f.kind == FrictionModel::Kind::kLugre) return true;
  }
  return false;
}

void Plant::advanceBristles(double h_s) noexcept {
  for (int i = 0; i < kJoints; ++i) {
    const FrictionModel& f = settings_.friction[i];
    if (f.kind != FrictionModel::Kind::kLugre) continue;
    const BristleStep b = f.bristleStep(bristle_z_rad_[i], dq_[i], h_s);
    bristle_z_rad_[i] = b.z_rad;
    bristle_torque_nm_[i] = b.torque_nm;
  }
}

Vec2 Plant::acceleration(const Vec2& q_rad, const Vec2& dq, const Vec2& tau, const Vec3& f_ext) const noexcept {
  const Vec9& a = settings_.a_true;
  const JointAngles q(q_rad);  // sin/cos once for every term below
  Vec2 rhs = tau - coriolisTorque(a, q, dq) - gravityTorque(a, q);  // solved for ddq
  const Vec3 f = settings_.wall.enabled ? Vec3(f_ext + wallForce(q, dq)) : f_ext;
  if (f.squaredNorm() > 0.0) rhs += translationalJacobian(settings_.links, q).transpose() * f;
  for (int i = 0; i < kJoints; ++i) {
    rhs[i] -= settings_.friction[i].torque(q_rad[i], dq[i]);
    if (settings_.friction[i].kind == FrictionModel::Kind::kLugre) rhs[i] -= bristle_torque_nm_[i];
  }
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
  // LuGre: z is advanced once per substep, outside RK4, from the substep's starting dq
  // (bristleStep, exact for v held), and its torque sigma0 z(h) + sigma1 dz is held over
  // the four stages. Near rest that is a spring sigma0 and damper sigma1 integrated
  // semi-implicitly (z at the step's end), stable for h < 2 / omega_n with
  // omega_n = sqrt(sigma0 / J) (MuJoCo's dcmotor notes): sigma0 = 1e6, J = 1 gives 2 ms,
  // the substep is 42 us at 3 kHz x 8. sigma2 v stays inside RK4 (not stiff).
  const bool lugre = anyLugre();
  for (int k = 0; k < n; ++k) {  // classic RK4 on (q, dq)
    if (lugre) advanceBristles(h);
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
