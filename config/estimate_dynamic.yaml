# The rig: force estimation while tracking (thesis Section 4.4.2, the dynamic hardware
# test), with the parameters learned by config/train.yaml: move to q0 = [-0.6, -pi], then
# track (4-9), q = -0.4 cos(2 pi 0.05 t) + 0.4 + q0 on both joints, with the test gains for
# two periods; the JR3 is read, processed and used as the reference.
# Run: armd --config config/estimate_dynamic.yaml
# On the rig-like simulated arm (tests/runtime/test_rig_workflow.cpp):
#      armd --config config/estimate_dynamic.yaml --config config/plants/rig_like.yaml \
#           --config config/experiments/estimate_dynamic_pushes.yaml \
#           --set params.load=runs/train/learned_params.yaml --log-dir runs/est_dynamic
armd_config: 1
extends: rig/estimation.yaml

run:
  name: estimate_dynamic
  log_dir: logs/estimate_dynamic

trajectory:
  phases:
    - name: to_test_start
      type: move_to
      mode: test
      target_rad: [-0.6, -3.141592653589793]
      settle_s: 2.0
    - name: dynamic_test             # (4-9) about q0 = [-0.6, -pi], two 20 s periods
      type: sinusoids
      mode: test
      duration_s: 40
      origin_rad: [-0.6, -3.141592653589793]
      joint1: [{amplitude_rad: 0.4, frequency_hz: 0.05}]
      joint2: [{amplitude_rad: 0.4, frequency_hz: 0.05}]

