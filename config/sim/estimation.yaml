# What the simulated force-estimation runs share (every sim_*.yaml and mujoco_*.yaml but
# the trainings): the estimators of SPEC 6, scored against the true push, and the simulated
# JR3 read and processed (SPEC 7). Extends sim/base.yaml; a MuJoCo run lists it after
# sim/mujoco.yaml (extends: [sim/mujoco.yaml, sim/estimation.yaml]). Not a run on its own.
armd_config: 1
extends: base.yaml

estimator:                          # SPEC 6 (docs/config.md)
  enabled: true
  main: residual                    # the thesis's estimator feeds the controller ...
  shadow: momentum                  # ... the momentum observer runs beside it
  filter: {order: 5, passband_ripple_db: 0.01, stopband_attenuation_db: 40, cutoff_hz: 20}
  momentum: {gain_per_s: [150, 150], velocity_cutoff_hz: 100}   # 1/K_O = 6.7 ms
  # The threshold and low-velocity average were the old rig's answer to stiction. The
  # simulated arm has smooth friction (3-8); both stay off (see
  # config/sim_estimate_hardware_like.yaml for where they matter).
  threshold: {enabled: false, velocity_band_rad_s: [0.01, 0.02], torque_nm: [2.0, 1.0]}
  low_velocity_average: {enabled: false, velocity_rad_s: 0.01, window_s: 1.0}
  force_deadband_n: 0
  reference: sim_truth              # scored against the true push, projected by (3-6)
  score_rate_hz: 1000

fts:                                # SPEC 7: the simulated JR3 is read and processed too
  enabled: true
  force_offset_n: [-10.0, 0.9, -20.0]
  moment_offset_nm: [-0.5, -1.5, -0.3]
  end_effector_weight_n: 4.2434
  threshold_n: 4.0

sim:
  fts: {enabled: true, noise_std_n: 0.3}   # simulated JR3: SPEC 7 offsets, left-handed y
