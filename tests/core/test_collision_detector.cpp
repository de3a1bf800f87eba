// The two-level collision detector (issue 19) on synthetic signals: no I/O, no plant.
#include <gtest/gtest.h>

#include <cmath>

#include "armd/core/collision_detector.hpp"

namespace armd {
namespace {

constexpr double kRate = 3000.0;

CollisionSettings settings() {
  CollisionSettings s;
  s.enabled = true;
  s.contact = {Vec2(1.0, 1.0), 3.0};
  s.collision = {Vec2(2.0, 2.0), 6.0};
  s.accelerating_factor = 2.0;
  s.reversal_factor = 3.0;
  s.accelerating_rad_s2 = 0.5;
  s.reversal_velocity_rad_s = 0.01;
  s.debounce_s = 1.0 / kRate * 3;  // 3 cycles
  s.clear_s = 0.1;
  s.arm_after_s = 0.5;
  s.rearm_after_s = 0.5;
  return s;
}

struct DetectorRun {
  CollisionDetector d;
  double t = 0.0;
  explicit DetectorRun(const CollisionSettings& s) { EXPECT_TRUE(d.configure(s, kRate)); }
  CollisionUpdate step(const Vec2& tau, const Vec3& f = Vec3::Zero(), const Vec2& dq_d = Vec2(0.1, 0.1),
                       const Vec2& ddq_d = Vec2::Zero()) {
    t += 1.0 / kRate;
    return d.update(t, tau, f, dq_d, ddq_d);
  }
  int steps(int n, const Vec2& tau, const Vec3& f = Vec3::Zero(), const Vec2& dq_d = Vec2(0.1, 0.1),
            const Vec2& ddq_d = Vec2::Zero(), int* contacts = nullptr, int* collisions = nullptr) {
    int first_collision = -1;
    for (int k = 0; k < n; ++k) {
      const CollisionUpdate u = step(tau, f, dq_d, ddq_d);
      if (contacts && u.new_contact) ++*contacts;
      if (collisions && u.new_collision) ++*collisions;
      if (u.new_collision && first_collision < 0) first_collision = k;
    }
    return first_collision;
  }
};

TEST(CollisionDetector, ArmsOnlyAfterQuietAndDetectsNothingBefore) {
  DetectorRun r(settings());
  int contacts = 0, collisions = 0;
  r.steps(3000, Vec2(5.0, 0.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_FALSE(r.d.armed());  // never 0.5 s below the contact thresholds
  EXPECT_EQ(contacts + collisions, 0);
  r.steps(1499, Vec2::Zero());
  EXPECT_FALSE(r.d.armed());
  r.steps(1, Vec2::Zero());
  EXPECT_TRUE(r.d.armed());  // 1500 quiet cycles = 0.5 s
}

TEST(CollisionDetector, ContactClearsItselfCollisionLatchesUntilRecover) {
  DetectorRun r(settings());
  r.steps(1500, Vec2::Zero());
  ASSERT_TRUE(r.d.armed());
  int contacts = 0, collisions = 0;
  // 1.5 N m on joint 2: a contact, debounced by 3 cycles.
  r.steps(2, Vec2(0.0, 1.5), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_EQ(contacts, 0);
  r.steps(1, Vec2(0.0, 1.5), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_EQ(contacts, 1);
  EXPECT_EQ(r.d.level(), ContactLevel::kContact);
  EXPECT_EQ(r.d.event().channel, 1);
  r.steps(300, Vec2(0.0, 1.8));
  EXPECT_DOUBLE_EQ(r.d.event().peak, 1.8);
  r.steps(299, Vec2::Zero());
  EXPECT_EQ(r.d.level(), ContactLevel::kContact);  // clears after clear_s = 300 cycles
  r.steps(1, Vec2::Zero());
  EXPECT_EQ(r.d.level(), ContactLevel::kNone);
  // Through the force: |f| = 6.5 N > 6 N, the largest component is y.
  const int at = r.steps(10, Vec2::Zero(), Vec3(1.0, -6.0, 2.3), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_EQ(at, 2);
  EXPECT_EQ(collisions, 1);
  EXPECT_EQ(r.d.event().channel, kCollisionChannelX + 1);
  // The value is what the threshold applies to, |f| (issue 31; it was the signed y component).
  EXPECT_DOUBLE_EQ(r.d.event().value, Vec3(1.0, -6.0, 2.3).norm());
  EXPECT_GE(r.d.event().value, r.d.event().threshold);
  EXPECT_TRUE(r.d.latched());
  r.steps(3000, Vec2::Zero(), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_TRUE(r.d.latched());  // nothing re-arms by itself
  r.d.recover();
  EXPECT_FALSE(r.d.latched());
  EXPECT_FALSE(r.d.armed());   // quiet first
  r.steps(1500, Vec2::Zero());
  EXPECT_TRUE(r.d.armed());
  EXPECT_EQ(r.steps(10, Vec2(2.5, 0.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions), 2);
  EXPECT_EQ(collisions, 2);
}

TEST(CollisionDetector, ASpikeShorterThanTheDebounceIsIgnored) {
  DetectorRun r(settings());
  r.steps(1500, Vec2::Zero());
  int contacts = 0, collisions = 0;
  for (int k = 0; k < 100; ++k) {
    r.steps(2, Vec2(10.0, 10.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
    r.steps(1, Vec2::Zero());
  }
  EXPECT_EQ(contacts + collisions, 0);
}

TEST(CollisionDetector, ThresholdsRiseWhileAcceleratingAndNearAReversal) {
  DetectorRun r(settings());
  r.steps(1500, Vec2::Zero());
  int contacts = 0, collisions = 0;
  // 3.5 N m: a collision nominally (2), below 2 x 2 while joint 1 accelerates ...
  r.steps(100, Vec2(3.5, 0.0), Vec3::Zero(), Vec2(0.5, 0.1), Vec2(1.0, 0.0), &contacts, &collisions);
  EXPECT_TRUE(r.d.raised(0));
  EXPECT_FALSE(r.d.raised(1));
  EXPECT_EQ(collisions, 0);
  EXPECT_EQ(contacts, 1);  // contact at 2 x 1
  // ... and below 3 x 2 through a reversal (|dq_d| < 0.01 rad/s, passing through).
  r.steps(100, Vec2(5.5, 0.0), Vec3::Zero(), Vec2(0.005, 0.1), Vec2(0.04, 0.0), &contacts, &collisions);
  EXPECT_EQ(collisions, 0);
  // Resting (no acceleration) is not a reversal: the nominal threshold holds.
  EXPECT_GE(r.steps(10, Vec2(2.5, 0.0), Vec3::Zero(), Vec2::Zero(), Vec2::Zero(), &contacts, &collisions), 0);
  EXPECT_FALSE(r.d.raised(0));
  EXPECT_EQ(collisions, 1);
}

// A joint whose model knows its reversals (issue 28: hinge terms that follow the path) keeps
// the nominal threshold through a reversal; the accelerating factor still applies to it.
TEST(CollisionDetector, AJointWhoseModelKnowsTheReversalIsNotRaisedThere) {
  DetectorRun r(settings());
  r.d.setReversalModelled(0, true);
  r.steps(1500, Vec2::Zero());
  int contacts = 0, collisions = 0;
  // Joint 2 through a reversal is raised; joint 1 through one is not: 2.5 N m collides.
  r.steps(10, Vec2(0.0, 0.0), Vec3::Zero(), Vec2(0.005, 0.005), Vec2(0.04, 0.04));
  EXPECT_FALSE(r.d.raised(0));
  EXPECT_TRUE(r.d.raised(1));
  EXPECT_GE(r.steps(10, Vec2(2.5, 0.0), Vec3::Zero(), Vec2(0.005, 0.005), Vec2(0.04, 0.04), &contacts, &collisions), 0);
  EXPECT_EQ(collisions, 1);
  // |f| takes the larger factor of the two joints: joint 2's reversal still raises it (3 x 6).
  r.d.recover();
  r.steps(1500, Vec2::Zero());
  collisions = 0;
  r.steps(100, Vec2::Zero(), Vec3(0.0, 15.0, 0.0), Vec2(0.005, 0.005), Vec2(0.04, 0.04), &contacts, &collisions);
  EXPECT_EQ(collisions, 0);
  // Accelerating, joint 1 is raised as before (2 x 2 > 3.5 N m).
  r.steps(100, Vec2(3.5, 0.0), Vec3::Zero(), Vec2(0.5, 0.1), Vec2(1.0, 0.0), &contacts, &collisions);
  EXPECT_TRUE(r.d.raised(0));
  EXPECT_EQ(collisions, 0);
}

TEST(CollisionDetector, ContactOnlyNeverLatches) {
  CollisionSettings s = settings();
  s.contact_only = true;
  DetectorRun r(s);
  r.steps(1500, Vec2::Zero());
  int contacts = 0, collisions = 0;
  r.steps(100, Vec2(50.0, 0.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  r.steps(400, Vec2::Zero());
  EXPECT_EQ(collisions, 0);
  EXPECT_EQ(contacts, 1);
  EXPECT_EQ(r.d.level(), ContactLevel::kNone);
}

// Contact only: the collision thresholds are still evaluated, and a contact event that
// crosses them (debounced) counts once as "would react"; one that stays below does not.
TEST(CollisionDetector, ContactOnlyCountsTheContactsThatWouldHaveReacted) {
  CollisionSettings s = settings();
  s.contact_only = true;
  DetectorRun r(s);
  r.steps(1500, Vec2::Zero());
  EXPECT_EQ(r.d.wouldReact(), 0);
  EXPECT_TRUE(std::isnan(r.d.wouldReactFirstS()));
  r.steps(100, Vec2(0.0, 1.5));  // a contact (1 N m), below the collision threshold (2 N m)
  r.steps(400, Vec2::Zero());
  EXPECT_EQ(r.d.wouldReact(), 0);
  // Above 2 N m for two cycles (under the 3-cycle debounce), then a third: counts once,
  // however long it stays; the level stays a contact.
  r.steps(5, Vec2(1.5, 0.0));
  r.steps(2, Vec2(2.5, 0.0));
  r.steps(1, Vec2(1.5, 0.0));
  EXPECT_EQ(r.d.wouldReact(), 0);
  const double t0 = r.t;
  EXPECT_FALSE(r.step(Vec2(2.5, 0.0)).new_would_react);
  EXPECT_FALSE(r.step(Vec2(2.5, 0.0)).new_would_react);
  EXPECT_TRUE(r.step(Vec2(2.5, 0.0)).new_would_react);
  EXPECT_DOUBLE_EQ(r.d.wouldReactFirstS(), t0 + 3.0 / kRate);
  r.steps(300, Vec2(2.5, 0.0));
  r.steps(50, Vec2(1.5, 0.0));
  r.steps(300, Vec2(2.5, 0.0));  // the same contact event
  EXPECT_EQ(r.d.wouldReact(), 1);
  EXPECT_EQ(r.d.level(), ContactLevel::kContact);
  EXPECT_FALSE(r.d.latched());
  // Cleared, the next contact past the collision thresholds counts again (nothing latched);
  // the first time stays.
  r.steps(400, Vec2::Zero());
  r.steps(10, Vec2::Zero(), Vec3(0.0, 0.0, 7.0));
  EXPECT_EQ(r.d.wouldReact(), 2);
  EXPECT_DOUBLE_EQ(r.d.wouldReactFirstS(), t0 + 3.0 / kRate);
  // Raised thresholds apply as they would to a reaction: 5.5 N m through a reversal is
  // below 3 x 2 N m.
  r.steps(400, Vec2::Zero());
  r.steps(100, Vec2(5.5, 0.0), Vec3::Zero(), Vec2(0.005, 0.1), Vec2(0.04, 0.0));
  EXPECT_EQ(r.d.wouldReact(), 2);
}

// With reactions, every latched collision is one that reacted.
TEST(CollisionDetector, WouldReactIsTheCollisionsWhenReacting) {
  DetectorRun r(settings());
  r.steps(1500, Vec2::Zero());
  int contacts = 0, collisions = 0;
  r.steps(100, Vec2(2.5, 0.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_EQ(collisions, 1);
  EXPECT_EQ(r.d.wouldReact(), 1);
  r.steps(400, Vec2::Zero());
  r.steps(100, Vec2(2.5, 0.0));  // latched: nothing new until recover
  EXPECT_EQ(r.d.wouldReact(), 1);
  r.d.recover();
  r.steps(1500, Vec2::Zero());
  r.steps(100, Vec2(2.5, 0.0), Vec3::Zero(), Vec2(0.1, 0.1), Vec2::Zero(), &contacts, &collisions);
  EXPECT_EQ(collisions, 2);
  EXPECT_EQ(r.d.wouldReact(), 2);
}

TEST(CollisionDetector, RejectsThresholdsThatCannotWork) {
  CollisionDetector d;
  CollisionSettings s = settings();
  s.collision.cartesian_n = 2.0;  // below the contact level
  EXPECT_FALSE(d.configure(s, kRate));
  s = settings();
  s.contact.joint_nm[1] = 0.0;
  EXPECT_FALSE(d.configure(s, kRate));
  s = settings();
  s.reversal_factor = 0.5;
  EXPECT_FALSE(d.configure(s, kRate));
}

}  // namespace
}  // namespace armd
