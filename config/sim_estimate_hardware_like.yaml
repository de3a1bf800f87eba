# Force estimation on a hardware-like simulated arm, to see the zero-force problem of the
# thesis's Section 4.4.2 and judge its cures. As config/sim_estimate_dynamic.yaml (train
# 600 s, then track (4-9) under the same pushes), but the simulated arm has
#   - stiction-rich friction of the rig's size: Stribeck, about 8 N m (joint 1) and 5 N m
#     (joint 2) at 0.75 rad/s, static above Coulomb;
#   - a position ripple of the harmonic drives (2 per wave-generator turn);
#   - a 10 % torque-constant error (the motors give 10 % more than the controller thinks);
# and the controller uses the old rig's hinge terms. The threshold and low-velocity
# average are on; tools/estimate_stage_study.sh runs it with and without them.
# Run: armd --config config/sim_estimate_hardware_like.yaml
armd_config: 1
extends: sim/estimation.yaml

run:
  name: sim_estimate_hardware_like
  log_dir: logs/sim_estimate_hardware_like

controller:                         # sim/base.yaml's, with the old rig's hinge terms
  hinge: {enabled: true, gamma: 2000, band_rad_s: [0.002, 0.02]}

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
    - name: to_test_start
      type: move_to
      mode: test
      target_rad: [-0.6, -3.141592653589793]
      settle_s: 2.0
    - name: dynamic_test             # (4-9) about q0 = [-0.6, -pi]; pushes from t = 612 s
      type: sinusoids
      mode: test
      duration_s: 40
      origin_rad: [-0.6, -3.141592653589793]
      joint1: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
      joint2: [{amplitude_rad: 0.4, frequency_hz: 0.05}]

estimator:                          # sim/estimation.yaml's, with the stiction stages on
  # The old rig's answer to stiction: threshold and low-velocity average (SPEC 6 steps 3-4).
  threshold: {enabled: true}
  low_velocity_average: {enabled: true}

sim:
  substeps: 8                       # stiction is stiff: 8 RK4 steps per control period
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # (A-17)
  friction:                         # rig-sized stiction; ripple at 2 x gear cycles per output turn
    joint1: {model: stribeck, coulomb_nm: 5.5, static_nm: 7.0, stribeck_velocity_rad_s: 0.02,
             smoothing_velocity_rad_s: 0.001, viscous_nm_s_rad: 3.3, ripple_nm: 0.3, ripple_cycles_per_rev: 322}
    joint2: {model: stribeck, coulomb_nm: 3.5, static_nm: 4.5, stribeck_velocity_rad_s: 0.02,
             smoothing_velocity_rad_s: 0.001, viscous_nm_s_rad: 2.0, ripple_nm: 0.2, ripple_cycles_per_rev: 320}
  torque_constant_nm_per_a: [0.09405, 0.09405]   # 10 % above the controller's 0.0855
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes:
      - {start_s: 612, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 617, direction: [0, -1, 0], peak_n: 15, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 622, direction: [0, 0, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 627, direction: [-1, 0, 0], peak_n: 10, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 632, direction: [0, 1, 0], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 637, direction: [0, 0, -1], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 642, direction: [1, 1, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
