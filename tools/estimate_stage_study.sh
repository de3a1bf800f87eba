#!/usr/bin/env bash
# Runs config/sim_estimate_hardware_like.yaml with and without the thesis's threshold and
# low-velocity average stages and prints what they do to the zero-force estimate and what
# they cost while a force acts (thesis Section 4.4.2). Usage: tools/estimate_stage_study.sh [OUTDIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-logs/estimate_stage_study}
armd=${ARMD:-build/armd}
cfg=config/sim_estimate_hardware_like.yaml
run() {  # name, --set arguments...
  local name=$1; shift
  "$armd" --config "$cfg" --log-dir "$out/$name" --replace "$@" > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
}
mkdir -p "$out"
run stages_on &
run stages_off --set estimator.threshold.enabled=false --set estimator.low_velocity_average.enabled=false &
run threshold_only --set estimator.low_velocity_average.enabled=false &
wait
/usr/bin/python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
rows = [("stages_on", "threshold + low-velocity average"), ("threshold_only", "threshold only"),
        ("stages_off", "neither")]
fmt = lambda v: " ".join(f"{x:5.2f}" for x in v)
print(f"{'variant':34} {'estimator':9} {'zero-force RMS x y z [N]':26} {'error RMS under force [N]':26} {'max [N]':20} delay")
for name, label in rows:
    f = json.load(open(f"{out}/{name}/summary.json"))["force_estimate"]
    for which in ("main", "shadow"):
        s = f[which]
        print(f"{label:34} {s['estimator']:9} {fmt(s['zero_force_rms_n']):26} {fmt(s['nonzero_force_rms_n']):26} "
              f"{fmt(s['max_n']):20} {s['delay_ms']:5.1f} ms")
PY
