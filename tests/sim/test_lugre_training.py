#!/usr/bin/env python3
"""The rig's training on the LuGre plant (issue 28): it completes and its scores are
finite numbers. A smoke test, not a must: the controller is not yet tuned for this plant.

    test_lugre_training.py ARMD SOURCE_DIR
"""
import json
import math
import subprocess
import sys
import tempfile


def main():
    armd, source = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as d:
        run = subprocess.run([armd, "--config", "config/train.yaml", "--config", "config/plants/rig_like_lugre.yaml",
                              "--log-dir", d + "/train"], cwd=source, capture_output=True, text=True)
        if run.returncode != 0:
            print(run.stdout[-3000:], run.stderr[-3000:])
            return 1
        with open(d + "/train/summary.json") as f:
            s = json.load(f)
    numbers = list(s["significant_error_pct"].values()) + list(s["friction_error_pct_of_peak"])
    print("exit_reason", s["exit_reason"], "significant_error_pct", s["significant_error_pct"],
          "friction_error_pct_of_peak", s["friction_error_pct_of_peak"])
    ok = s["exit_reason"] == "completed" and all(math.isfinite(x) for x in numbers)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
