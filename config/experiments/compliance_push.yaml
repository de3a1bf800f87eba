# Experiment: one push by hand on the compliant arm (thesis Section 5.3), timed for
# config/compliance.yaml's phases on a simulated plant: the compliant hold at q = [0, -pi]
# starts at 8.63 s; 60.9 s without a push (the drift), then 6 N along +y for 60 s (F/k =
# 3 cm at k = 200 N/m), release, and 78 s more. The hold runs until stopped on the rig;
# here the run ends after 200 s of it.
#   armd --config config/compliance.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/compliance_push.yaml --set params.load=runs/train/learned_params.yaml
# Holds only `run` and `sim` stimuli (tests/runtime/test_config.cpp checks that).
armd_config: 1

run:
  max_duration_s: 208.6

sim:
  external_force:
    pushes:
      - {start_s: 69.5, direction: [0, 1, 0], peak_n: 6.0, rise_s: 0.3, hold_s: 60.0}
