#include "mujoco/mujoco_backend.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace armd::mujoco {

namespace {
Vec3 vec3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }

// MuJoCo's default warning handler prints and appends to MUJOCO_LOG.TXT: I/O on the
// control thread. Its warnings are counted in mjData::warning instead, and a diverged
// simulation (which mj_step answers by resetting the state) is a failed write.
void quietWarning(const char* /*message*/) {}

int divergenceCount(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADQACC].number;
}
}  // namespace

Wrench jr3Reading(const FtsSettings& jr3, const Vec3& force_n, const Vec3& moment_nm) noexcept {
  const Vec3 f = force_n + jr3.force_offset_n;
  const Vec3 m = moment_nm + jr3.moment_offset_nm;
  Wrench w;
  w.force_n = jr3.flip_y ? Vec3(f[0], -f[1], f[2]) : f;
  w.moment_nm = jr3.flip_y ? Vec3(m[0], -m[1], m[2]) : m;
  return w;
}

MujocoBackend::MujocoBackend(const MujocoSettings& settings)
    : settings_(settings),
      model_(loadModel(settings.model_path)),
      layout_(describeArm(model_.get(), settings.model_path)),
      sensors_(settings.sensors, settings.initial_q_rad) {
  mjModel* m = model_.get();
  m->opt.integrator = mjINT_RK4;
  m->opt.timestep = 1.0 / (settings.sensors.rate_hz * settings.substeps);
  if (settings.friction_off) {
    for (int i = 0; i < m->nv; ++i) m->dof_damping[i] = m->dof_frictionloss[i] = 0.0;
  }
  // What a run does not use, MuJoCo need not compute (a third of the step's time).
  if (!settings.sensors.fts_enabled) m->opt.disableflags |= mjDSBL_SENSOR;
  m->opt.disableflags |= mjDSBL_CONTACT;  // until the wall is in place (updateWall)
  mju_user_warning = quietWarning;
  data_.reset(mj_makeData(m));
  mjData* d = data_.get();
  d->qpos[layout_.pitch_dof] = settings.initial_q_rad[0];
  d->qpos[layout_.roll_dof] = settings.initial_q_rad[1];

  // The wall: its face through wall.point_m, less the tool sphere's radius, so that the
  // contact's penetration is the tool point's penetration behind the plane.
  const int w = layout_.wall_geom;
  const sim::WallSettings& wall = settings.wall;
  const double tip_radius = m->geom_size[3 * layout_.tool_geom];
  const double half_thickness = m->geom_size[3 * w + 2];
  const Vec3 centre = wall.point_m - (tip_radius + half_thickness) * wall.normal;
  for (int k = 0; k < 3; ++k) m->geom_pos[3 * w + k] = centre[k];
  mju_quatZ2Vec(m->geom_quat + 4 * w, wall.normal.data());
  const Vec2 solref = wallSolref();
  m->geom_solref[mjNREF * w] = solref[0];
  m->geom_solref[mjNREF * w + 1] = solref[1];
  m->geom_contype[w] = m->geom_conaffinity[w] = 1;  // collides with tool_tip once contacts are on

  force_script_.setPushes(settings.pushes);
  force_script_.setProfile(settings.force_profile);
  f_hand_ = force_script_.at(0.0);
  updateWall();
  applyForces(Vec2::Zero());
  mj_forward(m, d);
  updateWall();
}

Vec2 MujocoBackend::wallSolref() const noexcept {
  // MuJoCo's direct solref (-k', -b') with a flat impedance d gives, for a contact of the
  // tool_tip's body, a force (k' r + b' v) / ((1 - d) w) with w the body's translational
  // inverse weight at qpos0 (efc_diagApprox): k' = k (1 - d) w, b' = b (1 - d) w.
  const mjModel* m = model_.get();
  const double d = m->geom_solimp[mjNIMP * layout_.wall_geom + 1];
  const double w = m->body_invweight0[2 * layout_.contact_body];
  return Vec2(-settings_.wall.stiffness_n_m * (1.0 - d) * w, -settings_.wall.damping_ns_m * (1.0 - d) * w);
}

Vec2 MujocoBackend::q() const noexcept {
  return Vec2(data_->qpos[layout_.pitch_dof], data_->qpos[layout_.roll_dof]);
}

Vec2 MujocoBackend::dq() const noexcept {
  return Vec2(data_->qvel[layout_.pitch_dof], data_->qvel[layout_.roll_dof]);
}

Vec3 MujocoBackend::sensorForce() const noexcept {
  // The MJCF force sensor reports what the parent (the JR3) exerts on the tool; the JR3
  // reads the opposite, what the tool exerts on it.
  return -vec3(data_->sensordata + layout_.jr3_force_adr);
}

Vec3 MujocoBackend::sensorMoment() const noexcept { return -vec3(data_->sensordata + layout_.jr3_torque_adr); }

double MujocoBackend::wallPenetration() const noexcept {
  const sim::WallSettings& w = settings_.wall;
  return -w.normal.dot(vec3(data_->site_xpos + 3 * layout_.tool_site) - w.point_m);
}

void MujocoBackend::applyForces(const Vec2& torque) noexcept {
  mjData* d = data_.get();
  d->qfrc_applied[layout_.pitch_dof] = torque[0];
  d->qfrc_applied[layout_.roll_dof] = torque[1];
  // The hand's force at the tool point, as a force and moment at the tool body's COM.
  const int b = layout_.tool_body;
  const Vec3 arm = vec3(d->site_xpos + 3 * layout_.tool_site) - vec3(d->xipos + 3 * b);
  const Vec3 moment = arm.cross(f_hand_);
  for (int k = 0; k < 3; ++k) {
    d->xfrc_applied[6 * b + k] = f_hand_[k];
    d->xfrc_applied[6 * b + 3 + k] = moment[k];
  }
}

void MujocoBackend::updateWall() noexcept {
  mjModel* m = model_.get();
  const mjData* d = data_.get();
  const sim::WallSettings& w = settings_.wall;
  const bool active = w.enabled && time_s_ >= w.active_from_s;
  if (active != wall_active_) {
    wall_active_ = active;
    if (active) m->opt.disableflags &= ~mjDSBL_CONTACT;
    else m->opt.disableflags |= mjDSBL_CONTACT;
  }
  wall_force_.setZero();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const bool tool_second = c.geom2 == layout_.tool_geom && c.geom1 == layout_.wall_geom;
    const bool tool_first = c.geom1 == layout_.tool_geom && c.geom2 == layout_.wall_geom;
    if (!tool_first && !tool_second) continue;
    mjtNum f[6];
    mj_contactForce(m, d, i, f);
    // The normal points from geom1 to geom2 and the contact pushes geom2 along it.
    wall_force_ += (tool_second ? 1.0 : -1.0) * f[0] * vec3(c.frame);
  }
}

HalResult MujocoBackend::read(RawInputs& in) noexcept {
  // A stalled read: the arm moves on under the held command (sim/sensor_path.hpp).
  for (long k = sensors_.blockIfDue(sim::SimFault::Kind::kStall, time_s_); k > 0; --k) advance(last_volts_);
  Wrench ideal;
  if (settings_.sensors.fts_enabled) ideal = jr3Reading(settings_.sensors.fts_truth, sensorForce(), sensorMoment());
  return sensors_.read(in, q(), ideal, time_s_);
}

HalResult MujocoBackend::rereadCounter(int joint, std::uint32_t& raw) noexcept {
  return sensors_.rereadCounter(joint, raw, q());
}

void MujocoBackend::advance(const Vec2& volts) noexcept {
  const double dt = 1.0 / settings_.sensors.rate_hz;
  const Vec2 torque = sensors_.commandToTorque(volts, dt);
  mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int k = 0; k < settings_.substeps; ++k) {
    applyForces(torque);
    mj_step(m, d);
  }
  time_s_ += dt;
  f_hand_ = force_script_.at(time_s_);
  updateWall();  // may switch the wall on for the next period
  applyForces(torque);  // the torque is held until the next write
  if (settings_.sensors.fts_enabled || wall_active_) {
    mj_forward(m, d);  // JR3, contacts and wall force at the new state (mj_step's are the old one's)
    updateWall();
  }
}

HalResult MujocoBackend::write(const Vec2& volts) noexcept {
  const HalResult fault = sensors_.checkWrite(time_s_);
  if (!fault.ok) return fault;
  for (long k = sensors_.blockIfDue(sim::SimFault::Kind::kOverrun, time_s_); k > 0; --k) advance(last_volts_);
  last_volts_ = volts;
  advance(volts);
  if (divergenceCount(data_.get()) > 0) {
    return HalResult::failure(5, "mujoco: the simulation diverged (bad qpos/qvel/qacc), MuJoCo reset its state");
  }
  return HalResult::success();
}

void MujocoBackend::writeZero() noexcept {
  // Only records the command: the caller's cycle has ended, the arm is not advanced.
  last_volts_.setZero();
  sensors_.clearCommand();
}

}  // namespace armd::mujoco
