#include "armd/core/adaptive_controller.hpp"

#include <algorithm>
#include <cmath>

#include "armd/core/arm_model.hpp"

namespace armd {

double deadzone(double s, double phi) noexcept {
  const double x = s / phi;
  const double sat = x >= 1.0 ? 1.0 : (x <= -1.0 ? -1.0 : x);
  return s - phi * sat;
}

Vec2 addDitherWithinCap(const Vec2& control_nm, const Vec2& dither_nm, const Vec2& cap_nm, bool* capped) noexcept {
  Vec2 total;
  *capped = false;
  for (int i = 0; i < kJoints; ++i) {
    const double wanted = control_nm[i] + dither_nm[i];
    total[i] = std::abs(control_nm[i]) >= cap_nm[i] ? control_nm[i] : std::clamp(wanted, -cap_nm[i], cap_nm[i]);
    *capped = *capped || total[i] != wanted;
  }
  return total;
}

Vec2 AdaptiveController::ditherTorque(double t_s) const noexcept {
  const DitherSettings& d = settings_.dither;
  Vec2 amplitude = d.amplitude_nm;
  for (int i = 0; i < kJoints; ++i) {
    amplitude[i] += d.hinge_fraction * std::max(std::abs(hinge_[i].positive()), std::abs(hinge_[i].negative()));
    if (hinge_[i].followsPath()) amplitude[i] = 0.0;
  }
  return amplitude * std::sin(2.0 * M_PI * d.frequency_hz * t_s);
}

bool AdaptiveController::configure(const ControllerSettings& settings) {
  for (const PdGains* g : {&settings.train, &settings.test}) {
    if (!(g->kp.minCoeff() > 0.0) || !(g->kd.minCoeff() > 0.0)) return false;
  }
  if (!(settings.deadzone_phi > 0.0)) return false;
  settings_ = settings;
  active_mask_ = activeJointMask(settings.dof);
  a_hat_.setZero();
  for (int i = 0; i < kJoints; ++i) {
    if (!rbf_[i].configure(settings.rbf[i])) return false;
    hinge_[i].configure(settings.hinge, i);
    desired_direction_[i].reset();
  }
  resetIntegrators();
  return true;
}

void AdaptiveController::resetIntegrators() noexcept {
  for (int i = 0; i < kJoints; ++i) {
    previous_rate_[i].setZero();
    rbf_[i].resetIntegrator();
    hinge_[i].resetIntegrator();
  }
}

double AdaptiveController::learnedFriction(int joint, double v) const noexcept {
  return rbf_[joint].evaluate(v) + hinge_[joint].evaluate(v);
}

double AdaptiveController::lawFriction(int joint, double v, double q_path, bool path_moves) noexcept {
  feedforward_on_path_[joint] = false;
  if (!settings_.hinge.enabled || !settings_.hinge.desired_path_feedforward) return learnedFriction(joint, v);
  const double xp = settings_.hinge.presliding_rad[joint] > 0.0 ? settings_.hinge.presliding_rad[joint] : kStepPreslidingRad;
  const double h = desired_direction_[joint].advance(q_path, xp);
  if (!path_moves) return learnedFriction(joint, v);  // a planned rest: as without it
  feedforward_on_path_[joint] = true;
  return rbf_[joint].evaluate(v) + hinge_[joint].evaluateAt(h);
}

Vec2 AdaptiveController::modelTorqueAlong(const DesiredState& d) noexcept {
  Vec2 friction;
  for (int i = 0; i < kJoints; ++i) friction[i] = lawFriction(i, d.dq[i], d.q[i], d.dq[i] != 0.0);
  return regressorEstimation(d.q, d.dq, d.ddq) * a_hat_ + friction;  // (A-17) + the law's friction
}

double AdaptiveController::steadyFriction(int joint, double v) const noexcept {
  return rbf_[joint].evaluate(v) + hinge_[joint].steadyState(v);
}

Vec2 AdaptiveController::modelTorque(const DesiredState& d) const noexcept {
  Vec2 friction;
  for (int i = 0; i < kJoints; ++i) friction[i] = learnedFriction(i, d.dq[i]);
  return regressorEstimation(d.q, d.dq, d.ddq) * a_hat_ + friction;  // (A-17) + f_hat + f_hinge
}

ControlOutput AdaptiveController::update(const JointState& state, const JointAngles& angles,
                                         const DesiredState& desired, ControlMode mode, bool adapt,
                                         const DesiredState* path) noexcept {
  const DesiredState& along = path != nullptr ? *path : desired;
  const PdGains& gains = mode == ControlMode::kTrain ? settings_.train : settings_.test;
  const Vec2 lambda = gains.kp.cwiseQuotient(gains.kd);  // Lambda = Kd^-1 Kp

  ControlOutput out;
  out.e = state.q - desired.q;
  const Vec2 de = state.dq - desired.dq;
  out.s = de + lambda.cwiseProduct(out.e);                        // (2-12)
  const Vec2 dq_r = desired.dq - lambda.cwiseProduct(out.e);      // code's sign convention
  const Vec2 ddq_r = desired.ddq - lambda.cwiseProduct(de);

  const Mat29 y = regressorControl(angles, state.dq, dq_r, ddq_r);
  for (int i = 0; i < kJoints; ++i) {
    out.s_delta[i] = deadzone(out.s[i], settings_.deadzone_phi) * active_mask_[i];
    out.friction_nm[i] = lawFriction(i, state.dq[i], along.q[i], along.dq[i] != 0.0);
  }
  out.torque_nm = y * a_hat_ + out.friction_nm - gains.kd.cwiseProduct(out.s);  // (2-48)

  if (!adapt) {
    if (was_adapting_) resetIntegrators();
    was_adapting_ = false;
    return out;
  }
  was_adapting_ = true;
  // da_hat/dt = -Gamma Y^T s_delta (A-21)-(A-29), split by joint row so that each part is
  // integrated with that joint's own dt (trapezoidal rule, A-2).
  for (int i = 0; i < kJoints; ++i) {
    const Vec9 rate = -settings_.gamma.cwiseProduct(y.row(i).transpose()) * out.s_delta[i];
    a_hat_ += 0.5 * state.dt_s[i] * (rate + previous_rate_[i]);
    previous_rate_[i] = rate;
    if (active_mask_[i] > 0.0) {
      rbf_[i].adapt(state.dq[i], out.s_delta[i], settings_.gamma_c, state.dt_s[i]);  // (2-30)
      if (feedforward_on_path_[i]) {
        hinge_[i].adaptAt(desired_direction_[i].value(), out.s_delta[i], state.dt_s[i]);
      } else {
        hinge_[i].adapt(state.dq[i], out.s_delta[i], state.dt_s[i]);
      }
    }
  }
  return out;
}

}  // namespace armd
