# Plant overlay: the rig-like arm (plants/rig_like.yaml) with LuGre friction (issue 28):
# presliding (a bristle spring before gross sliding), hysteresis at reversals and a
# breakaway that rises with the force rate, which the static stribeck map cannot give.
# Compose it after a rig config, like rig_like.yaml:
#   armd --config config/train.yaml --config config/plants/rig_like_lugre.yaml --log-dir runs/train
# Everything but the friction model is rig_like.yaml's. The static curve g(v) and the
# ripple keep rig_like.yaml's values and sources (coulomb_nm, static_nm,
# stribeck_velocity_rad_s, viscous_nm_s_rad, ripple_*: [T] 4.2.2 / Figure 4.7, [S] 12,
# [A]), so the steady-state friction is the same but for rig_like's tanh smoothing
# (smoothing_velocity_rad_s is ignored under lugre). Sources: [T] the thesis, [S]
# shared/SPEC.md, [F] shared/reference/friction.md, [A] an assumption, stated.
armd_config: 1
extends: rig_like.yaml

sim:
  friction:
    # [F] LuGre (Canudas de Wit et al. 1995): F = s0 z + s1 dz/dt + s2 v.
    # bristle_stiffness_nm_rad, s0: [A] a presliding displacement fc / s0 = 1e-4 rad
    # (0.34 arcmin, under a harmonic drive's lost motion of about 1 arcmin): 5.5e4 and
    # 3.5e4 N m/rad. Then sqrt(s0 / J) = 234 / 190 rad/s with J = a1 / a3 ([T] (A-17)).
    # bristle_damping_nm_s_rad, s1: [F] dissipative only for s1 (fs - fc) <= s2 fc, i.e.
    # s1 <= 12.1 / 7.0 N m s/rad here; [A] 10 / 6, below that bound (far below the
    # critical 2 sqrt(J s0) = 470 / 370 of MuJoCo's dcmotor notes [F]).
    joint1: {model: lugre, bristle_stiffness_nm_rad: 55000, bristle_damping_nm_s_rad: 10}
    joint2: {model: lugre, bristle_stiffness_nm_rad: 35000, bristle_damping_nm_s_rad: 6}
