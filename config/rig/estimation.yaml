# What the rig's three force-estimation tasks share (estimate.yaml, estimate_dynamic.yaml,
# compliance.yaml): the estimators, the collision thresholds of a run that starts from the
# learned model, and that model. Extends rig/base.yaml; each task extends this file.
# Not a run on its own.
armd_config: 1
extends: base.yaml

params:
  load: logs/train/learned_params.yaml   # from config/train.yaml
  save: ""
  save_on_stop: false

estimator:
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

collision:                          # issue 19 (docs/config.md, "Collisions"); the rest in rig/base.yaml
  contact_threshold: {joint_nm: [2.5, 1.5], cartesian_n: 9}
  collision_threshold: {joint_nm: [3.0, 2.0], cartesian_n: 10}
  raised: {accelerating_factor: 3.0, reversal_factor: 3.0}
  arm_after_s: 1.0                  # the learned model is loaded: only the observer settles
  reaction: none                    # contact is these tasks' job: reported, never reacted to
