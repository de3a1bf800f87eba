# Monte Carlo of training on the idealised plant (issue 20): 200 runs of config/sim_train.yaml
# (600 s of (4-4)), each on a different arm. Only the plant changes: sim.a_true (the (A-17)
# parameters the (A-16) plant integrates, and the truth summary.json scores against) and
# sim.friction; the controller starts from initial_a_hat = 0 as always and is told nothing.
#   nice -n 10 tools/armd-sweep config/sweeps/training_idealised.yaml --out sweeps/training_idealised --jobs 2
# Success: a1, a3, a8, a9 within 5 % of the truth (docs/sweep.md has the results).
base: [config/sim_train.yaml]
samples: 200
seed: 20
vary:
  # The noise seed. It only reaches the current monitor, which training does not read:
  # two seeds train bit for bit the same (kept to show it in results.csv).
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
  # Friction x 0.5 .. 2 (log-uniform: as many halvings as doublings), the dry (Coulomb)
  # and the viscous part of each joint drawn on their own.
  friction.joint1.dry:
    keys: [sim.friction.joint1.coulomb_nm]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint1.viscous:
    keys: [sim.friction.joint1.viscous_nm_s_rad]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint2.dry:
    keys: [sim.friction.joint2.coulomb_nm]
    loguniform: [0.5, 2.0]
    scale: true
  friction.joint2.viscous:
    keys: [sim.friction.joint2.viscous_nm_s_rad]
    loguniform: [0.5, 2.0]
    scale: true
success: {param_tolerance: 0.05}
# Keep each run's summary.json, effective_config.yaml, learned parameters and params.csv;
# its control.csv (33 MB per 600 s run at 100 Hz, measured: 6.7 GB over the 200 runs) is removed
# once the run is complete. keep: all keeps it (for armd identify or armd-report on a run).
keep: summary
