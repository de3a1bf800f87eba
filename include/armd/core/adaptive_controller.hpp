// Slotine-Li adaptive controller with RBF friction learning (Table 2.2, Appendix A.5).
//
// Symbols (SI):
//   e = q - q_d, de = dq - dq_d          tracking error [rad], [rad/s]
//   Lambda = Kd^-1 Kp                    [1/s]
//   s = de + Lambda e (2-12)             sliding variable [rad/s]
//   dq_r = dq_d - Lambda e, ddq_r = ddq_d - Lambda de   reference velocity/acceleration
//   s_delta                              s with the deadzone phi removed
//   tau = Y(q,dq,dq_r,ddq_r) a_hat + f_hat(dq) + f_hinge(dq) - Kd s   (2-48) [N m]
//   da_hat/dt = -Gamma Y^T s_delta       (A-21)-(A-29), training only
#pragma once

#include "armd/core/hinge_friction.hpp"
#include "armd/core/rbf_network.hpp"
#include "armd/core/types.hpp"

namespace armd {

enum class ControlMode { kTrain, kTest };

struct PdGains {
  Vec2 kp = Vec2(5000.0, 5000.0);  // [N m/rad]
  Vec2 kd = Vec2(300.0, 300.0);    // [N m s/rad]
};

// A torque dither added to the command in test-mode hold phases, and with `moving` in
// test-mode sinusoid phases too (by the control cycle):
// tau_i += amplitude_i sin(2 pi f t). It keeps a held joint out of stiction, so an
// external push reaches the motor current without first creeping the arm through the
// friction's low-velocity regime (docs/config.md, section 5). Zero amplitude = off.
struct DitherSettings {
  Vec2 amplitude_nm = Vec2::Zero();  // [N m] per joint
  double frequency_hz = 200.0;       // [Hz]
  bool moving = false;               // also in test-gain sinusoid phases (frozen model)
  // Adds this many times the joint's learned Coulomb step max(|B+|, |B-|) to the
  // amplitude, so the dither follows the stiction the controller has learned.
  double hinge_fraction = 0.0;
};
// The dither plus the control torque is capped at this fraction of the drive's limit: only
// the dither gives way (none where the control torque alone reaches the cap), so the dither
// never drives the output into its clamp nor takes holding torque away (the cap's cycles are
// counted).
constexpr double kDitherCommandCapFraction = 0.9;

// control + dither per joint, with only the dither giving way so that |sum| <= cap_nm
// (no dither where |control| alone reaches the cap). *capped: the dither gave way.
Vec2 addDitherWithinCap(const Vec2& control_nm, const Vec2& dither_nm, const Vec2& cap_nm, bool* capped) noexcept;

struct ControllerSettings {
  PdGains train;                               // Table A.2, training
  PdGains test{Vec2(320000.0, 210000.0), Vec2(1700.0, 1700.0)};
  double deadzone_phi = 0.001;                 // (A-19) [rad/s]
  Vec9 gamma = (Vec9() << 1000, 10, 1000, 10, 10, 10, 10, 1000, 1000).finished();  // diag(Gamma)
  double gamma_c = 3000.0;                     // RBF learning gain
  RbfLattice rbf[kJoints];
  HingeSettings hinge;
  DitherSettings dither;
  DofMode dof = DofMode::kTwoDof;
};

struct JointState {
  Vec2 q = Vec2::Zero();      // [rad]
  Vec2 dq = Vec2::Zero();     // [rad/s]
  Vec2 dt_s = Vec2::Zero();   // each joint's own sample interval [s]
};

struct DesiredState {
  Vec2 q = Vec2::Zero();
  Vec2 dq = Vec2::Zero();
  Vec2 ddq = Vec2::Zero();
};

struct ControlOutput {
  Vec2 torque_nm = Vec2::Zero();
  Vec2 e = Vec2::Zero();
  Vec2 s = Vec2::Zero();
  Vec2 s_delta = Vec2::Zero();
  Vec2 friction_nm = Vec2::Zero();    // f_hat + f_hinge
};

// Deadzone with the full saturation, including its x <= -1 branch.
double deadzone(double s, double phi) noexcept;

class AdaptiveController {
 public:
  // Validates and stores the settings, zeroes a_hat and the networks. Returns false (and
  // leaves the controller unusable) if a lattice does not fit or a gain is not positive.
  bool configure(const ControllerSettings& settings);

  // One cycle. Adapts a_hat, the RBF and hinge coefficients only if `adapt` is true.
  // `angles` are state.q's (a cycle computes them once for all its model terms).
  // path: what the hinge feedforward follows with HingeSettings::desired_path_feedforward,
  // the plan's nominal motion (the admittance loop's changes to `desired` are not followed:
  // its small back-and-forth would turn the step with it); nullptr = desired.
  ControlOutput update(const JointState& state, const JointAngles& angles, const DesiredState& desired,
                       ControlMode mode, bool adapt, const DesiredState* path = nullptr) noexcept;
  ControlOutput update(const JointState& state, const DesiredState& desired, ControlMode mode, bool adapt) noexcept {
    return update(state, JointAngles(state.q), desired, mode, adapt);
  }

  const Vec9& aHat() const { return a_hat_; }
  void setAHat(const Vec9& a) { a_hat_ = a; }
  const RbfNetwork& rbf(int joint) const { return rbf_[joint]; }
  RbfNetwork& rbf(int joint) { return rbf_[joint]; }
  const HingeFriction& hinge(int joint) const { return hinge_[joint]; }
  HingeFriction& hinge(int joint) { return hinge_[joint]; }
  const ControllerSettings& settings() const { return settings_; }

  // Learned friction f_hat(dq) + f_hinge(dq) of one joint [N m] (the hinge term at the
  // joint's direction state when it follows the path, HingeSettings::presliding_rad).
  double learnedFriction(int joint, double velocity_rad_s) const noexcept;
  // The same in steady sliding at v (direction state sgn v): the static friction curve.
  double steadyFriction(int joint, double velocity_rad_s) const noexcept;
  // Moves the hinge terms' direction states along the measured path to q (each cycle's
  // position, before the law and the estimators): what the estimators subtract
  // (learnedFriction) is of the measured path. With HingeSettings::desired_path_feedforward
  // the law feeds forward the terms of the desired path it tracks (update()), so that at a
  // reversal of the desired motion the feedforward turns with it and breaks the joint away,
  // instead of holding the stuck joint's old direction against the position loop.
  void advanceFrictionState(const Vec2& q_rad) noexcept {
    for (int i = 0; i < kJoints; ++i) hinge_[i].advance(q_rad[i]);
  }

  // The dither torque at time t_s [N m]: (amplitude_nm + hinge_fraction * learned Coulomb
  // step) sin(2 pi f t) per joint (DitherSettings), and none on a joint whose hinge terms
  // follow the path (HingeFriction::followsPath): its model knows the stuck joint's
  // friction, so nothing needs to keep it sliding (issue 28, docs/friction.md). Whether a
  // phase is dithered is the control cycle's call.
  Vec2 ditherTorque(double t_s) const noexcept;

  // The frozen learned model's torque along a desired motion, without feedback:
  // Y(q_d, dq_d, ddq_d) a_hat + f_hat(dq_d) + f_hinge(dq_d) [N m] ((A-17) with (2-48)'s friction).
  Vec2 modelTorque(const DesiredState& desired) const noexcept;
  // The same as the law would feed it forward along a desired path followed cycle by cycle
  // (the desired path's direction state advanced to desired.q): a scorer's frozen model.
  Vec2 modelTorqueAlong(const DesiredState& desired) noexcept;
  // A loaded model's presliding distance (its hinge terms were learned with it).
  void setPresliding(int joint, double presliding_rad) {
    settings_.hinge.presliding_rad[joint] = presliding_rad;
    hinge_[joint].configurePresliding(presliding_rad);
  }
  void setDesiredPathFeedforward(bool on) { settings_.hinge.desired_path_feedforward = on; }
  void resetDesiredDirection() noexcept {
    for (DirectionState& d : desired_direction_) d.reset();
  }

 private:
  void resetIntegrators() noexcept;
  // The friction the law feeds forward: f_hat(dq) + the hinge term of the path's direction
  // state (advanced to q_path) while the path moves, else learnedFriction (as without
  // desired_path_feedforward). Notes which in feedforward_on_path_.
  double lawFriction(int joint, double velocity_rad_s, double q_path_rad, bool path_moves) noexcept;

  ControllerSettings settings_;
  Vec2 active_mask_ = Vec2::Ones();
  Vec9 a_hat_ = Vec9::Zero();
  RbfNetwork rbf_[kJoints];
  HingeFriction hinge_[kJoints];
  // Previous derivative of a_hat contributed by each joint's row, for the trapezoidal rule.
  Vec9 previous_rate_[kJoints] = {Vec9::Zero(), Vec9::Zero()};
  bool was_adapting_ = false;
  DirectionState desired_direction_[kJoints];  // of the path the feedforward follows
  bool feedforward_on_path_[kJoints] = {false, false};
};

}  // namespace armd
