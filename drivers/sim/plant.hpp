// Physics of the simulated pitch-roll arm: with a true parameter vector, a
// per-joint friction model and an external end-effector force, integrated with RK4 over
// one control period with the torque held (SPEC 12). A LuGre joint's bristle state is
// advanced once per substep, outside RK4 (Plant::step).
//
// Symbols: q [rad], dq [rad/s], tau [N m], f_ext world-frame force [N].
#pragma once

#include "armd/core/kinematics.hpp"
#include "armd/core/types.hpp"

namespace armd::sim {

// One zero-order-hold step of the LuGre bristle state (see FrictionModel::bristleStep).
struct BristleStep {
  double z_rad = 0.0;         // z at the end of the step [rad]
  double dz_rad_s = 0.0;      // mean dz/dt over the step, (z_end - z) / h [rad/s]
  double torque_nm = 0.0;     // sigma0 z_end + sigma1 dz: the bristle part of F [N m]
};

struct FrictionModel {
  enum class Kind { kNone, kSmooth, kStribeck, kLugre };
  Kind kind = Kind::kSmooth;
  // kSmooth (3-8): fc (1 - exp(-|v|/vs)) sign(v) + b v
  double coulomb_nm = 0.25;
  double velocity_scale_rad_s = 0.15;
  double viscous_nm_s_rad = 0.25;
  // kStribeck: (fc + (fs - fc) exp(-(v/v_st)^2)) tanh(v/v_eps) + b v
  double static_nm = 0.0;
  double stribeck_velocity_rad_s = 0.01;
  double smoothing_velocity_rad_s = 1e-3;
  // kLugre (Canudas de Wit, Olsson, Astrom, Lischinsky 1995), a state z per joint:
  //   F = sigma0 z + sigma1 dz/dt + sigma2 v,  dz/dt = v - sigma0 |v| z / g(v),
  //   g(v) = fc + (fs - fc) exp(-(v/v_st)^2)   (the paper's Gaussian, exponent 2).
  // fc = coulomb_nm, fs = static_nm, v_st = stribeck_velocity_rad_s, sigma2 = viscous_nm_s_rad.
  double bristle_stiffness_nm_rad = 1e5;   // sigma0
  double bristle_damping_nm_s_rad = 0.0;   // sigma1
  // Position ripple of the harmonic drive: A sin(n q + phase) (any kind).
  double ripple_nm = 0.0;
  double ripple_cycles_per_rev = 2.0;
  double ripple_phase_rad = 0.0;

  // Velocity-dependent part only: what a friction network can learn. For kLugre the
  // steady state F_ss(v) = g(v) sign(v) + sigma2 v.
  double velocityTorque(double v) const;
  // Memoryless friction at (q, v). For kLugre without the bristle part (Plant adds it).
  double torque(double q, double v) const;

  // kLugre: the Stribeck curve g(v) [N m] and one step of z over h_s with v held.
  double stribeckCurve(double v) const;
  BristleStep bristleStep(double z_rad, double v, double h_s) const;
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
  // LuGre bristle state z and its torque sigma0 z + sigma1 dz over the last substep
  // (zero for other friction models).
  const Vec2& bristleZ() const { return bristle_z_rad_; }
  const Vec2& bristleTorque() const { return bristle_torque_nm_; }

 private:
  PlantSettings settings_;
  Vec2 q_ = Vec2::Zero();
  Vec2 dq_ = Vec2::Zero();
  Vec2 bristle_z_rad_ = Vec2::Zero();
  Vec2 bristle_torque_nm_ = Vec2::Zero();  // held over one substep's RK4 stages
  double time_s_ = 0.0;

  bool anyLugre() const noexcept;
  void advanceBristles(double h_s) noexcept;  // z and its torque over one substep
};

}  // namespace armd::sim
