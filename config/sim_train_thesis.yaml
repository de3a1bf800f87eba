# The thesis's simulated training trajectory (4-1), kept to show its poor excitation:
# both joints swing -2.2 cos(2 pi 0.1 t) + 2.2 about q0 = [-1.1, -pi], in phase, so
# a1 q1'' and a8 sin q1 are nearly collinear; armd flags it at start and in --check.
# Otherwise identical to config/sim_train.yaml. Joint 1 swings to 3.3 rad, so the rig's
# 75 degree soft limit is lifted here, as in the thesis's simulation.
# Run: armd --config config/sim_train_thesis.yaml
armd_config: 1
extends: sim/base.yaml

run:
  name: sim_train_thesis
  log_dir: logs/sim_train_thesis

arm:                                # base.yaml's arm, joint 1's soft limit lifted from 75 deg
  soft_limit_rad: [4.0, 15.707963267948966]   # (4-1) reaches 3.3 rad

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    - name: train
      type: sinusoids               # (4-1)
      mode: train
      duration_s: 600
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 2.2, frequency_hz: 0.1}]
      joint2: [{amplitude_rad: 2.2, frequency_hz: 0.1}]
    - name: settle
      type: hold
      mode: test
      duration_s: 2

sim:
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # (A-17)
  friction:                         # (3-8) on both joints
    joint1: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
    joint2: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
