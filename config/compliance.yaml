# The rig: compliance on armd's own force estimate (thesis Section 5.3), with the
# parameters learned by config/train.yaml: hold q = [0, -pi] as a mass-spring-damper
# (m = 100 kg, c = 2000 N s/m, k = 200 N/m per axis) and yield to a push by hand.
# For the sensor-based loop of Section 5.2: --set compliance.source=sensor
# Run: armd --config config/compliance.yaml
# On the rig-like simulated arm (tests/runtime/test_rig_workflow.cpp):
#      armd --config config/compliance.yaml --config config/plants/rig_like.yaml \
#           --config config/experiments/compliance_push.yaml \
#           --set params.load=runs/train/learned_params.yaml --log-dir runs/compliance
armd_config: 1
extends: rig/estimation.yaml

run:
  name: compliance
  log_dir: logs/compliance

trajectory:
  phases:
    - name: to_test_pose
      type: move_to
      mode: test
      target_rad: [0.0, -3.141592653589793]
      settle_s: 2.0
    - name: compliant
      type: hold
      mode: test
      duration_s: 0                  # until stopped

compliance:
  enabled: true
  source: estimate
  mass_kg: [100, 100, 100]
  damping_ns_m: [2000, 2000, 2000]
  stiffness_n_m: [200, 200, 200]
  max_deflection_m: 0.1
  max_speed_m_s: 0.05
  max_joint_speed_rad_s: 0.3
  force_deadband_n: 2.0             # Figure 5.8's proposal, against the zero-force drift of Section 5.3
  ramp_s: 1.0
  soft_limit_margin_rad: 0.1
  # The estimator block (rig/estimation.yaml) holds the estimate through velocity reversals of the
  # nominal; in this hold (dq_d = 0) it never engages, but on hardware the operator allows it
  # explicitly (issue 17: a held estimate would hide a real force for up to max_s):
  #   --set compliance.allow_estimator_reversal_hold=true
  allow_estimator_reversal_hold: false

