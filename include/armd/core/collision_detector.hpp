// Collision detection at two levels (issue 19), on a detection path that is never held.
//
// Inputs each cycle: the external joint torque tau_ext [N m] of a momentum observer that
// runs without the reversal hold, its force f = (J^T)^+ tau_ext [N] (3-5), and the nominal
// motion (dq_d, ddq_d), which says where the model is weaker.
//
//   contact     |tau_ext,i| > contact.joint_nm[i] or |f| > contact.cartesian_n: reported,
//               clears itself after clear_s below every contact threshold.
//   collision   the same against the collision thresholds: latched until recover().
//
// With contact_only (collision.reaction: none) nothing latches, but the collision thresholds
// are still evaluated: a contact event that crosses them for debounce_s counts once as
// "would react" (what a reacting run would have latched and reacted to), so that a run whose
// job is contact still says whether its contacts are collisions. Without contact_only every
// latched collision counts.
//
// Each threshold is raised while the motion makes the model weaker: for joint i by
// accelerating_factor while |ddq_d,i| >= accelerating_rad_s2 (inertia errors), by
// reversal_factor near a velocity reversal, |dq_d,i| < reversal_velocity_rad_s with
// |ddq_d,i| >= a small floor (stiction: the learned Coulomb step is least right there), the
// larger where both hold; for |f| by the larger of the two joints' factors. A joint whose
// model knows the reversal (its hinge terms follow the path, setReversalModelled) is not
// raised there: only the accelerating factor applies to it (issue 28).
// A level counts after debounce_s above its threshold without a break. Detection arms only
// after arm_after_s in which the signal stayed below every contact threshold at start (the
// observer settles; in training, the model converges), and after rearm_after_s of it after
// recover().
//
// configure() validates; everything else is noexcept and allocation-free.
#pragma once

#include <cstdint>
#include <limits>

#include "armd/core/types.hpp"

namespace armd {

struct CollisionLevels {
  Vec2 joint_nm = Vec2(2.0, 2.0);  // per joint [N m]
  double cartesian_n = 5.0;        // |f| at the end effector [N]
};

struct CollisionSettings {
  bool enabled = false;
  CollisionLevels contact{Vec2(1.0, 1.0), 3.0};
  CollisionLevels collision{Vec2(2.0, 2.0), 6.0};
  double accelerating_factor = 2.0;      // thresholds x this while accelerating ...
  double reversal_factor = 2.0;          // ... and x this near a velocity reversal
  double accelerating_rad_s2 = 0.5;      // |ddq_d| from here on: accelerating [rad/s^2]
  double reversal_velocity_rad_s = 0.01; // |dq_d| below this while the joint accelerates: a reversal
  double debounce_s = 0.001;             // above a threshold this long before it counts [s]
  double clear_s = 0.2;                  // a contact clears after this long below [s]
  double arm_after_s = 1.0;              // quiet this long before detection arms [s] ...
  double rearm_after_s = 1.0;            // ... and after recover() (the model is as it was)
  bool contact_only = false;             // every detection is a contact (nothing latches)
};

enum class ContactLevel : std::int32_t { kNone = 0, kContact = 1, kCollision = 2 };
const char* contactLevelName(ContactLevel level);  // "none", "contact", "collision"

// Channels: 0, 1 the joints, 2, 3, 4 the x, y, z axis of the force (the largest component
// of f when |f| crossed).
constexpr int kCollisionChannelJoint1 = 0;
constexpr int kCollisionChannelX = 2;

struct CollisionEvent {
  double t_s = 0.0;
  ContactLevel level = ContactLevel::kNone;
  std::int32_t channel = -1;
  double value = 0.0;   // when the level was crossed: tau_d of the joint (signed) [N m], or |f_d| for an axis [N]
  double peak = 0.0;    // its largest magnitude until the contact cleared [N m or N]
  double threshold = 0.0;  // the threshold that was crossed
};

struct CollisionUpdate {
  ContactLevel level = ContactLevel::kNone;  // now (a collision stays until recover())
  bool new_contact = false;                   // this cycle began a contact event
  bool new_collision = false;                 // this cycle latched a collision
  bool new_would_react = false;               // ... or, with contact_only, would have
};

class CollisionDetector {
 public:
  // False if a threshold is not positive, collision below contact, or a time negative.
  bool configure(const CollisionSettings& settings, double rate_hz);
  void reset() noexcept;  // disarmed, nothing latched

  CollisionUpdate update(double t_s, const Vec2& tau_ext_nm, const Vec3& force_n, const Vec2& dq_desired,
                         const Vec2& ddq_desired) noexcept;

  // Whether joint's model knows its velocity reversals (HingeFriction::followsPath): then
  // reversal_factor does not apply to it. Kept over reset(); false at construction.
  void setReversalModelled(int joint, bool modelled) noexcept { reversal_modelled_[joint] = modelled; }

  // Unlatches a collision and disarms until arm_after_s of quiet. Nothing else re-arms.
  void recover() noexcept;

  bool armed() const { return armed_; }
  ContactLevel level() const { return level_; }
  bool latched() const { return level_ == ContactLevel::kCollision; }
  // The event in progress or the last one (its peak grows until the contact clears).
  const CollisionEvent& event() const { return event_; }
  bool eventOpen() const { return event_open_; }
  // Whether joint i's thresholds are raised (accelerating or near a reversal) now.
  bool raised(int joint) const { return raised_[joint]; }
  // Events that latched, or with contact_only would have latched, a collision since reset(),
  // and when the first did (NaN before).
  int wouldReact() const { return would_react_; }
  double wouldReactFirstS() const { return would_react_first_s_; }

 private:
  // Largest ratio signal / threshold over the channels, and which channel.
  double worstRatio(const CollisionLevels& levels, const Vec2& tau, const Vec3& f, int* channel,
                    double* value, double* threshold) const noexcept;

  CollisionSettings settings_;
  bool reversal_modelled_[kJoints] = {false, false};
  long debounce_cycles_ = 3;
  long clear_cycles_ = 600;
  long arm_cycles_ = 3000;
  long rearm_cycles_ = 3000;
  long needed_quiet_cycles_ = 3000;  // arm_cycles_ or rearm_cycles_
  bool armed_ = false;
  long quiet_cycles_ = 0;
  long contact_run_ = 0;
  long collision_run_ = 0;
  long below_run_ = 0;
  ContactLevel level_ = ContactLevel::kNone;
  bool event_open_ = false;
  CollisionEvent event_;
  bool raised_[kJoints] = {false, false};
  Vec2 factor_ = Vec2::Ones();
  double cartesian_factor_ = 1.0;
  int would_react_ = 0;
  double would_react_first_s_ = std::numeric_limits<double>::quiet_NaN();  // until the first
  // The open event has counted in would_react_.
  bool event_would_react_ = false;
};

}  // namespace armd
