#include "armd/core/pitch_roll_bodies.hpp"

#include <algorithm>
#include <cmath>

namespace armd {

PitchRollParameters pitchRollParameters(const PitchRollBodies& b) noexcept {
  const RigidLink& l1 = b.link1;
  const RigidLink& l2 = b.link2;
  const double m = l2.mass_kg, L1 = b.l1_m, g = b.gravity_m_s2;
  const Vec3& c = l2.com_m;
  const Mat33& I = l2.inertia_kg_m2;
  PitchRollParameters out;
  Vec9& a = out.a;  // the mapping of pitch_roll_bodies.hpp, term by term onto (A-16)/(A-17)
  a[0] = b.armature_kg_m2[0] + l1.inertia_kg_m2(1, 1) + m * L1 * L1 + 2.0 * m * L1 * c[2] + I(0, 0);
  a[1] = I(1, 1) - I(0, 0);
  a[2] = b.armature_kg_m2[1] + I(2, 2);
  a[3] = m * L1 * c[0] - I(0, 2);
  a[4] = -2.0 * a[1];
  a[5] = a[3];
  a[6] = a[1];
  a[7] = -g * (l1.mass_kg * l1.com_m[2] + m * (L1 + c[2]));
  a[8] = g * m * c[0];
  out.outside_family = std::max({std::abs(m * g * c[1]), std::abs(I(0, 1)), std::abs(I(1, 2)),
                                 std::abs(l1.mass_kg * g * l1.com_m[0]), std::abs(m * L1 * c[1])});
  return out;
}

}  // namespace armd
