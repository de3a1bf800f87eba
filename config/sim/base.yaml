# What the simulated runs share (config/sim_*.yaml, and through sim/mujoco.yaml the
# config/mujoco_*.yaml): the simulation's controller gains and lattice (Table A.3), no
# model to load, the simulated backend and its sensor path (encoder, current monitor, DAC).
# A run extends this file (or sim/estimation.yaml, which extends it) and holds only what
# differs (docs/config.md section 3, "extends").
# Not a run on its own.
armd_config: 1
extends: ../base.yaml

controller:
  train: {kp: [5000, 5000], kd: [300, 300]}
  test: {kp: [320000, 210000], kd: [1700, 1700]}
  deadzone_phi: 0.001
  gamma: [1000, 10, 1000, 10, 10, 10, 10, 1000, 1000]   # Table A.3: gamma1 = 1000, gamma2 = 10
  initial_a_hat: [0, 0, 0, 0, 0, 0, 0, 0, 0]
  rbf: {gamma_c: 3000, h: [10.5, 10.5], k_min: [-20, -20], k_max: [20, 20]}
  hinge: {enabled: false}

params:
  load: ""
  save: ""

hal:
  backend: sim

sim:
  clock: virtual
  seed: 1
  substeps: 1
  initial_position_rad: [-1.1, -3.141592653589793]
  encoder: {initial_count: [16770000, 1000]}   # joint 1 rolls over 24 bits early in the run
  current_monitor: {bits: 12, range_v: 5, noise_std_v: 0.002, gain_error: [0, 0]}
  dac: {bits: 12, range_v: 10}
