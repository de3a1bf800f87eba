# MuJoCo training: sim_train.yaml's 600 s on the thesis's hardware trajectory (4-4), same
# gains, RBF lattice and sensor path, with the plant stepped by MuJoCo from
# config/mujoco/pitch_roll.xml (docs/mujoco.md) instead of (A-16). a_true in summary.json
# is the model's (A-17) vector; friction is the model's damping + frictionloss.
# Run: armd --config config/mujoco_train.yaml
armd_config: 1
extends: sim/mujoco.yaml

run:
  name: mujoco_train
  log_dir: logs/mujoco_train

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
