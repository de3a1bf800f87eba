# What the MuJoCo runs share (config/mujoco_*.yaml): the arm stepped by MuJoCo
# (config/mujoco/pitch_roll.xml, docs/mujoco.md) instead of the analytic plant. Extends
# sim/base.yaml; each mujoco_*.yaml extends this file. Not a run on its own.
armd_config: 1
extends: base.yaml

hal:
  backend: mujoco

mujoco:
  model: config/mujoco/pitch_roll.xml   # relative to the working directory, as every path a run reads
  friction: model                   # damping 0.25 N m s/rad, frictionloss 0.25 N m per joint
