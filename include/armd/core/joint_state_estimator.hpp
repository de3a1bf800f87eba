// Joint velocity and acceleration from encoder positions (SPEC 5):
//   dq = alpha dq_prev + (1 - alpha) (q - q_prev) / dt     (alpha = 0.3 on the old rig)
//   ddq_raw = (dq - dq_prev) / dt   (filtered by the force estimator, not here)
// Each joint uses its own sample interval.
#pragma once

#include "armd/core/types.hpp"

namespace armd {

struct JointStateSettings {
  double velocity_smoothing = 0.3;          // alpha
  double glitch_accel_limit_rad_s2 = 75.0;  // raw acceleration beyond this triggers a re-read
  int glitch_max_rereads = 4;
  bool glitch_is_motion = false;  // a jump that survives every re-read: fault (false) or real motion
};

class JointStateEstimator {
 public:
  void configure(const JointStateSettings& settings) { settings_ = settings; }

  // First sample: zero velocity.
  void reset(const Vec2& q) noexcept;

  // Raw acceleration joint i would have if its position were q_i now (for glitch checks).
  double rawAcceleration(int joint, double q, double dt_s) const noexcept;

  // Accepts a new sample with each joint's own dt.
  void update(const Vec2& q, const Vec2& dt_s) noexcept;

  const Vec2& q() const { return q_; }
  const Vec2& dq() const { return dq_; }
  const Vec2& ddqRaw() const { return ddq_raw_; }
  const JointStateSettings& settings() const { return settings_; }

 private:
  double velocity(int joint, double q, double dt_s) const noexcept;

  JointStateSettings settings_;
  Vec2 q_ = Vec2::Zero();
  Vec2 dq_ = Vec2::Zero();
  Vec2 ddq_raw_ = Vec2::Zero();
};

}  // namespace armd
