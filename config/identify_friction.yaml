# The rig: the friction experiment that comes before training (issue 28, docs/friction.md,
# docs/rig.md section 4). It runs the training controller (train gains, learning on) over:
#   1. the training trajectory (4-4) for 120 s: the static curve over the lattice's range;
#   2. slow sweeps (joint 1 0.5 rad at 0.01 Hz, joint 2 0.4 rad at 0.012 Hz; at most 0.031 /
#      0.030 rad/s): the Stribeck region, each velocity twice per direction;
#   3. small reversals (0.5 mrad at 0.5 Hz, a few presliding distances of a harmonic drive):
#      presliding, where a direction state of the path differs from a velocity step;
#   4. jr3_pushes: (4-9) with the training gains for four 20 s periods, the operator pushing
#      the tool by hand (10-30 N, about 2 s each, in the middle of a swing, in periods 2
#      and 4 only: periods 1 and 3 are the free-motion baseline); the JR3 measures them and
#      armd identify fits each joint's torque-constant ratio (docs/friction.md);
# logged at 1 kHz, which armd identify needs (docs/identify.md). Then
#   armd identify logs/identify_friction --presliding
# fits each joint's presliding distance and the torque scale and writes
# logs/identify_friction/friction.yaml, which the training composes:
#   armd --config config/train.yaml --config logs/identify_friction/friction.yaml
# No model is saved from this run. On the rig-like simulated arm, as CI runs it (the pushes
# of config/experiments/identify_pushes.yaml stand in for the operator's hand):
#   armd --config config/identify_friction.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/identify_pushes.yaml --log-dir runs/idf
armd_config: 1
extends: train.yaml

run:
  name: identify_friction
  log_dir: logs/identify_friction
  control_log_rate_hz: 1000

params:
  save_on_stop: false

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    - name: range                    # (4-4) for 120 s: the static curve up to about 0.75 rad/s
      type: sinusoids
      mode: train
      duration_s: 120
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.8, frequency_hz: 0.1}, {amplitude_rad: 0.2, frequency_hz: 0.4}]
      joint2: [{amplitude_rad: 0.5, frequency_hz: 0.25}]
    - name: to_sweep_start
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 1.0
    - name: slow_sweeps              # the Stribeck region, one period each
      type: sinusoids
      mode: train
      duration_s: 500
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.5, frequency_hz: 0.01}]
      joint2: [{amplitude_rad: 0.4, frequency_hz: 0.012}]
    - name: to_reversals
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 1.0
    - name: small_reversals          # presliding: 0.5 mrad about rest
      type: sinusoids
      mode: train
      duration_s: 20
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.0005, frequency_hz: 0.5}]
      joint2: [{amplitude_rad: 0.0005, frequency_hz: 0.5}]
    - name: to_pushes
      type: move_to
      mode: train
      target_rad: [-0.6, -3.141592653589793]
      settle_s: 1.0
    # The torque scale against the JR3 (issue 28 item 6): (4-9), four periods, the training
    # gains (with the test gains joint 1 stick-slips: its command swings by +-50 N m at
    # 0.13 rad/s, and the fitted ratio was 20 % off on the rig-like plant). It adapts while
    # no push acts: the JR3 freezes the adaptation for each push (collision.adaptation_gate)
    # and armd identify leaves the phase out of the dynamics fit.
    - name: jr3_pushes
      type: sinusoids
      mode: train
      duration_s: 80
      origin_rad: [-0.6, -3.141592653589793]
      joint1: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
      joint2: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
    - name: settle
      type: hold
      mode: test
      duration_s: 2

# The pushes are expected: the reflex does not react (detection still reports them); the
# tracking-error and drive limits still stop the arm.
collision:
  reaction: none

# The calibration regresses on the JR3's whole force: no component is set to 0.
fts:
  threshold_n: 0
