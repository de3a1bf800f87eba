#!/usr/bin/env python3
"""How far the rig-like training and dynamic estimation move between realisations that no
sensor can tell apart (issue 30): tools/timing_profiles.py compares one virtual-clock run
with one run under a profile, and the closed loop is chaotic (encoder quantisation, stiff
stiction), so a single pair mixes the profile's effect with the realisation's. Realisation
k starts the arm k-1 nrad off arm.home_position_rad on both joints (far inside one encoder
count, 1.1 urad: the controller sees the same first sample) and, under a profile, draws the
latencies with sim.timing.seed k. Each realisation runs train -> estimate_dynamic with the
rig's deadline policy, as timing_profiles.py does, the estimation loading its own training.

    tools/timing_spread.py [--armd build/armd] [--out runs/timing_spread] [--n 8]
        [--profiles virtual,preempt_rt] [--jobs 2]

Prints, per profile and must-level quantity, each realisation, the mean and the spread
(sample standard deviation), and for each profile against virtual the change of the mean
in % of the must's margin (from the virtual mean), with the virtual spread in % of that
margin beside it; writes OUT/spread.json. Run from the repository root.
"""
import argparse
import concurrent.futures
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from timing_profiles import MUSTS, PROFILES, RIG_LIMITS, quantities, task_args  # noqa: E402

HOME = (-1.1, -math.pi)  # config/plants/rig_like.yaml's initial_position_rad (the rig's home)
# Every must-level result of the two tasks (timing_profiles.py's MUSTS), training first.
QUANTITIES = sorted(((t, n) for t, n in MUSTS if t in ("train", "estimate_dynamic")), key=lambda k: (k[0] != "train", k))


def realisation(armd, out, profile, k):
    d = out / profile / f"r{k}"
    offset = (k - 1) * 1e-9
    extra = ["--set", f"sim.initial_position_rad=[{HOME[0] + offset!r}, {HOME[1] + offset!r}]"]
    if profile != "virtual":
        extra += ["--set", f"sim.timing.seed={k}"]
    result = {}
    learned = ""
    for task in ("train", "estimate_dynamic"):
        td = d / task
        args = [armd] + task_args("rig_like", task, learned) + PROFILES[profile] + RIG_LIMITS + extra
        args += ["--log-dir", str(td), "--replace"]
        p = subprocess.run(args, capture_output=True, text=True)
        summary = json.loads((td / "summary.json").read_text()) if (td / "summary.json").exists() else {}
        result[task] = {"exit_code": p.returncode, "quantities": quantities(task, summary)}
        learned = str(td / "learned_params.yaml")
    return profile, k, result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--armd", default="build/armd")
    ap.add_argument("--out", default="runs/timing_spread")
    ap.add_argument("--n", type=int, default=8)
    ap.add_argument("--profiles", default="virtual,preempt_rt")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    out, armd = pathlib.Path(a.out), os.path.abspath(a.armd)
    profiles = a.profiles.split(",")
    runs = {p: {} for p in profiles}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(realisation, armd, out, p, k) for p in profiles for k in range(1, a.n + 1)]
        for f in concurrent.futures.as_completed(futures):
            p, k, r = f.result()
            runs[p][k] = r
            codes = {t: r[t]["exit_code"] for t in r}
            print(f"{p} r{k}: exit {codes}", file=sys.stderr, flush=True)
    table = {}
    for p in profiles:
        table[p] = {}
        for task, name in QUANTITIES:
            values = [runs[p][k][task]["quantities"].get(name) for k in sorted(runs[p])]
            values = [v for v in values if v is not None]
            if not values:
                continue
            table[p][f"{task}.{name}"] = {"values": values, "mean": statistics.fmean(values),
                                          "sd": statistics.stdev(values) if len(values) > 1 else 0.0}
    (out / "spread.json").write_text(json.dumps({"n": a.n, "runs": runs, "table": table}, indent=1))
    print(f"| quantity | must | " + " | ".join(f"{p}: realisations; mean (sd)" for p in profiles) +
          " | " + " | ".join(f"{p} mean change, % of margin (virtual sd, % of margin)" for p in profiles if p != "virtual") + " |")
    print("|---|---|" + "---|" * (len(profiles) + len([p for p in profiles if p != "virtual"])))
    for task, name in QUANTITIES:
        key = f"{task}.{name}"
        if key not in table.get("virtual", {}):
            continue
        limit = MUSTS.get((task, name))
        cells = []
        for p in profiles:
            t = table[p].get(key)
            cells.append("—" if t is None else " / ".join(f"{v:.2f}" for v in t["values"]) + f"; {t['mean']:.3f} ({t['sd']:.3f})")
        changes = []
        base = table["virtual"][key]
        for p in profiles:
            if p == "virtual":
                continue
            t = table[p].get(key)
            if t is None or limit is None:
                changes.append("—")
                continue
            margin = limit - abs(base["mean"])
            changes.append(f"{100 * abs(t['mean'] - base['mean']) / margin:.1f} % ({100 * base['sd'] / margin:.1f} %)")
        print(f"| {key} | {limit if limit is not None else '—'} | " + " | ".join(cells) + " | " + " | ".join(changes) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
