# Experiment: the seven standard pushes of the stationary estimation test (thesis Section
# 4.3.2), timed for config/estimate.yaml's phases on a simulated plant: the hold at
# q = [0, -pi] starts at 8.63 s (armd --check prints it); the pushes start 3.4 s into it,
# 5 s apart, each 0.3 s up, 2 s held, 0.3 s down. The hold runs until stopped on the rig;
# here the run ends after 45 s of it.
#   armd --config config/estimate.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/estimate_pushes.yaml --set params.load=runs/train/learned_params.yaml
# Holds only `run` and `sim` stimuli (tests/runtime/test_config.cpp checks that).
armd_config: 1

run:
  max_duration_s: 53.6

sim:
  external_force:                   # the "hand": world frame, raised-cosine rise and fall
    pushes:
      - {start_s: 12, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 17, direction: [0, -1, 0], peak_n: 15, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 22, direction: [0, 0, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 27, direction: [-1, 0, 0], peak_n: 10, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 32, direction: [0, 1, 0], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 37, direction: [0, 0, -1], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 42, direction: [1, 1, 1], peak_n: 30, rise_s: 0.3, hold_s: 2.0}
