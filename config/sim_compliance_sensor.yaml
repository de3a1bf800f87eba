# Compliance from the force/torque sensor (thesis Section 5.2): train 600 s as
# config/sim_train.yaml, move to q = [0, -pi] and hold it with the admittance loop on,
# m = 100 kg, c = 2000 N s/m, k = 200 N/m per axis, the force taken from the simulated
# JR3 through the SPEC 7 chain. The hold starts at 609.1 s; 60 s without a push (drift),
# then 6 N along +y (an estimable direction: joint 2's) from 670 s for 60 s, then release
# and 70 s to come back. summary.json "compliance" scores the deflection against F/k, the
# fitted time constant against the model's 9.95 s and the return to nominal.
# Run: armd --config config/sim_compliance_sensor.yaml
armd_config: 1
extends: sim/estimation.yaml

run:
  name: sim_compliance_sensor
  log_dir: logs/sim_compliance_sensor

trajectory:
  phases:
    - name: approach
      type: move_to
      mode: train
      target_rad: [-1.1, -3.141592653589793]
      settle_s: 0.5
    # (4-4) about q0 = [-1.1, -pi]. Joint 1's amplitudes are (4-4)'s 0.8 and 0.2 times
    # 0.98: its peak velocity is then 0.950 rad/s, just inside RBF node 10 (10/10.5 =
    # 0.952 rad/s). The unscaled (4-4) peaks at 0.969 rad/s, barely touching node 11, whose
    # coefficient then sees hat weights below 0.18, stays under-trained and drags node 10
    # with it: 8.3 % friction error at the edge instead of 3 %. The excitation measure of
    # the two is the same to two digits (docs/training.md).
    - name: train
      type: sinusoids
      mode: train
      duration_s: 600
      origin_rad: [-1.1, -3.141592653589793]
      joint1: [{amplitude_rad: 0.784, frequency_hz: 0.1}, {amplitude_rad: 0.196, frequency_hz: 0.4}]
      joint2: [{amplitude_rad: 0.5, frequency_hz: 0.25}]
    - name: to_test_pose
      type: move_to
      mode: test
      target_rad: [0.0, -3.141592653589793]
      settle_s: 2.0
    - name: compliant_hold           # hold q = [0, -pi] with the admittance loop on
      type: hold
      mode: test
      duration_s: 200

compliance:                         # Chapter 5, (5-1)-(5-8); active only outside training
  enabled: true
  source: sensor
  mass_kg: [100, 100, 100]
  damping_ns_m: [2000, 2000, 2000]
  stiffness_n_m: [200, 200, 200]   # F/k = 3 cm for the 6 N push; slow time constant 9.95 s
  max_deflection_m: 0.2
  max_speed_m_s: 0.1
  max_joint_speed_rad_s: 0.5
  force_deadband_n: 0
  ramp_s: 0.5
  soft_limit_margin_rad: 0.05

sim:
  computation_delay_cycles: 1       # the rig applies each command one cycle late (docs/rig.md)
  a_true: [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]   # (A-17)
  friction:                         # (3-8) on both joints
    joint1: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
    joint2: {model: smooth, coulomb_nm: 0.25, velocity_scale_rad_s: 0.15, viscous_nm_s_rad: 0.25}
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes:                         # 60 s without a push, then 6 N along +y for 60 s, release
      - {start_s: 670, direction: [0, 1, 0], peak_n: 6.0, rise_s: 0.3, hold_s: 60.0}
