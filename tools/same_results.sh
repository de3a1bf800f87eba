#!/usr/bin/env bash
# Runs every shipped virtual-time configuration (and the rig's own configs composed with
# the rig-like and MuJoCo plants) with one armd binary into OUT/<name>/, so that two
# binaries' outputs can be compared file by file (tools/same_results.py). Used to show a
# refactoring changes no result (issue 20).
#
#   tools/same_results.sh ARMD OUT
set -euo pipefail
cd "$(dirname "$0")/.."
armd=$1
out=$2
mkdir -p "$out"
run() {  # name, then armd arguments
  local name=$1; shift
  "$armd" "$@" --log-dir "$out/$name" --replace > "$out/$name.stdout" 2> "$out/$name.stderr" || echo $? > "$out/$name.rc"
}
for c in config/sim_*.yaml config/mujoco_*.yaml; do
  name=$(basename "$c" .yaml)
  [ "$name" = sim_realtime ] && continue  # paced by the wall clock: not repeatable
  run "$name" --config "$c"
done
plant=config/plants/rig_like.yaml
run rig_train --config config/train.yaml --config $plant
params=$out/rig_train/learned_params.yaml
run rig_estimate --config config/estimate.yaml --config $plant --config config/experiments/estimate_pushes.yaml --set params.load=$params
run rig_estimate_dynamic --config config/estimate_dynamic.yaml --config $plant --config config/experiments/estimate_dynamic_pushes.yaml --set params.load=$params
run rig_compliance --config config/compliance.yaml --config $plant --config config/experiments/compliance_push.yaml --set params.load=$params
run rig_collision --config config/estimate_dynamic.yaml --config $plant --config config/experiments/collision.yaml --set params.load=$params
run rig_training_push --config config/train.yaml --config $plant --config config/experiments/training_push.yaml
