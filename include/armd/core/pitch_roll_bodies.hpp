// The parameter vector a of from the rigid bodies of a pitch-roll arm: what maps a
// rigid-body model (e.g. an MJCF file) onto armd's model, so a plant armd did not write
// can be scored against its own truth.
//
// Geometry (the frames of (3-1)/(3-7) at q = 0, world z up, gravity g along -z):
//   joint 1 about -y through the origin; joint 2 about z through O2 = (0, 0, L1).
//   link 1 = everything joint 1 turns but joint 2 does not; link 2 = what joint 2 turns.
// Each link is given as its mass m, centre of mass c and inertia tensor I about its
// reference point, world axes at q = 0: link 1 about the origin, link 2 about O2.
// Kinetic and potential energy of the two bodies, written in the form of, give
//   a1 = N1^2 Im + I1_yy + m L1^2 + 2 m L1 c_z + I_xx      a2 = I_yy - I_xx
//   a3 = N2^2 Im + I_zz                                    a4 = m L1 c_x - I_xz
//   a5 = -2 a2,  a6 = a4,  a7 = a2                          (C q' of)
//   a8 = -g (m1 c1_z + m (L1 + c_z))                        a9 = g m c_x
// (I_xz is the tensor entry, minus the product of inertia.) A body outside that family --
// link 2 with c_y, I_xy or I_yz not zero, link 1 with c1_x not zero -- has dynamics
// cannot express; pitchRollParameters reports by how much.
#pragma once

#include "armd/core/types.hpp"

namespace armd {

struct RigidLink {
  double mass_kg = 0.0;
  Vec3 com_m = Vec3::Zero();      // relative to the link's reference point
  Mat33 inertia_kg_m2 = Mat33::Zero();  // about the reference point, world axes at q = 0
};

struct PitchRollBodies {
  RigidLink link1;                  // reference point: the origin
  RigidLink link2;                  // reference point: O2
  double l1_m = 0.194;              // distance of O2 from joint 1 along joint 2's axis [m]
  double gravity_m_s2 = 9.8;
  double armature_kg_m2[kJoints] = {0.0, 0.0};  // reflected rotor inertia N^2 I_m
};

struct PitchRollParameters {
  Vec9 a = Vec9::Zero();
  // The largest term cannot express, as a torque [N m] at unit speed/acceleration
  // and gravity: |m2 g c_y|, |I_xy|, |I_yz|, |m1 g c1_x|, |m2 L1 c_y|. 0 for an arm.
  double outside_family = 0.0;
};

PitchRollParameters pitchRollParameters(const PitchRollBodies& bodies) noexcept;

}  // namespace armd
