# Experiment: the operator's hand pushes of config/identify_friction.yaml's jr3_pushes phase
# (the torque scale against the JR3, issue 28 item 6), timed for its phases on a simulated
# plant: jr3_pushes starts at 647.97 s (armd --check prints it) and tracks (4-9), 20 s a
# period; the joints are fastest 5 and 15 s into each period. One push in the middle of each
# swing of periods 2 and 4 (25, 35, 65, 75 s into the phase), each 0.3 s up, 2 s held,
# 0.3 s down; periods 1 and 3 stay free, the baseline.
#   armd --config config/identify_friction.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/identify_pushes.yaml --log-dir runs/idf
# Holds only `sim` stimuli (tests/runtime/test_config.cpp checks that).
armd_config: 1

sim:
  external_force:
    pushes:
      - {start_s: 671.67, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 681.67, direction: [0, 0, 1], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 711.67, direction: [0, -1, 0], peak_n: 20, rise_s: 0.3, hold_s: 2.0}
      - {start_s: 721.67, direction: [-1, 1, -1], peak_n: 25, rise_s: 0.3, hold_s: 2.0}
