# The rig: force estimation from the motor currents (thesis Sections 4.3.2/4.4.2), with
# the parameters learned by config/train.yaml, holding q = [0, -pi] until stopped; the
# JR3 is read, processed and used as the reference. Threshold and low-velocity average on
# (the rig has stiction). Run: armd --config config/estimate.yaml
# On the rig-like simulated arm (tests/runtime/test_rig_workflow.cpp):
#      armd --config config/estimate.yaml --config config/plants/rig_like.yaml \
#           --config config/experiments/estimate_pushes.yaml \
#           --set params.load=runs/train/learned_params.yaml --log-dir runs/estimate
armd_config: 1
extends: rig/estimation.yaml

run:
  name: estimate
  log_dir: logs/estimate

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

