# Force estimation on the rig-like simulated arm, stationary test (thesis Section 4.3.2 on
# the hardware): train 600 s as config/sim_rig_train.yaml, move to q = [0, -pi], hold it
# with the test gains while the pushes of config/sim_estimate_stationary.yaml act
# (612 s +x 20 N, 617 s -y 15 N, 622 s +z 30 N, 627 s -x 10 N, 632 s +y 25 N, 637 s -z 20 N,
# 642 s (1,1,1)/sqrt(3) 30 N; 0.3 s up, 2 s hold, 0.3 s down). The plant is
# config/sim_rig_train.yaml's (sources there). Thesis hardware: error "generally at or below 7 N".
# Run: armd --config config/sim_rig_estimate_stationary.yaml
armd_config: 1

run:
  name: sim_rig_estimate_stationary
  rate_hz: 3000
  dof: two
  log_dir: logs/sim_rig_estimate_stationary
  control_log_rate_hz: 100
  params_log_period_s: 20

arm:                                # SPEC 5, Table A.2: what the controller believes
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

controller:                         # as config/train.yaml (the rig)
  train: {kp: [5000, 5000], kd: [300, 300]}
  test: {kp: [320000, 210000], kd: [1700, 1700]}
  deadzone_phi: 0.001
  gamma: [200, 2, 200, 2, 2, 2, 2, 200, 200]   # Table A.2 (hardware): gamma1 = 200, gamma2 = 2
  initial_a_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0]
  rbf: {gamma_c: 2000, h: [20, 20], k_min: [-20, -20], k_max: [20, 20]}
  # The old rig's hinge terms, as a learned Coulomb step (coulomb_step: B+/B- act for every
  # |dq| >= 0.002 rad/s, the RBF network learns the continuous rest). Measured on this
  # config: with the band-limited terms (coulomb_step: false) friction outside the 0.02
  # rad/s band is 39 / 45 % off its peak, a1 / a3 / a8 / a9 +12 / +9 / +3 / -18 % and the
  # validation error 20 / 41 %; with the step 5.8 / 5.5 %, +2.0 / +3.5 / +0.9 / -3.1 % and
  # 8.5 / 8.9 %. (The hat network interpolates linearly from its zero-velocity node to the
  # next at 0.05 rad/s: it cannot follow a jump.)
  hinge: {enabled: true, gamma: 2000, band_rad_s: [0.002, 0.02], coulomb_step: true}
  # Dither in the test hold (docs/config.md, section 5): the learned Coulomb step's size at
  # 200 Hz (hinge_fraction 1: 7.0 / 4.3 N m here), ~1 um of tool-point motion. Held still, a
  # joint's friction below its 0.001 rad/s smoothing acts as a damper of Fs / 0.001 = 7000 /
  # 4500 N m s/rad, and a push reaches the motor current only as the arm creeps against the
  # position loop: the command kp e lags the true external torque by 19 / 22 ms (= damper /
  # kp). The dither keeps the joints sliding. Measured (momentum before align_torque, with the ramp) off ->
  # on: RMS 0.30 / 0.52 / 0.40 -> 0.22 / 0.50 / 0.30 N, max 1.8 / 3.1 / 2.4 -> 1.0 / 2.0 /
  # 1.4 N, delay 18.9 -> 6.3 ms; main estimator RMS 0.37 / 0.63 / 0.49 -> 0.25 / 0.48 / 0.34 N,
  # max 2.6 / 4.5 / 3.4 -> 1.6 / 3.4 / 2.1 N, delay 32.8 -> 19.6 ms, zero-force RMS 0.10 /
  # 0.31 / 0.14 -> 0.12 / 0.18 / 0.15 N. Fixed amplitudes [6, 5] do as well here (delay
  # 7.3 ms) but not on a plant with 20 % more static friction (13.3 ms; hinge_fraction,
  # retrained: 8.7 ms) or 20 % less (y RMS 0.72 N; hinge_fraction: 0.42 N, 4.3 ms).
  dither: {hinge_fraction: 1.0, frequency_hz: 200}

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    - name: train                    # the hardware training trajectory (4-4), 600 s, as sim_rig_train.yaml
      type: sinusoids
      mode: train
      duration_s: 600
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.8, frequency_hz: 0.1}, {amplitude_rad: 0.2, frequency_hz: 0.4}]
      joint2: [{amplitude_rad: 0.5, frequency_hz: 0.25}]
    - name: to_test_pose
      type: move_to
      mode: test
      target_rad: [0.0, -3.141592653589793]
      settle_s: 2.0
    - name: stationary_test          # hold q = [0, -pi]; pushes from t = 612 s
      type: hold
      mode: test
      duration_s: 45

excitation:
  significant_parameters: [1, 3, 8, 9]
  warn_min_eigenvalue: 0.001
  warn_max_condition: 10000

params:
  load: ""
  save: ""

estimator:                          # SPEC 6 (docs/config.md)
  enabled: true
  main: residual                    # the thesis's estimator feeds the controller ...
  shadow: momentum                  # ... the momentum observer runs beside it
  filter: {order: 5, passband_ripple_db: 0.01, stopband_attenuation_db: 40, cutoff_hz: 20}
  momentum: {gain_per_s: [200, 200], velocity_cutoff_hz: 100, filter_torque: true, reversal_ramp_rad_s: 0.002,
             friction_velocity: filtered}   # 1/K_O = 5 ms
  # K_O = 200 as config/sim_rig_estimate_dynamic.yaml: here 150 / 200 / 300 give RMS 0.21 / 0.51
  # / 0.29, 0.23 / 0.51 / 0.30, 0.26 / 0.54 / 0.34 N and delay 6.7 / 5.0 / 3.3 ms.
  # friction_velocity: filtered (f_hat of the low-passed dq, the default): held under the dither,
  # the joint moves ~1e-5 rad and its measured dq is a one-count flicker (0.0033 rad/s per count
  # per cycle) that says nothing of the friction. With `measured` (which the dynamic test
  # uses) the delay is 9.3 ms (RMS 0.25 / 0.53 / 0.33 N); filtered: 6.7 ms (0.21 / 0.51 / 0.29 N),
  # both at K_O = 150.
  # reversal_ramp_rad_s: the learned Coulomb step ramps over |dq_f| < 0.002 rad/s (the hinge band) in the
  # observer instead of stepping there. Measured (docs/config.md, section 5): stationary RMS 0.34 / 0.60 /
  # 0.46 -> 0.30 / 0.52 / 0.40 N, delay 29.6 -> 19.0 ms; dynamic RMS 1.39 / 1.85 / 1.93 -> 1.10 / 1.17 /
  # 1.28 N, max 18 / 25 / 29 -> 6.2 / 7.5 / 9.1 N. 0.001 (the plant's smoothing velocity, which the
  # controller cannot learn) gives a stationary delay of 8.6 ms. (These without the dither.
  # With a [6, 5] N m dither, ramp off: RMS 0.35 / 0.56 / 0.47 N, delay 18.0 ms; on: 0.21 /
  # 0.43 / 0.28 N, 7.3 ms. Each alone leaves the delay at 18-19 ms: the dither keeps the
  # joint sliding through the ramp, and the ramp then averages the friction as the plant does.)
  threshold: {enabled: false, velocity_band_rad_s: [0.01, 0.02], torque_nm: [2.0, 1.0]}
  low_velocity_average: {enabled: false, velocity_rad_s: 0.01, window_s: 1.0}
  # As config/sim_rig_estimate_dynamic.yaml (where it takes the max error from 16.4 to 4.4 N);
  # dq_d = 0 in the scored hold, so it engages only at the ends of the move_to phases: the
  # numbers are the same on and off (RMS 0.367 / 0.634 / 0.490 N, max 2.56 / 4.54 / 3.42 N).
  reversal_hold: {enabled: true, velocity_rad_s: [0.006, 0.003], min_acceleration_rad_s2: 0.005, max_s: 0.5}
  force_deadband_n: 0
  reference: sim_truth              # scored against the true push, projected by (3-6)
  score_rate_hz: 1000

fts:                                # SPEC 7: the simulated JR3 is read and processed too
  enabled: true
  force_offset_n: [-10.0, 0.9, -20.0]
  moment_offset_nm: [-0.5, -1.5, -0.3]
  end_effector_weight_n: 4.2434
  threshold_n: 4.0

hal:
  backend: sim

# The rig-like plant: everything SPEC 12 lists, at the rig's size. Sources: [T] the thesis
# (section), [S] /work/shared/SPEC.md, [H] shared/reference/hardware_api.md and
# docs/rig.md, [A] an assumption, stated.
sim:
  clock: virtual
  seed: 1
  substeps: 8                       # stiction is stiff: 8 RK4 steps per control period
  computation_delay_cycles: 1       # [H] docs/rig.md: the Comedi backend applies cycle k's command at k+1
  current_loop_time_constant_s: 0.0003   # [A] a PWM servo amplifier's current loop, ~530 Hz bandwidth
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # [T] (A-17)
  initial_position_rad: [-1.1, -3.141592653589793]
  friction:
    # [T] 4.2.2 / Figure 4.7, [S] 12: about 8 N m (joint 1) and 5 N m (joint 2) at 0.75 rad/s:
    # 5.5 + 3.3 x 0.75 = 8.0 and 3.5 + 2.0 x 0.75 = 5.0. [A] static 1.3 x Coulomb with a
    # 0.02 rad/s Stribeck velocity (the hinge band's upper edge, [T] A.5's 0.002-0.02).
    # [A] ripple of the harmonic drive, 2 per wave-generator turn (2 x gear per output
    # turn), 0.3 / 0.2 N m (about 4 % of the friction).
    joint1: {model: stribeck, coulomb_nm: 5.5, static_nm: 7.0, stribeck_velocity_rad_s: 0.02,
             smoothing_velocity_rad_s: 0.001, viscous_nm_s_rad: 3.3, ripple_nm: 0.3, ripple_cycles_per_rev: 322}
    joint2: {model: stribeck, coulomb_nm: 3.5, static_nm: 4.5, stribeck_velocity_rad_s: 0.02,
             smoothing_velocity_rad_s: 0.001, viscous_nm_s_rad: 2.0, ripple_nm: 0.2, ripple_cycles_per_rev: 320}
  # [A] the motors give 5 % / 3 % more than the data-sheet 0.0855 N m/A the controller uses
  # ([T] 4.4.2: "imperfectly known constants associated with the motors and motor drivers").
  torque_constant_nm_per_a: [0.08978, 0.08807]
  # [S] 5, [H] 24-bit LS7184 counters at 36000 counts per motor turn x gear; joint 1 starts
  # 6000 counts below 2^24 so it rolls over early in the run.
  encoder: {initial_count: [16771216, 1000]}
  # [H] PCI-6025E AI: 12 bits on +-5 V (2.44 mV). [A] 4 mV of noise (the drives' PWM ripple
  # after their monitor filter, 1.6 LSB; 0.11 N m at the joint) and a +2 % / -2 % monitor
  # gain error (a driver's current-monitor tolerance).
  current_monitor: {bits: 12, range_v: 5, noise_std_v: 0.004, gain_error: [0.02, -0.02]}
  dac: {bits: 12, range_v: 10}      # [H] PCI-6025E AO: 12 bits on +-10 V
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes:
      - {start_s: 612, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 617, direction: [0, -1, 0], peak_n: 15, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 622, direction: [0, 0, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 627, direction: [-1, 0, 0], peak_n: 10, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 632, direction: [0, 1, 0], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 637, direction: [0, 0, -1], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 642, direction: [1, 1, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
  # [T] 3.2: JR3 100M40A; SPEC 7 offsets and left-handed y. [A] 0.3 N of noise per axis.
  fts: {enabled: true, noise_std_n: 0.3}
