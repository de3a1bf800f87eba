# Experiment: a 20 N push for 3 s at t = 300 s of training (issue 19, contact-gated
# adaptation). The push is expected -- someone leans on the arm -- so the reflex does not
# react (collision.reaction: none); the adaptation gate (collision.adaptation_gate) freezes
# a_hat and the networks while it lasts and for holdoff_s after.
#   armd --config config/sim_train.yaml --config config/experiments/training_push.yaml
#   armd --config config/train.yaml --config config/plants/rig_like.yaml --config config/experiments/training_push.yaml
armd_config: 1

collision:
  reaction: none

sim:
  external_force:
    pushes:
      - {start_s: 300, direction: [0, 0, -1], peak_n: 20, rise_s: 0.1, hold_s: 2.8}
