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

run:
  name: train
  rate_hz: 3000
  dof: two
  log_dir: logs/train
  control_log_rate_hz: 100
  params_log_period_s: 20

arm:                                # SPEC 5, Table A.2
  link_lengths_m: [0.194, 0.259]
  gear_ratio: [161, 160]
  encoder_counts_per_motor_rev: [36000, 36000]
  torque_constant_nm_per_a: [0.0855, 0.0855]
  current_monitor_a_per_v: [2.0, 2.0]
  command_a_per_v: [0.5, 0.5]       # 10 V <-> 5 A
  output_limit_v: [5.0, 5.0]
  home_position_rad: [-1.1, -3.141592653589793]
  soft_limit_rad: [1.3089969389957472, 15.707963267948966]   # 75 deg, 5 pi

state_estimation:
  velocity_smoothing: 0.3
  glitch_accel_limit_rad_s2: 75
  glitch_max_rereads: 4

controller:                         # the same block in estimate.yaml, estimate_dynamic.yaml, compliance.yaml
  train: {kp: [5000, 5000], kd: [300, 300]}
  test: {kp: [320000, 210000], kd: [1700, 1700]}
  deadzone_phi: 0.001
  gamma: [200, 2, 200, 2, 2, 2, 2, 200, 200]   # Table A.2 (hardware): gamma1 = 200, gamma2 = 2
  initial_a_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0]
  # Hardware lattice: A.5's h = 20, k = -20..20 (+-1 rad/s). Table A.2 says h = 100,
  # k = +-100 and the old header h = 20 over +-2.2 rad/s; the sources disagree.
  rbf: {gamma_c: 2000, h: [20, 20], k_min: [-20, -20], k_max: [20, 20]}
  # The old rig's low-velocity (hinge) terms as a learned Coulomb step: B+/B- act for every
  # |dq| >= 0.002 rad/s and the RBF network learns the continuous rest (docs/training.md).
  # Measured on the rig-like plant (config/plants/rig_like.yaml): with the old band-limited
  # terms (coulomb_step: false) friction outside the 0.02 rad/s band is 39 / 45 % off its
  # peak and a1 / a3 / a8 / a9 +12 / +9 / +3 / -18 %; the hat network interpolates linearly
  # from its zero-velocity node to the next at 0.05 rad/s and cannot follow a jump.
  hinge: {enabled: true, gamma: 2000, band_rad_s: [0.002, 0.02], coulomb_step: true}
  # Dither in a test hold while an estimator runs (docs/config.md, section 5): the learned
  # Coulomb step's size (hinge_fraction 1: about 7 / 4.3 N m) at 200 Hz, ~1 um of tool-point
  # motion. A joint held still sticks, and a push then reaches the motor current only as the
  # arm creeps against the position loop (a 19 / 22 ms lag); the dither keeps it sliding.
  # Never in training, in tracking or in an operator hold; only the dither gives way to keep
  # the sum below 90 % of the drive limit. On hal.backend comedi a run with an estimator is
  # refused until the operator allows it, once the arm has been watched (docs/rig.md 1b):
  #   --set controller.dither.allow_on_hardware=true
  dither: {hinge_fraction: 1.0, frequency_hz: 200, allow_on_hardware: false}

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

excitation:
  significant_parameters: [1, 3, 8, 9]
  warn_min_eigenvalue: 0.001
  warn_max_condition: 10000

params:
  load: ""
  save: ""                          # also in logs/train/learned_params.yaml; estimate.yaml loads that
  save_on_stop: true

fts:                                # the JR3, processed as SPEC 7 (validation and compliance)
  enabled: true
  flip_y: true
  force_offset_n: [-10.0, 0.9, -20.0]
  moment_offset_nm: [-0.5, -1.5, -0.3]
  end_effector_weight_n: 4.2434
  threshold_n: 4.0

safety:
  # Rig-sized: the simulated training tracks within 0.01 rad; 0.05 rad (2.9 deg) stops a
  # sign or wiring error before the arm has moved far, where the 0.5 rad default lets it
  # swing 29 deg.
  max_tracking_error_rad: 0.05

collision:                          # issue 19 (docs/config.md, "Collisions")
  enabled: true
  contact_threshold: {joint_nm: [7.5, 4.5], cartesian_n: 100}   # joints only: see docs/config.md
  collision_threshold: {joint_nm: [8.5, 5.5], cartesian_n: 120}
  raised: {accelerating_factor: 1.5, reversal_factor: 1.5, accelerating_rad_s2: 0.5, reversal_velocity_rad_s: 0.01}
  debounce_s: 0.001
  clear_s: 0.2
  arm_after_s: 30.0                 # quiet this long first: early in training the model is not yet learned
  reaction: stop
  retreat: {distance_rad: 0.05, accel_rad_s2: 0.5}
  comply: {damping_nm_s_rad: 5.0}
  adaptation_gate: {source: sensor, holdoff_s: 1.0, sensor_n: 3.0}

hal:
  backend: comedi                   # NI PCI-6025E + LS7184s through comedilib; JR3 (docs/rig.md)
  comedi:
    device: /dev/comedi0
    ai_settle_ns: 10000             # to confirm on the rig (docs/rig.md 3.5)
    # The board's calibration file must exist: with the drives DISABLED or disconnected
    # (comedi_calibrate drives both AO to 8 V), as root: comedi_calibrate -f /dev/comedi0,
    # then armd zero --config this file (docs/rig.md 3.7).
    calibration: required
    joint1:                         # pitch
      counter: {subdevice: 12, clock_pfi: 3, clock_edge: falling, initial_count: 0}
      current_monitor: {subdevice: 0, channel: 2, range_v: 5, aref: ground}
      command: {subdevice: 1, channel: 1, range_v: 10, aref: ground}
    joint2:                         # roll
      counter: {subdevice: 11, clock_pfi: 8, clock_edge: falling, initial_count: 0}
      current_monitor: {subdevice: 0, channel: 1, range_v: 5, aref: ground}
      command: {subdevice: 1, channel: 0, range_v: 10, aref: ground}
  jr3:
    driver: comedi                  # or ioctl (/dev/jr3)
    device: /dev/comedi1
    sensor: 0
    filter: 1
    tare: software                  # the arm must be still at arm.home_position_rad at start
    tare_samples: 500

realtime:                           # PREEMPT_RT rig settings (README, tools/armd.service)
  policy: enforce                   # no SCHED_FIFO or mlockall -> exit 3, naming the privilege
  priority: 80
  cpu: 1                            # the isolated CPU (isolcpus=1)
  deadline_tolerance_us: 50         # the old rig's +-50 us
  max_consecutive_misses: 10
  hard_limit_us: 1000
  logger_period_ms: 10
  status_period_s: 1
  socket: /run/armd/armd.sock       # armd ctl --socket /run/armd/armd.sock status
  socket_mode: "0660"

