#include "mujoco/mujoco_arm.hpp"

#include <cmath>
#include <cstdio>

#include "armd/runtime/yaml_reader.hpp"

namespace armd::mujoco {

namespace {

constexpr double kGeometryTolerance = 1e-9;  // [m] or unit-vector components

int requireId(const mjModel* m, int type, const char* name, const char* what, const std::string& path) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw ConfigError(path + ": the model has no " + what + " named '" + name + "'");
  return id;
}

Vec3 vec3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }

std::string show(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.9g, %.9g, %.9g)", v[0], v[1], v[2]);
  return buf;
}

// Mass, centre of mass and inertia about `ref` (world axes) of the bodies for which
// `member(body)` holds, at the current kinematics of d.
template <typename Member>
RigidLink composite(const mjModel* m, const mjData* d, const Vec3& ref, Member member) {
  RigidLink out;
  Vec3 first_moment = Vec3::Zero();
  for (int b = 1; b < m->nbody; ++b) {
    if (!member(b)) continue;
    const double mass = m->body_mass[b];
    const Vec3 p = vec3(d->xipos + 3 * b) - ref;
    Mat33 r;  // body inertial frame -> world
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = d->ximat[9 * b + 3 * i + j];
    const Vec3 principal = vec3(m->body_inertia + 3 * b);
    const Mat33 about_com = r * principal.asDiagonal() * r.transpose();
    out.inertia_kg_m2 += about_com + mass * (p.squaredNorm() * Mat33::Identity() - p * p.transpose());  // parallel axes
    out.mass_kg += mass;
    first_moment += mass * p;
  }
  if (out.mass_kg > 0.0) out.com_m = first_moment / out.mass_kg;
  return out;
}

bool inSubtree(const mjModel* m, int body, int root) {
  for (int b = body; b > 0; b = m->body_parentid[b])
    if (b == root) return true;
  return root == 0;
}

}  // namespace

ModelPtr loadModel(const std::string& path) {
  char error[1024] = "";
  ModelPtr model(mj_loadXML(path.c_str(), nullptr, error, sizeof error));
  if (!model) throw ConfigError(path + ": cannot load the MuJoCo model: " + error);
  return model;
}

ArmLayout describeArm(const mjModel* m, const std::string& path) {
  ArmLayout out;
  const int pitch = requireId(m, mjOBJ_JOINT, "pitch", "joint", path);
  const int roll = requireId(m, mjOBJ_JOINT, "roll", "joint", path);
  if (m->njnt != 2 || m->nv != 2 || m->jnt_type[pitch] != mjJNT_HINGE || m->jnt_type[roll] != mjJNT_HINGE) {
    throw ConfigError(path + ": the arm has exactly two hinge joints, 'pitch' and 'roll'");
  }
  out.pitch_dof = m->jnt_dofadr[pitch];
  out.roll_dof = m->jnt_dofadr[roll];
  if (m->jnt_qposadr[pitch] != out.pitch_dof || m->jnt_qposadr[roll] != out.roll_dof) {
    throw ConfigError(path + ": joint qpos and dof addresses differ");
  }
  const int pitch_body = m->jnt_bodyid[pitch];
  const int roll_body = m->jnt_bodyid[roll];
  if (!inSubtree(m, roll_body, pitch_body) || roll_body == pitch_body) {
    throw ConfigError(path + ": joint 'roll' must be on a body that 'pitch' carries");
  }
  out.tool_site = requireId(m, mjOBJ_SITE, "tool_point", "site", path);
  out.jr3_site = requireId(m, mjOBJ_SITE, "jr3", "site", path);
  out.tool_geom = requireId(m, mjOBJ_GEOM, "tool_tip", "geom", path);
  out.wall_geom = requireId(m, mjOBJ_GEOM, "wall", "geom", path);
  out.tool_body = m->site_bodyid[out.tool_site];
  if (m->geom_bodyid[out.wall_geom] != 0 || m->geom_type[out.wall_geom] != mjGEOM_BOX) {
    throw ConfigError(path + ": geom 'wall' must be a box on the world body");
  }
  out.contact_body = m->geom_bodyid[out.tool_geom];
  if (!inSubtree(m, out.tool_body, roll_body) || !inSubtree(m, m->site_bodyid[out.jr3_site], roll_body) ||
      !inSubtree(m, out.contact_body, roll_body)) {
    throw ConfigError(path + ": sites 'tool_point', 'jr3' and geom 'tool_tip' must move with joint 'roll'");
  }
  const int force = requireId(m, mjOBJ_SENSOR, "jr3_force", "sensor", path);
  const int torque = requireId(m, mjOBJ_SENSOR, "jr3_torque", "sensor", path);
  if (m->sensor_type[force] != mjSENS_FORCE || m->sensor_type[torque] != mjSENS_TORQUE ||
      m->sensor_objid[force] != out.jr3_site || m->sensor_objid[torque] != out.jr3_site) {
    throw ConfigError(path + ": sensors 'jr3_force' / 'jr3_torque' must be force / torque sensors on site 'jr3'");
  }
  out.jr3_force_adr = m->sensor_adr[force];
  out.jr3_torque_adr = m->sensor_adr[torque];

  // The geometry at q = 0 against the frames of (3-1) and (3-7).
  DataPtr data(mj_makeData(m));
  mjData* d = data.get();
  mju_zero(d->qpos, m->nq);
  mj_kinematics(m, d);
  const Vec3 axis1 = vec3(d->xaxis + 3 * pitch), anchor1 = vec3(d->xanchor + 3 * pitch);
  const Vec3 axis2 = vec3(d->xaxis + 3 * roll), anchor2 = vec3(d->xanchor + 3 * roll);
  if ((axis1 - Vec3(0, -1, 0)).norm() > kGeometryTolerance || anchor1.norm() > kGeometryTolerance) {
    throw ConfigError(path + ": joint 'pitch' must turn about -y through the origin at q = 0, is about " +
                      show(axis1) + " through " + show(anchor1));
  }
  if ((axis2 - Vec3(0, 0, 1)).norm() > kGeometryTolerance || std::hypot(anchor2[0], anchor2[1]) > kGeometryTolerance ||
      !(anchor2[2] > 0.0)) {
    throw ConfigError(path + ": joint 'roll' must turn about +z through (0, 0, L1 > 0) at q = 0, is about " +
                      show(axis2) + " through " + show(anchor2));
  }
  out.links.l1_m = anchor2[2];
  const Vec3 tool = vec3(d->site_xpos + 3 * out.tool_site);
  if (std::abs(tool[1]) > kGeometryTolerance || std::abs(tool[2] - out.links.l1_m) > kGeometryTolerance ||
      !(tool[0] > 0.0)) {
    throw ConfigError(path + ": site 'tool_point' must be at (L2 > 0, 0, L1) at q = 0, is at " + show(tool));
  }
  out.links.l2_m = tool[0];
  for (int k = 0; k < 9; ++k) {
    const double identity = (k % 4 == 0) ? 1.0 : 0.0;
    if (std::abs(d->site_xmat[9 * out.jr3_site + k] - identity) > kGeometryTolerance) {
      throw ConfigError(path + ": site 'jr3' must have the world's axes at q = 0 (the sensor frame of (3-7))");
    }
  }
  const Vec3 gravity = vec3(m->opt.gravity);
  if (std::hypot(gravity[0], gravity[1]) > 0.0 || !(gravity[2] < 0.0)) {
    throw ConfigError(path + ": gravity must point along -z, is " + show(gravity));
  }

  // The links as rigid bodies -> (A-17).
  PitchRollBodies& bodies = out.bodies;
  bodies.l1_m = out.links.l1_m;
  bodies.gravity_m_s2 = -gravity[2];
  bodies.link1 = composite(m, d, Vec3::Zero(),
                           [&](int b) { return inSubtree(m, b, pitch_body) && !inSubtree(m, b, roll_body); });
  bodies.link2 = composite(m, d, anchor2, [&](int b) { return inSubtree(m, b, roll_body); });
  const int dofs[kJoints] = {out.pitch_dof, out.roll_dof};
  for (int i = 0; i < kJoints; ++i) {
    bodies.armature_kg_m2[i] = m->dof_armature[dofs[i]];
    out.damping_nm_s_rad[i] = m->dof_damping[dofs[i]];
    out.frictionloss_nm[i] = m->dof_frictionloss[dofs[i]];
  }
  out.parameters = pitchRollParameters(bodies);
  if (out.parameters.outside_family > 1e-9) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.3g", out.parameters.outside_family);
    throw ConfigError(path + ": the arm's link 2 is outside (A-16)'s family (off-plane centre of mass or "
                      "products of inertia; largest term " + buf + "), armd's model cannot represent it");
  }
  return out;
}

}  // namespace armd::mujoco
