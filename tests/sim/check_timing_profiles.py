#!/usr/bin/env python3
"""CI's check of the PREEMPT_RT timing profile (issue 30) on the rig-like plant with the
rig's configs, in virtual time: tools/timing_spread.py's spread.json, train ->
estimate_dynamic in n realisations on the virtual clock and n under the profile.

One run against one run cannot tell the profile's effect from the realisation's: the
closed loop is chaotic, and starting the arm 1 nrad elsewhere (invisible to the encoders)
moves the virtual clock's own RMS y by a standard deviation of 11 % of its margin, RMS z
by 21 %, training a9 by 7 % (README, "Timing"). So the profile is judged on the means.

    check_timing_profiles.py SPREAD_JSON must   the issue's must: no must-level result's
                                                mean moves by more than 10 % of its margin
    check_timing_profiles.py SPREAD_JSON hold   the replay is real (p99 ~20 us, misses
                                                counted), every run completes, the
                                                training's means within 10 % of every
                                                margin, and every realisation of the
                                                dynamic estimation held to today's numbers
                                                (README, "Timing profiles")
"""
import json
import math
import pathlib
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
from timing_profiles import MUSTS  # noqa: E402

# The dynamic estimation under the profile, 8 realisations, 2026-12-22 (max 5.19 N, RMS
# <= 0.90 N, zero-force RMS <= 0.91 N, observer RMS <= 0.84 N, delay <= 7.7 ms, the worst
# of every axis and realisation): held so it cannot get worse.
HELD = {"max": 6.0, "rms": 0.95, "zero_rms": 0.95, "observer_rms": 0.90, "observer_delay_ms": 8.5}


def main():
    data, mode = json.loads(pathlib.Path(sys.argv[1]).read_text()), sys.argv[2]
    base, prof = data["runs"]["virtual"], data["runs"]["preempt_rt"]
    failures = []
    for runs, name in ((base, "virtual"), (prof, "preempt_rt")):
        for k, r in sorted(runs.items()):
            for task in ("train", "estimate_dynamic"):
                if r[task]["exit_code"] != 0:
                    failures.append(f"{name} r{k} {task}: exit {r[task]['exit_code']}")
    if len(base) < 2 or len(base) != len(prof):
        failures.append(f"{len(base)} virtual and {len(prof)} preempt_rt realisations (need as many, at least 2)")
    if failures:
        print("\n".join(failures))
        return 1
    for k, r in sorted(prof.items()):
        q = r["train"]["quantities"]
        print(f"preempt_rt r{k} training: wake-up p99 {q['wakeup_p99_us']:.1f} us, {q['misses']} misses")
        if not (18.0 <= q["wakeup_p99_us"] <= 22.0) or not q["misses"] > 0:
            failures.append(f"r{k}: the profile was not replayed (p99 should be ~20 us and some wake-ups beyond 50 us)")
    for (task, name), limit in sorted(MUSTS.items()):
        if task not in ("train", "estimate_dynamic"):
            continue
        b = [r[task]["quantities"].get(name) for r in base.values()]
        p = [r[task]["quantities"].get(name) for r in prof.values()]
        if None in b:
            continue
        mb = statistics.fmean(b)
        mp = statistics.fmean(p) if None not in p else math.nan
        margin = limit - abs(mb)
        ratio = abs(mp - mb) / margin if margin > 0 and not math.isnan(mp) else math.inf
        line = (f"{task} {name}: mean {mb:.3f} -> {mp:.3f} (must {limit}), {100 * ratio:.1f} % of the margin; "
                f"virtual sd {100 * statistics.stdev(b) / margin:.1f} %")
        print(line)
        if mode == "must" or task == "train":
            if ratio > 0.10:
                failures.append(line)
        else:
            key = name.rsplit("_", 1)[0] if name[-2:] in ("_x", "_y", "_z") else name
            worst = max(abs(v) for v in p)
            if worst > HELD[key]:
                failures.append(f"{line}; a realisation at {worst:.3f}, held at {HELD[key]}")
    print("\n".join(["FAILED:"] + failures) if failures else "all within")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
