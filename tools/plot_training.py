#!/usr/bin/env python3
"""Plot an armd training run, in the spirit of the thesis's Figures 4.2-4.4.

Usage: tools/plot_training.py LOGDIR [-o OUT.png] [--print]

Reads from the run's log directory:
  params.csv           a1..a9 over time (sampled every run.params_log_period_s)
  learned_params.yaml  final RBF friction coefficients per joint
  summary.json         a_true, the velocity range visited in training, backend
  control.csv          tracking errors e1, e2
  effective_config.yaml  (optional) the simulated plant's true friction

and writes one PNG (default LOGDIR/training.png) with three rows:
  1. a1..a9 over time; the significant parameters (a1, a3, a8, a9 by default) on the
     left, the rest on the right; true values dashed where known;
  2. the learned friction f_hat(v) per joint over the RBF lattice, f_hat(v) =
     sum_k c_k g(h v - k) with hat g(x) = 1 - |x|, i.e. linear interpolation between
     node values with v saturated at the lattice edge; the training velocity range is
     shaded; the hinge terms (B+/B-, band or Coulomb step) are added; in simulation
     the true friction (smooth (3-8) or Stribeck, its velocity part) is overlaid,
     divided by the Km ratio (sim vs arm torque constant): what the controller can learn;
  3. the tracking errors e1, e2 over time.

--print also prints the final a_hat against a_true with the % error.
Exit codes: 0 ok, 2 missing or unreadable input.
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import armd_logs as logs  # noqa: E402 (first: exits 1 with a hint without matplotlib & co)
from armd_logs import fail  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

REQUIRED = ("params.csv", "learned_params.yaml", "summary.json", "control.csv")
DEFAULT_SIGNIFICANT = ("a1", "a3", "a8", "a9")


def load_run(logdir):
    logs.require_files(logdir, REQUIRED)
    with logs.reading(logdir):
        run = {
            "params": pd.read_csv(logdir / "params.csv"),
            "learned": yaml.safe_load((logdir / "learned_params.yaml").read_text()),
            "summary": logs.read_summary(logdir),
            "control": pd.read_csv(logdir / "control.csv",
                                   usecols=["t_s", "e1_rad", "e2_rad"]),
            "config": logs.read_config(logdir),
        }
        if run["config"] is None and run["summary"].get("backend") == "sim":
            logs.warn("no effective_config.yaml; true friction not overlaid")
    return run


def a_true_of(summary):
    """a_true as 9 floats, or None if the summary has none (e.g. hardware)."""
    a = summary.get("a_true")
    if not isinstance(a, list) or len(a) != 9 or any(x is None for x in a):
        return None
    return [float(x) for x in a]


def a_true_learnable(summary):
    """(a_true in the controller's units, scaled?): the truth divided by the Km ratio when the
    summary gives it and it differs (a rig-like plant), else a_true_of(summary)."""
    scaled = summary.get("a_true_controller_units")
    if isinstance(scaled, list) and len(scaled) == 9 and None not in scaled and scaled != summary.get("a_true"):
        return [float(x) for x in scaled], True
    return a_true_of(summary), False


def km_ratio(run, joint):
    """True Km / the controller's Km of a simulated joint (1 if not given)."""
    cfg = run["config"] or {}
    true_km = ((cfg.get("sim") or {}).get("torque_constant_nm_per_a") or [None, None])[joint - 1]
    model_km = ((cfg.get("arm") or {}).get("torque_constant_nm_per_a") or [None, None])[joint - 1]
    return true_km / model_km if true_km and model_km else 1.0


def true_friction(run, joint):
    """Velocity part of a simulated joint's true friction, in the controller's units (the
    truth divided by the Km ratio: what the controller can learn), as a callable, else None."""
    if run["summary"].get("backend") != "sim" or run["config"] is None:
        return None
    f = ((run["config"].get("sim") or {}).get("friction") or {}).get(f"joint{joint}") or {}
    model = f.get("model", "smooth")
    fc, b = f.get("coulomb_nm"), f.get("viscous_nm_s_rad")
    r = km_ratio(run, joint)
    if model == "smooth" and None not in (fc, b, f.get("velocity_scale_rad_s")):
        vs = f["velocity_scale_rad_s"]
        return lambda v: (fc * (1 - np.exp(-np.abs(v) / vs)) * np.sign(v) + b * v) / r
    if model == "stribeck" and None not in (fc, b, f.get("static_nm")):
        fs, vst = f["static_nm"], f.get("stribeck_velocity_rad_s", 0.01)
        eps = f.get("smoothing_velocity_rad_s", 1e-3)
        return lambda v: ((fc + (fs - fc) * np.exp(-(v / vst) ** 2)) * np.tanh(v / eps) + b * v) / r
    return None


def hinge_friction(run, joint_params, v):
    """The hinge terms B+/B- over v (zero if off), as the controller evaluates them."""
    hinge = ((run["config"] or {}).get("controller") or {}).get("hinge") or {}
    terms = joint_params.get("hinge_nm") or [0.0, 0.0]
    if not hinge.get("enabled", False):
        return np.zeros_like(v)
    low, high = hinge.get("band_rad_s", [0.002, 0.02])
    if hinge.get("coulomb_step", False):
        high = np.inf
    return np.where((v >= low) & (v <= high), terms[0], 0.0) + np.where((v <= -low) & (v >= -high), terms[1], 0.0)


def learned_friction(joint_params, v):
    """f_hat(v) from the final RBF coefficients (hat basis, saturated at the edge)."""
    h, k_min, k_max = joint_params["rbf_h"], joint_params["rbf_k_min"], joint_params["rbf_k_max"]
    nodes = np.arange(k_min, k_max + 1)
    coeffs = np.asarray(joint_params["rbf_coefficients_nm"], dtype=float)
    if len(coeffs) != len(nodes):
        fail(f"learned_params.yaml: {len(coeffs)} RBF coefficients for {len(nodes)} nodes")
    return np.interp(np.clip(h * v, k_min, k_max), nodes, coeffs), nodes / h, coeffs


def plot_parameters(ax, params, names, a_true, title):
    for i, name in enumerate(names):
        color = f"C{i}"
        ax.plot(params["t_s"], params[name], color=color, marker=".", ms=4, label=name)
        if a_true is not None:
            ax.axhline(a_true[int(name[1:]) - 1], color=color, ls="--", lw=1)
    ax.set(title=title, xlabel="t [s]", ylabel="estimate")
    ax.legend(fontsize="small", ncol=2)
    ax.grid(alpha=0.3)


def plot_friction(ax, run, joint):
    jp = run["learned"].get(f"joint{joint}")
    if not isinstance(jp, dict) or "rbf_coefficients_nm" not in jp:
        fail(f"learned_params.yaml: no RBF network for joint{joint}")
    v = np.linspace(jp["rbf_k_min"] / jp["rbf_h"], jp["rbf_k_max"] / jp["rbf_h"], 801)
    v = np.union1d(v, np.linspace(-0.05, 0.05, 401))  # resolve the hinge band
    f_hat, node_v, coeffs = learned_friction(jp, v)
    f_hat = f_hat + hinge_friction(run, jp, v)
    ax.plot(v, f_hat, color="C0", lw=1.8, label="learned $\\hat f$ + hinge")
    ax.plot(node_v, coeffs, "o", color="C0", ms=3)
    visited = (run["summary"].get("friction_velocity_range_rad_s") or {}).get(f"joint{joint}")
    if visited and None not in visited:
        ax.axvspan(*visited, color="C2", alpha=0.15, label="trained range")
    truth = true_friction(run, joint)
    if truth is not None:
        r = km_ratio(run, joint)
        label = "true (sim)" if r == 1.0 else f"true / Km ratio {r:.3f} (sim)"
        ax.plot(v, truth(v), "k--", lw=1.2, label=label)
    err = run["summary"].get("friction_error_pct_of_peak") or []
    outside = (run["summary"].get("friction_outside_stiction_band") or {})
    title = f"Joint {joint} learned friction"
    out_err = (outside.get("error_pct_of_peak") or [None, None])[joint - 1]
    dry = run["summary"].get("friction_error_outside_dry_band") or {}
    dry_err = (dry.get("error_pct_of_peak") or [None, None])[joint - 1]
    dry_band = (dry.get("band_rad_s") or [0, 0])[joint - 1]
    if out_err is not None and truth is not None:
        title += f"\n(error {out_err:.1f} % of peak outside |v| < {outside.get('band_rad_s', 0):g} rad/s)"
    elif dry_err is not None and dry_band and truth is not None:
        title += f"\n(error {dry_err:.1f} % of peak outside |v| < {dry_band:g} rad/s)"
    elif len(err) >= joint and err[joint - 1] is not None and truth is not None:
        title += f" (error {err[joint - 1]:.1f} % of peak in range)"
    ax.set(title=title, xlabel="velocity [rad/s]", ylabel="friction [N m]")
    ax.legend(fontsize="small", loc="upper left")
    ax.grid(alpha=0.3)


def plot_tracking(ax, control, summary, joint):
    ax.plot(control["t_s"], control[f"e{joint}_rad"] * 1e3, color=f"C{joint - 1}", lw=0.5)
    rms = summary.get("tracking_rms_rad") or []
    title = f"Joint {joint} tracking error"
    if len(rms) >= joint and rms[joint - 1] is not None:
        title += f" (RMS {rms[joint - 1] * 1e3:.3g} mrad)"
    ax.set(title=title, xlabel="t [s]", ylabel=f"e{joint} [mrad]")
    ax.grid(alpha=0.3)


def make_figure(run, logdir, out):
    params, summary = run["params"], run["summary"]
    names = [f"a{i}" for i in range(1, 10)]
    missing = [c for c in ["t_s"] + names if c not in params.columns]
    if missing:
        fail(f"params.csv: missing columns {', '.join(missing)}")
    significant = [n for n in (summary.get("significant_error_pct") or DEFAULT_SIGNIFICANT)
                   if n in names]
    others = [n for n in names if n not in significant]
    a_true, scaled = a_true_learnable(summary)
    truth = " (true / Km ratio dashed)" if scaled else " (true dashed)"

    fig = plt.figure(figsize=(14, 12), layout="constrained")
    grid = fig.add_gridspec(3, 10)  # top row 6:4, the joint rows 5:5
    plot_parameters(fig.add_subplot(grid[0, :6]), params, significant, a_true,
                    "Significant parameters " + ", ".join(significant)
                    + (truth if a_true else ""))
    plot_parameters(fig.add_subplot(grid[0, 6:]), params, others, a_true, "Other parameters")
    for j, cols in ((1, slice(0, 5)), (2, slice(5, 10))):
        plot_friction(fig.add_subplot(grid[1, cols]), run, j)
        plot_tracking(fig.add_subplot(grid[2, cols]), run["control"], summary, j)
    fig.suptitle(f"armd training run: {logdir}  (config {summary.get('config', '?')}, "
                 f"backend {summary.get('backend', '?')}, "
                 f"{summary.get('sim_time_s', float('nan')):.1f} s)")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def print_table(run):
    summary = run["summary"]
    a_hat = run["learned"].get("a_hat") or summary.get("a_hat")
    a_true, scaled = a_true_learnable(summary)
    if scaled:
        print("a_true in the controller's units (divided by the Km ratio)")
    significant = summary.get("significant_error_pct") or DEFAULT_SIGNIFICANT
    print(f"{'param':<7}{'a_hat':>12}{'a_true':>12}{'error %':>10}")
    for i, value in enumerate(a_hat, start=1):
        name = f"a{i}"
        mark = "*" if name in significant else " "
        if a_true is None:
            print(f"{name + mark:<7}{value:>12.5g}{'-':>12}{'-':>10}")
            continue
        truth = a_true[i - 1]
        err = 100 * (value - truth) / abs(truth) if truth else math.nan
        print(f"{name + mark:<7}{value:>12.5g}{truth:>12.5g}{err:>+10.2f}")
    print("* significant parameter")


def main():
    parser = logs.argument_parser(__doc__, "training.png")
    parser.add_argument("--print", action="store_true", dest="print_table",
                        help="also print final a_hat vs a_true with %% error")
    args = logs.parse_args(parser)
    run = load_run(args.logdir)
    out = args.output or args.logdir / "training.png"
    make_figure(run, args.logdir, out)
    print(f"wrote {out}")
    if args.print_table:
        print_table(run)


if __name__ == "__main__":
    main()
