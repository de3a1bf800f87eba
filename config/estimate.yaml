# The rig: force estimation from the motor currents (thesis Sections 4.3.2/4.4.2), with
# the parameters learned by config/train.yaml, holding q = [0, -pi] until stopped; the
# JR3 is read, processed and used as the reference. Threshold and low-velocity average on
# (the rig has stiction). Run: armd --config config/estimate.yaml
# On the rig-like simulated arm (tests/runtime/test_rig_workflow.cpp):
#      armd --config config/estimate.yaml --config config/plants/rig_like.yaml \
#           --config config/experiments/estimate_pushes.yaml \
#           --set params.load=runs/train/learned_params.yaml --log-dir runs/estimate
armd_config: 1

run:
  name: estimate
  rate_hz: 3000
  dof: two
  log_dir: logs/estimate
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
    - name: to_test_pose
      type: move_to
      mode: test
      target_rad: [0.0, -3.141592653589793]
      settle_s: 2.0
    - name: estimate
      type: hold
      mode: test
      duration_s: 0                  # until stopped (Ctrl-C, SIGTERM or armd ctl stop)

excitation:
  significant_parameters: [1, 3, 8, 9]
  warn_min_eigenvalue: 0.001
  warn_max_condition: 10000

params:
  load: logs/train/learned_params.yaml   # from config/train.yaml
  save: ""
  save_on_stop: false

estimator:                          # the same block in estimate.yaml, estimate_dynamic.yaml, compliance.yaml
  enabled: true
  main: residual                    # the thesis's estimator feeds the controller (and compliance) ...
  shadow: momentum                  # ... the momentum observer runs beside it
  filter: {order: 5, passband_ripple_db: 0.01, stopband_attenuation_db: 40, cutoff_hz: 20}
  # K_O = 200 (1/K_O = 5 ms). friction_velocity by_motion: per joint, while the nominal
  # trajectory rests (a hold) f_hat of the low-passed dq with the learned Coulomb step
  # ramped over |dq_f| < reversal_ramp_rad_s; while it moves f_hat of the measured dq, then
  # low-passed, with the step as learned (docs/config.md, section 10).
  momentum: {gain_per_s: [200, 200], velocity_cutoff_hz: 100, filter_torque: true, reversal_ramp_rad_s: 0.002,
             friction_velocity: by_motion}
  # The old code's threshold and low-velocity average are off: on the rig-like plant the
  # reversal hold and the dither do their work without their lag.
  threshold: {enabled: false, velocity_band_rad_s: [0.01, 0.02], torque_nm: [2.0, 1.0]}
  low_velocity_average: {enabled: false, velocity_rad_s: 0.01, window_s: 1.0}
  # While dq_d passes through zero (|dq_d| < 0.006 rad/s approaching, < 0.003 leaving, about
  # two and one encoder counts per cycle; |ddq_d| >= 0.005 rad/s^2) the arm creeps and
  # sticks and (3-4) cannot tell stiction from an external torque: both estimators keep
  # their last value, for at most max_s, and let go as soon as the never-held residual
  # leaves release_nm around the held value (a real force arriving in the window).
  # It never engages in a hold (dq_d = 0, ddq_d = 0).
  reversal_hold: {enabled: true, velocity_rad_s: [0.006, 0.003], min_acceleration_rad_s2: 0.005, max_s: 0.5,
                  release_nm: [6.0, 4.0]}
  force_deadband_n: 0
  reference: sensor                 # scored against the JR3, as the thesis did (simulation: also the truth)
  score_rate_hz: 1000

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

collision:                          # issue 19 (docs/config.md, "Collisions"); the same in the three tasks
  enabled: true
  contact_threshold: {joint_nm: [2.5, 1.5], cartesian_n: 9}
  collision_threshold: {joint_nm: [3.0, 2.0], cartesian_n: 10}
  raised: {accelerating_factor: 3.0, reversal_factor: 3.0, accelerating_rad_s2: 0.5, reversal_velocity_rad_s: 0.01}
  debounce_s: 0.001
  clear_s: 0.2
  arm_after_s: 1.0                  # the learned model is loaded: only the observer settles
  reaction: none                    # contact is these tasks' job: reported, never reacted to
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

