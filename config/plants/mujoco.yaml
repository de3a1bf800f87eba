# Plant overlay: the arm stepped by MuJoCo (config/mujoco/pitch_roll.xml, docs/mujoco.md)
# behind the same rig-like sensor path as config/plants/rig_like.yaml: the one-cycle
# command delay, the current loop's lag, the motors' Km 5 % / 3 % above the data sheet,
# 24-bit counters, 12-bit ADC with 4 mV of noise and +-2 % monitor gain error, 12-bit DAC,
# and a JR3 with 0.3 N of noise. The friction is the model's (damping and frictionloss),
# not the rig-like Stribeck curve: this plant checks the rig's configuration against a
# second, independent physics engine. Compose it after a rig config:
#   armd --config config/train.yaml --config config/plants/mujoco.yaml --log-dir runs/mujoco_train
# Holds only `hal`, `mujoco` and `sim` (the sensor path; tests/runtime/test_config.cpp).
armd_config: 1

hal:
  backend: mujoco                   # hal.comedi and hal.jr3 of the rig config are left unread

mujoco:
  model: config/mujoco/pitch_roll.xml
  friction: model                   # damping 0.25 N m s/rad, frictionloss 0.25 N m per joint

sim:                                # the sensor path, as config/plants/rig_like.yaml
  clock: virtual
  seed: 1
  substeps: 1
  computation_delay_cycles: 1
  current_loop_time_constant_s: 0.0003
  initial_position_rad: [-1.1, -3.141592653589793]
  torque_constant_nm_per_a: [0.08978, 0.08807]
  encoder: {initial_count: [16771216, 1000]}
  current_monitor: {bits: 12, range_v: 5, noise_std_v: 0.004, gain_error: [0.02, -0.02]}
  dac: {bits: 12, range_v: 10}
  fts: {enabled: true, noise_std_n: 0.3}
