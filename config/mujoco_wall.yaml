# Compliance against a wall (thesis Section 5.1) on the MuJoCo plant: as config/sim_wall.yaml
# -- train 600 s, move clear of the wall (the plane y = +0.02 m, in place from 611 s), then
# command q = [0, -pi], 2 cm beyond it, with the sensor-based admittance loop on (m = 100 kg,
# c = 2000 N s/m, k = 200 N/m), settling at about k x 2 cm = 4 N -- but the wall is a MuJoCo
# contact between the box geom `wall` and the tool's sphere, 5e4 N/m and 100 N s/m through
# solref (docs/mujoco.md), and the JR3 is the model's force sensor.
# Run: armd --config config/mujoco_wall.yaml
armd_config: 1
extends: [sim/mujoco.yaml, sim/estimation.yaml]

run:
  name: mujoco_wall
  log_dir: logs/mujoco_wall

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    # (4-4) about q0 = [-1.1, -pi]. Joint 1's amplitudes are (4-4)'s 0.8 and 0.2 times
    # 0.98: its peak velocity is then 0.950 rad/s, just inside RBF node 10 (10/10.5 =
    # 0.952 rad/s). The unscaled (4-4) peaks at 0.969 rad/s, barely touching node 11, whose
    # coefficient then sees hat weights below 0.18, stays under-trained and drags node 10
    # with it: 8.3 % friction error at the edge instead of 3 %. The excitation measure of
    # the two is the same to two digits (docs/training.md).
    - name: train
      type: sinusoids
      mode: train
      duration_s: 600
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.784, frequency_hz: 0.1}, {amplitude_rad: 0.196, frequency_hz: 0.4}]
      joint2: [{amplitude_rad: 0.5, frequency_hz: 0.25}]
    - name: clear_of_wall            # end effector at y = +0.077 m, 5.7 cm in front of the wall
      type: move_to
      mode: train
      target_rad: [0.0, -3.441592653589793]
      settle_s: 2.0
    - name: into_wall                # nominal target q = [0, -pi]: y = 0, 2 cm beyond the surface
      type: move_to
      mode: test
      accel_rad_s2: 0.05
      target_rad: [0.0, -3.141592653589793]
      settle_s: 1.0
    - name: against_wall
      type: hold
      mode: test
      duration_s: 60

fts:                                # SPEC 7: the simulated JR3 is read and processed too
  threshold_n: 1.0                # the thesis's 4 N would hide the 4 N contact force itself

compliance:                         # Chapter 5, (5-1)-(5-8); active only outside training
  enabled: true
  source: sensor
  mass_kg: [100, 100, 100]
  damping_ns_m: [2000, 2000, 2000]
  stiffness_n_m: [200, 200, 200]   # settles at k x 2 cm = 4 N against the wall
  max_deflection_m: 0.2
  max_speed_m_s: 0.1
  max_joint_speed_rad_s: 0.5
  force_deadband_n: 0
  ramp_s: 0.5
  soft_limit_margin_rad: 0.05

sim:                                # the sensor path is sim/base.yaml's
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes: []
  wall:                             # the plane y = +0.02 m, free space at y > 0.02
    enabled: true
    active_from_s: 611.0            # put in place once the arm is clear of it (after training)
    point_m: [0.0, 0.02, 0.0]
    normal: [0.0, 1.0, 0.0]
    stiffness_n_m: 50000
    damping_ns_m: 100
