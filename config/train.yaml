# The rig: train the model on the real arm (NI PCI-6025E + JR3), thesis Section 4.1/4.2.2.
# Hardware gains and lattice (Table A.2, A.5), hinge terms as a learned Coulomb step, the
# hardware trajectory (4-4) for 600 s, then the frozen model validated: it predicts the
# command torque along (4-9) and along a second trajectory not used in training
# (summary.json validation), on the SCHED_FIFO thread. Start with the arm still at
# arm.home_position_rad (the counters are zeroed there and the JR3 is tared there).
# Run: armd --config config/train.yaml        (check first: armd --config config/train.yaml --check)
# On the rig-like simulated arm, as CI runs it (tests/runtime/test_rig_workflow.cpp):
#      armd --config config/train.yaml --config config/plants/rig_like.yaml --log-dir runs/train
armd_config: 1
extends: rig/base.yaml

run:
  name: train
  log_dir: logs/train

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    - name: train                    # the hardware training trajectory (4-4), 600 s
      type: sinusoids
      mode: train
      duration_s: 600
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.8, frequency_hz: 0.1}, {amplitude_rad: 0.2, frequency_hz: 0.4}]
      joint2: [{amplitude_rad: 0.5, frequency_hz: 0.25}]
    - name: to_validation_start
      type: move_to
      mode: train
      target_rad: [-0.6, -3.141592653589793]
      settle_s: 1.0
    - name: validate_4_9             # (4-9) about q0 = [-0.6, -pi], one 20 s period, frozen model
      type: sinusoids
      mode: train
      validate: true
      duration_s: 20
      origin_rad: [-0.6, -3.141592653589793]
      joint1: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
      joint2: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
    - name: validate_other           # not in training: other frequencies, joint 2 faster
      type: sinusoids
      mode: train
      validate: true
      duration_s: 20
      joint1: [{amplitude_rad: 0.3, frequency_hz: 0.15}]
      joint2: [{amplitude_rad: 0.6, frequency_hz: 0.2}, {amplitude_rad: 0.1, frequency_hz: 0.55}]
    - name: settle
      type: hold
      mode: test
      duration_s: 5

params:
  load: ""
  save: ""                          # also in logs/train/learned_params.yaml; estimate.yaml loads that
  save_on_stop: true

collision:                          # issue 19 (docs/config.md, "Collisions"); the rest in rig/base.yaml
  contact_threshold: {joint_nm: [7.5, 4.5], cartesian_n: 100}   # joints only: see docs/config.md
  collision_threshold: {joint_nm: [8.5, 5.5], cartesian_n: 120}
  raised: {accelerating_factor: 1.5, reversal_factor: 1.5}
  arm_after_s: 30.0                 # quiet this long first: early in training the model is not yet learned
  reaction: stop
