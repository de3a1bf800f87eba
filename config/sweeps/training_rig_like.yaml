# Monte Carlo of training on the rig-like plant (issue 20): 200 runs of the rig's own
# config/train.yaml (600 s of (4-4), then the two validation trajectories) composed with
# config/plants/rig_like.yaml, each on a different arm. Only the plant changes: sim.a_true
# (the (A-17) parameters the (A-16) plant integrates, and the truth summary.json scores
# against) and sim.friction; the controller is told nothing.
#   nice -n 10 tools/armd-sweep config/sweeps/training_rig_like.yaml --out sweeps/training_rig_like --jobs 2
# Success: a1, a3, a8, a9 within 10 % of the truth in the controller's units (the truth over
# the plant's Km error, as tests/runtime/test_rig_workflow.cpp judges it; docs/sweep.md).
base: [config/train.yaml, config/plants/rig_like.yaml]
samples: 200
seed: 21
vary:
  # The noise seed (current monitor, JR3). Training reads neither: the same arm trains bit
  # for bit the same under any seed (test_rig_workflow.cpp says so too).
  sim.seed: {choice: [1, 2, 3, 4, 5, 6]}
  # The arm: every (A-17) parameter x 0.85 .. 1.15, each drawn on its own.
  sim.a_true.0: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.1: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.2: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.3: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.4: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.5: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.6: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.7: {uniform: [0.85, 1.15], scale: true}
  sim.a_true.8: {uniform: [0.85, 1.15], scale: true}
  # Friction x 0.5 .. 2 (log-uniform: as many halvings as doublings). The dry part of a
  # joint (Coulomb, static and the harmonic drive's ripple, one factor, so that static stays
  # 1.3 x Coulomb) and its viscous part are drawn on their own.
  friction.joint1.dry:
    keys: [sim.friction.joint1.coulomb_nm, sim.friction.joint1.static_nm, sim.friction.joint1.ripple_nm]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint1.viscous:
    keys: [sim.friction.joint1.viscous_nm_s_rad]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint2.dry:
    keys: [sim.friction.joint2.coulomb_nm, sim.friction.joint2.static_nm, sim.friction.joint2.ripple_nm]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint2.viscous:
    keys: [sim.friction.joint2.viscous_nm_s_rad]
    loguniform: [0.5, 2.0]
    scale: true
success: {param_tolerance: 0.10}
# Keep each run's summary.json, effective_config.yaml, learned parameters and params.csv;
# its control.csv (33 MB per 600 s of training at 100 Hz, more with the validation: over
# 6.7 GB for the 200 runs) is removed once the run is complete. keep: all keeps it (for
# armd identify or armd-report on a run).
keep: summary
