# Force estimation on the rig-like simulated arm, dynamic test (thesis Section 4.4.2 on the
# hardware): train 600 s as config/sim_rig_train.yaml, move to q0 = [-0.6, -pi] and track
# (4-9), q = -0.4 cos(2 pi 0.05 t) + 0.4 + q0 on both joints, with the test gains under the
# pushes of config/sim_estimate_dynamic.yaml. The plant is config/sim_rig_train.yaml's
# (sources there). Thesis hardware: error up to about 10 N, periodic with the trajectory.
# Run: armd --config config/sim_rig_estimate_dynamic.yaml
armd_config: 1

run:
  name: sim_rig_estimate_dynamic
  rate_hz: 3000
  dof: two
  log_dir: logs/sim_rig_estimate_dynamic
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
  momentum: {gain_per_s: [200, 200], velocity_cutoff_hz: 100, filter_torque: true, friction_velocity: measured}   # 1/K_O = 5 ms
  # K_O = 200 (the idealised configs keep 150): with the torque aligned, the observer no longer
  # leaks chatter, and a faster gain costs little. Measured here, K_O 150 / 175 / 200 / 300:
  # RMS 0.83 / 0.76 / 0.84, 0.83 / 0.76 / 0.84, 0.83 / 0.77 / 0.85, 0.84 / 0.79 / 0.87 N;
  # delay 9.7 / 8.7 / 8.0 / 6.4 ms. (Before the alignment K_O = 300 gave RMS 1.55-2.10 N.)
  # The observer here (docs/config.md, section 10), each step measured on this config with K_O = 150:
  #   the last stop (ramp 0.002, f_hat of the filtered dq, torque as sampled, no hold):
  #     RMS 1.09 / 1.18 / 1.29 N, max 5.9 / 7.5 / 9.1 N, delay 12.3 ms;
  #   align_torque (the torque through the velocity estimator's filter, the default now):
  #     100-500 Hz error power 13 -> 0 %; with friction_velocity: measured (f_hat of dq, then
  #     low-passed; the default, filtered, is f_hat of the low-passed dq): 0.93 / 1.01 / 1.07 N,
  #     6.5 / 9.0 / 10.8 N, 10.8 ms;
  #   the reversal hold below (estimator.momentum.reversal_hold, on by default) with the ramp
  #     at 0.002: 0.87 / 0.83 / 0.90 N, 11.1 ms; ramp 0 (as here): 0.83 / 0.76 / 0.84 N,
  #     max 4.3 / 3.5 / 5.3 N, 9.7 ms. Without the hold, ramp 0: 0.98 / 1.18 / 1.21 N.
  #   Stick-slip chatter at a few counts per cycle swings dq between ~0 and twice its mean:
  #   the ramp then lowers the friction the observer assumes below what acts.
  threshold: {enabled: false, velocity_band_rad_s: [0.01, 0.02], torque_nm: [2.0, 1.0]}
  low_velocity_average: {enabled: false, velocity_rad_s: 0.01, window_s: 1.0}
  # Reversal hold of the residual and the observer (docs/config.md section 10): while dq_d passes through zero
  # (|dq_d| < 0.006 rad/s approaching, < 0.003 leaving: about two and one encoder counts per
  # cycle; |ddq_d| >= 0.005 rad/s^2), the residual filter is fed its own last output (and the
  # observer keeps its r, estimator.momentum.reversal_hold). There
  # the arm creeps and sticks, the learned Coulomb step flickers on the quantised dq and the
  # stiction is set-valued: (3-4) cannot separate it from an external torque. Measured on
  # this config, main estimator: off RMS 1.02 / 1.22 / 1.25 N, max 10.18 / 13.76 / 16.40 N,
  # zero-force RMS 1.08 / 1.40 / 1.46 N; on 0.86 / 0.81 / 0.84 N, 4.21 / 3.72 / 4.41 N,
  # 0.83 / 0.74 / 0.83 N (delay 18.1 -> 18.9 ms). Symmetric [0.003, 0.003]: max 4.34 / 5.31 /
  # 7.65 N; [0.004, 0.004]: 4.12 / 4.16 / 6.90 N.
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
