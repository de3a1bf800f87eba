# Plant overlay: the rig-like simulated arm (issue 9) under the rig's own configuration.
# Compose it after a rig config, which it leaves as it is but for the hardware:
#   armd --config config/train.yaml --config config/plants/rig_like.yaml --log-dir runs/train
# It holds only `hal` and `sim` (tests/runtime/test_config.cpp checks that): the
# controller, the estimators, safety and the trajectory are the rig's. The plant has the
# rig's whole signal path; each number's source: [T] the thesis (section),
# [S] shared/SPEC.md, [H] shared/reference/hardware_api.md and docs/rig.md, [A] an
# assumption, stated.
armd_config: 1

hal:
  backend: sim                      # hal.comedi and hal.jr3 of the rig config are left unread

sim:
  clock: virtual
  seed: 1
  substeps: 8                       # stiction is stiff: 8 RK4 steps per control period
  computation_delay_cycles: 1       # [H] docs/rig.md: the Comedi backend applies cycle k's command at k+1
  current_loop_time_constant_s: 0.0003   # [A] a PWM servo amplifier's current loop, ~530 Hz bandwidth
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # [T] (A-17)
  initial_position_rad: [-1.1, -3.141592653589793]   # the rig configs' arm.home_position_rad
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
  # [T] 3.2: JR3 100M40A with SPEC 7's offsets and left-handed y (the rig config's fts
  # section); [A] 0.3 N of noise per axis.
  fts: {enabled: true, noise_std_n: 0.3}
