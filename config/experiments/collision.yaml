# Experiment: an unexpected impact while the arm tracks (4-9) (issue 19), timed for
# config/estimate_dynamic.yaml's phases on a simulated plant: tracking starts at 6.47 s
# (armd --check prints it); 5 s into it, at the peak velocity and 5 s from a reversal, 20 N
# rising in 20 ms hits the end effector against its motion (the direction of -J dq there).
# The task's own collision settings detect it; this experiment says only that the contact
# is not the run's job, so the reflex reacts (collision.reaction; comply or retreat with
# --set).
#   armd --config config/estimate_dynamic.yaml --config config/plants/rig_like.yaml \
#        --config config/experiments/collision.yaml --set params.load=runs/train/learned_params.yaml
armd_config: 1

run:
  max_duration_s: 20

collision:
  reaction: stop

sim:
  external_force:
    pushes:
      - {start_s: 11.47, direction: [0.396, 0.682, 0.615], peak_n: 20, rise_s: 0.02, hold_s: 0.2}
