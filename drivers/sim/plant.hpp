// Physics of the simulated pitch-roll arm: with a true parameter vector, a
// per-joint friction model and an external end-effector force, integrated with RK4 over
// one control period with the torque held (SPEC 12).
//
// Symbols: q [rad], dq [rad/s], tau [N m], f_ext world-frame force [N].
#pragma once

#include "armd/core/kinematics.hpp"
#include "armd/core/types.hpp"

namespace armd::sim {

struct FrictionModel {
  enum class Kind { kNone, kSmooth, kStribeck };
  Kind kind = Kind::kSmooth;
  // kSmooth (3-8): fc (1 - exp(-|v|/vs)) sign(v) + b v
  double coulomb_nm = 0.25;
  double velocity_scale_rad_s = 0.15;
  double viscous_nm_s_rad = 0.25;
  // kStribeck: (fc + (fs - fc) exp(-(v/v_st)^2)) tanh(v/v_eps) + b v
  double static_nm = 0.0;
  double stribeck_velocity_rad_s = 0.01;
  double smoothing_velocity_rad_s = 1e-3;
  // Position ripple of the harmonic drive: A sin(n q + phase) (any kind).
  double ripple_nm = 0.0;
  double ripple_cycles_per_rev = 2.0;
  double ripple_phase_rad = 0.0;

  // Velocity-dependent part only: what a friction network can learn.
  double velocityTorque(double v) const;
  double torque(double q, double v) const;
};

// A virtual wall: the half-space behind the plane through `point_m` with outward normal
// `normal` (pointing into free space). In contact it pushes the end effector out with
// max(0, k penetration - c normal speed) along the normal; it never pulls.
struct WallSettings {
  bool enabled = false;
  Vec3 point_m = Vec3::Zero();
  Vec3 normal = Vec3(0.0, -1.0, 0.0);
  double stiffness_n_m = 50000.0;
  double damping_ns_m = 100.0;
  double active_from_s = 0.0;  // the wall is put in place at this time (after training)
};

struct PlantSettings {
  Vec9 a_true = Vec9::Zero();
  FrictionModel friction[kJoints];
  LinkLengths links;
  Vec2 initial_q_rad = Vec2::Zero();
  int substeps = 1;
  WallSettings wall;
};

class Plant {
 public:
  void configure(const PlantSettings& settings);
  void reset();

  // Advances by dt with motor torque tau and world-frame end-effector force f_ext held.
  void step(const Vec2& tau_nm, const Vec3& f_ext_world_n, double dt_s) noexcept;
  void setTime(double t_s) noexcept { time_s_ = t_s; }

  // Joint acceleration for the given state and inputs: H^-1 (tau + J^T f - C dq - g - f_v).
  Vec2 acceleration(const Vec2& q, const Vec2& dq, const Vec2& tau_nm, const Vec3& f_ext) const noexcept;

  // Contact force of the wall on the end effector at (q, dq), world frame [N].
  Vec3 wallForce(const JointAngles& q, const Vec2& dq) const noexcept;

  const Vec2& q() const { return q_; }
  const Vec2& dq() const { return dq_; }
  const PlantSettings& settings() const { return settings_; }

 private:
  PlantSettings settings_;
  Vec2 q_ = Vec2::Zero();
  Vec2 dq_ = Vec2::Zero();
  double time_s_ = 0.0;
};

}  // namespace armd::sim
