# What every shipped configuration builds on: the pitch-roll arm itself (SPEC 5, Table
# A.2), its joint-state estimation, the rate and the excitation check. The rig's tasks
# (rig/base.yaml) and the simulations (sim/base.yaml) extend this file, so the arm they
# describe is one arm (docs/config.md section 3, "extends"). Not a run on its own.
armd_config: 1

run:
  rate_hz: 3000
  dof: two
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

excitation:
  significant_parameters: [1, 3, 8, 9]
  warn_min_eigenvalue: 0.001
  warn_max_condition: 10000
