# Default simulated training: 600 s on the thesis's hardware trajectory (4-4), joint 1's
# amplitudes scaled by 0.98 (see below), with the simulation gains and RBF lattice of
# Table A.3, plant (A-17) + smooth friction (3-8), encoder quantisation on.
# Run: armd --config config/sim_train.yaml
armd_config: 1
extends: sim/base.yaml

run:
  name: sim_train
  log_dir: logs/sim_train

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
    - name: settle
      type: hold
      mode: test
      duration_s: 2

collision:                          # issue 19 (docs/config.md, "Collisions"); the thresholds of sim_collision.yaml
  enabled: true
  contact_threshold: {joint_nm: [0.4, 0.4], cartesian_n: 2.5}
  collision_threshold: {joint_nm: [0.5, 0.5], cartesian_n: 3.0}
  raised: {accelerating_factor: 1.5, reversal_factor: 1.0, accelerating_rad_s2: 0.5, reversal_velocity_rad_s: 0.01}
  debounce_s: 0.001
  clear_s: 0.2
  arm_after_s: 30.0                 # quiet this long first: early in training the model is not yet learned
  reaction: stop
  retreat: {distance_rad: 0.05, accel_rad_s2: 0.5}
  comply: {damping_nm_s_rad: 5.0}
  adaptation_gate: {source: estimate, holdoff_s: 1.0, sensor_n: 3.0}

sim:
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # (A-17)
  friction:                         # (3-8) on both joints
    joint1: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
    joint2: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
