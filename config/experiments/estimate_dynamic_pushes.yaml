# Experiment: the seven standard pushes while the arm tracks (4-9) (thesis Section 4.4.2),
# timed for config/estimate_dynamic.yaml's phases on a simulated plant: tracking starts at
# 6.47 s (armd --check prints it); the pushes start 5.03 s into it, 5 s apart, each 0.3 s
# up, 2 s held, 0.3 s down (the phase of config/sim_estimate_dynamic.yaml's schedule
# against the trajectory).
#   armd --config config/estimate_dynamic.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/estimate_dynamic_pushes.yaml --set params.load=runs/train/learned_params.yaml
# Holds only `sim` stimuli (tests/runtime/test_config.cpp checks that).
armd_config: 1

sim:
  external_force:
    pushes:
      - {start_s: 11.5, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 16.5, direction: [0, -1, 0], peak_n: 15, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 21.5, direction: [0, 0, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 26.5, direction: [-1, 0, 0], peak_n: 10, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 31.5, direction: [0, 1, 0], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 36.5, direction: [0, 0, -1], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 41.5, direction: [1, 1, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
