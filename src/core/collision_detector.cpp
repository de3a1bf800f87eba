#include "armd/core/collision_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armd {

namespace {

constexpr double kReversalMinAccelRadS2 = 1e-3;  // below: resting, not passing through a reversal

long cyclesOf(double seconds, double rate_hz) { return std::max(1L, std::lround(seconds * rate_hz)); }

bool levelsValid(const CollisionLevels& l) {
  return l.joint_nm.minCoeff() > 0.0 && l.cartesian_n > 0.0 && l.joint_nm.allFinite() && std::isfinite(l.cartesian_n);
}

}  // namespace

const char* contactLevelName(ContactLevel level) {
  switch (level) {
    case ContactLevel::kContact: return "contact";
    case ContactLevel::kCollision: return "collision";
    case ContactLevel::kNone: break;
  }
  return "none";
}

bool CollisionDetector::configure(const CollisionSettings& settings, double rate_hz) {
  if (!levelsValid(settings.contact) || !levelsValid(settings.collision)) return false;
  if ((settings.collision.joint_nm - settings.contact.joint_nm).minCoeff() < 0.0 ||
      settings.collision.cartesian_n < settings.contact.cartesian_n) {
    return false;
  }
  if (!(settings.accelerating_factor >= 1.0) || !(settings.reversal_factor >= 1.0) || !(settings.accelerating_rad_s2 > 0.0) ||
      !(settings.reversal_velocity_rad_s >= 0.0) || !(settings.debounce_s >= 0.0) || !(settings.clear_s >= 0.0) ||
      !(settings.arm_after_s >= 0.0) || !(settings.rearm_after_s >= 0.0) || !(rate_hz > 0.0)) {
    return false;
  }
  settings_ = settings;
  debounce_cycles_ = cyclesOf(settings.debounce_s, rate_hz);
  clear_cycles_ = cyclesOf(settings.clear_s, rate_hz);
  arm_cycles_ = settings.arm_after_s > 0.0 ? cyclesOf(settings.arm_after_s, rate_hz) : 0;
  rearm_cycles_ = settings.rearm_after_s > 0.0 ? cyclesOf(settings.rearm_after_s, rate_hz) : 0;
  reset();
  return true;
}

void CollisionDetector::reset() noexcept {
  needed_quiet_cycles_ = arm_cycles_;
  armed_ = arm_cycles_ == 0;
  quiet_cycles_ = 0;
  contact_run_ = collision_run_ = below_run_ = 0;
  level_ = ContactLevel::kNone;
  event_open_ = false;
  event_ = CollisionEvent{};
  raised_[0] = raised_[1] = false;
  factor_ = Vec2::Ones();
  cartesian_factor_ = 1.0;
  would_react_ = 0;
  would_react_first_s_ = std::numeric_limits<double>::quiet_NaN();
  event_would_react_ = false;
}

void CollisionDetector::recover() noexcept {
  level_ = ContactLevel::kNone;
  needed_quiet_cycles_ = rearm_cycles_;
  armed_ = rearm_cycles_ == 0;
  quiet_cycles_ = 0;
  contact_run_ = collision_run_ = 0;
  event_open_ = false;
}

double CollisionDetector::worstRatio(const CollisionLevels& levels, const Vec2& tau, const Vec3& f, int* channel,
                                     double* value, double* threshold) const noexcept {
  double worst = 0.0;
  for (int i = 0; i < kJoints; ++i) {
    const double th = levels.joint_nm[i] * factor_[i];
    const double ratio = std::abs(tau[i]) / th;
    if (ratio > worst) {
      worst = ratio;
      *channel = kCollisionChannelJoint1 + i;
      *value = tau[i];
      *threshold = th;
    }
  }
  const double th = levels.cartesian_n * cartesian_factor_;
  const double ratio = f.norm() / th;
  if (ratio > worst) {
    int axis = 0;
    f.cwiseAbs().maxCoeff(&axis);
    worst = ratio;
    *channel = kCollisionChannelX + axis;  // the axis of the largest component names the event
    *value = f.norm();                     // the magnitude the threshold applies to (as the peak)
    *threshold = th;
  }
  return worst;
}

CollisionUpdate CollisionDetector::update(double t_s, const Vec2& tau_ext_nm, const Vec3& force_n,
                                          const Vec2& dq_desired, const Vec2& ddq_desired) noexcept {
  CollisionUpdate out;
  // Raised thresholds where the model is weaker: accelerating, or through a reversal.
  for (int i = 0; i < kJoints; ++i) {
    const double a = std::abs(ddq_desired[i]);
    const bool reversal = !reversal_modelled_[i] && std::abs(dq_desired[i]) < settings_.reversal_velocity_rad_s &&
                          a >= kReversalMinAccelRadS2;
    const bool accelerating = a >= settings_.accelerating_rad_s2;
    factor_[i] = std::max(accelerating ? settings_.accelerating_factor : 1.0, reversal ? settings_.reversal_factor : 1.0);
    raised_[i] = accelerating || reversal;
  }
  cartesian_factor_ = std::max(factor_[0], factor_[1]);

  int contact_channel = -1, collision_channel = -1;
  double contact_value = 0.0, collision_value = 0.0, contact_th = 0.0, collision_th = 0.0;
  const double contact_ratio =
      worstRatio(settings_.contact, tau_ext_nm, force_n, &contact_channel, &contact_value, &contact_th);
  const double collision_ratio =
      worstRatio(settings_.collision, tau_ext_nm, force_n, &collision_channel, &collision_value, &collision_th);
  const bool above_contact = contact_ratio > 1.0;

  if (!armed_) {  // arms after arm_after_s of quiet
    quiet_cycles_ = above_contact ? 0 : quiet_cycles_ + 1;
    if (quiet_cycles_ >= needed_quiet_cycles_) armed_ = true;
    out.level = level_;
    return out;
  }

  contact_run_ = above_contact ? contact_run_ + 1 : 0;
  collision_run_ = collision_ratio > 1.0 ? collision_run_ + 1 : 0;
  below_run_ = above_contact ? 0 : below_run_ + 1;

  if (event_open_) {  // the peak of the event's channel until the contact clears
    const int c = event_.channel;
    const double v = c < kCollisionChannelX ? std::abs(tau_ext_nm[c]) : force_n.norm();
    event_.peak = std::max(event_.peak, v);
    if (below_run_ >= clear_cycles_) {
      event_open_ = false;
      if (level_ == ContactLevel::kContact) level_ = ContactLevel::kNone;
    }
  }
  auto open = [&](ContactLevel level, int channel, double value, double threshold) {
    event_.t_s = t_s;
    event_.level = level;
    event_.channel = channel;
    event_.value = value;
    event_.threshold = threshold;
    event_.peak = channel < kCollisionChannelX ? std::abs(tau_ext_nm[channel]) : force_n.norm();
    event_open_ = true;
    event_would_react_ = false;
  };
  if (level_ == ContactLevel::kNone && contact_run_ >= debounce_cycles_) {
    level_ = ContactLevel::kContact;
    open(ContactLevel::kContact, contact_channel, contact_value, contact_th);
    out.new_contact = true;
  }
  if (!settings_.contact_only && level_ != ContactLevel::kCollision && collision_run_ >= debounce_cycles_) {
    level_ = ContactLevel::kCollision;
    open(ContactLevel::kCollision, collision_channel, collision_value, collision_th);
    out.new_collision = true;
  }
  // What the reaction would have been: the collision thresholds crossed, once per event.
  const bool would_react = settings_.contact_only
                               ? event_open_ && !event_would_react_ && collision_run_ >= debounce_cycles_
                               : out.new_collision;
  if (would_react) {
    if (would_react_ == 0) would_react_first_s_ = t_s;
    ++would_react_;
    event_would_react_ = true;
    out.new_would_react = true;
  }
  out.level = level_;
  return out;
}

}  // namespace armd
