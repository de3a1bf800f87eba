# Force estimation, stationary test (thesis Section 4.3.1) on the MuJoCo plant: as
# config/sim_estimate_stationary.yaml -- train 600 s, hold q = [0, -pi] with the test gains,
# the same seven pushes of 10-30 N in all three world axes, the simulated JR3 -- with the arm
# stepped by MuJoCo from config/mujoco/pitch_roll.xml (docs/mujoco.md). The pushes act
# through xfrc_applied at the tool point; the JR3 is the model's force sensor at its mount.
# Pushes (start_s in run time; the hold starts at 609.1 s, see --check):
#   612 s +x 20 N, 617 s -y 15 N, 622 s +z 30 N, 627 s -x 10 N, 632 s +y 25 N,
#   637 s -z 20 N, 642 s (1,1,1)/sqrt(3) 30 N; each 0.3 s up, 2 s hold, 0.3 s down.
# Run: armd --config config/mujoco_estimate_stationary.yaml
armd_config: 1
extends: [sim/mujoco.yaml, sim/estimation.yaml]

run:
  name: mujoco_estimate_stationary
  log_dir: logs/mujoco_estimate_stationary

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
    - name: to_test_pose
      type: move_to
      mode: test
      target_rad: [0.0, -3.141592653589793]
      settle_s: 2.0
    - name: stationary_test          # hold q = [0, -pi] (Section 4.3); pushes from t = 612 s
      type: hold
      mode: test
      duration_s: 45

sim:                                # the sensor path is sim/base.yaml's
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes:
      - {start_s: 612, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 617, direction: [0, -1, 0], peak_n: 15, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 622, direction: [0, 0, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 627, direction: [-1, 0, 0], peak_n: 10, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 632, direction: [0, 1, 0], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 637, direction: [0, 0, -1], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 642, direction: [1, 1, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
