#include "armd/core/fts_processing.hpp"

#include <cmath>

namespace armd {

namespace {
Vec3 flipY(const Vec3& v, bool flip) { return flip ? Vec3(v[0], -v[1], v[2]) : v; }
}  // namespace

Mat33 sensorToWorld(const JointAngles& q) {
  const double s1 = q.s1, c1 = q.c1, s2 = q.s2, c2 = q.c2;
  Mat33 r;  // (3-7)
  r << c1 * c2, -c1 * s2, -s1,  //
      s2, c2, 0.0,              //
      s1 * c2, -s1 * s2, c1;
  return r;
}

FtsForces processFts(const FtsSettings& s, const Wrench& raw, const JointAngles& q, const Mat32& jacobian) noexcept {
  const Mat33 r = sensorToWorld(q);
  FtsForces out;
  out.world_n = r * (flipY(raw.force_n, s.flip_y) - s.force_offset_n);
  out.world_n[2] += s.end_effector_weight_n;
  out.world_moment_nm = r * (flipY(raw.moment_nm, s.flip_y) - s.moment_offset_nm);
  out.projected_n = projectOntoJointSpace(jacobian, out.world_n, s.pinv_min_singular_m, s.pinv_damping_m);  // (3-6)
  for (int k = 0; k < 3; ++k)
    if (std::abs(out.projected_n[k]) < s.threshold_n) out.projected_n[k] = 0.0;
  return out;
}

Wrench simulatedFtsReading(const FtsSettings& s, const Vec3& f_contact, const Vec2& q) noexcept {
  // The tool presses on the sensor with the contact force plus its own weight.
  const Vec3 on_sensor_world = f_contact - Vec3(0.0, 0.0, s.end_effector_weight_n);
  Wrench w;
  w.force_n = flipY(sensorToWorld(q).transpose() * on_sensor_world + s.force_offset_n, s.flip_y);
  w.moment_nm = flipY(s.moment_offset_nm, s.flip_y);
  return w;
}

}  // namespace armd
