#!/usr/bin/env bash
# Runs each libFuzzer target (tests/fuzz) for FUZZ_SECONDS (default 25) from its seed corpus
# (tests/fuzz/corpus/<name>, its kept regressions, plus the shipped configurations for the
# config loader), built with clang, ASan and UBSan in the one instrumented build, build-san/
# (tools/san_build.sh; the sanitizer tests come from the same build). As many targets run at
# once as there are cores (each fuzzer is one process on one core), so the wall time is
# about FUZZ_SECONDS x targets / cores. Prints executions and coverage per target. A crash is
# left in build-san/artifacts/<name>/; copy it to tests/fuzz/regressions/<name>/ (after the
# fix) so every ctest run replays it.
# FUZZ_SEED (default 1) makes the test command's run repeatable: what passed here passes on
# CI unless CI's machine gets further in the same time. FUZZ_SEED=0 lets libFuzzer pick one
# (use it, with a longer FUZZ_SECONDS, to hunt for new bugs). .ci/run fuzzes longer.
#
#   FUZZ_SECONDS=25 FUZZ_SEED=1 FUZZ_JOBS=$(nproc) tools/fuzz.sh [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-25}
seed=${FUZZ_SEED:-1}
jobs=${FUZZ_JOBS:-$(nproc)}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(config learned_params force_csv command_line)
  [ -f /usr/include/mujoco/mujoco.h ] && targets+=(mjcf)  # the MJCF reader, where armd builds with MuJoCo
fi
bash tools/san_build.sh fuzz

# One target: its run into build-san/fuzz_<name>.log, its summary line into .../fuzz_<name>.line.
fuzz_one() {
  local t=$1 corpus=build-san/corpus/$1 artifacts=build-san/artifacts/$1 log=build-san/fuzz_$1.log rc=0
  mkdir -p "$corpus" "$artifacts"
  cp -n tests/fuzz/corpus/"$t"/* "$corpus"/ 2> /dev/null || true
  [ -d tests/fuzz/regressions/"$t" ] && cp -n tests/fuzz/regressions/"$t"/* "$corpus"/ 2> /dev/null || true
  # The shipped sim configs extend config/sim/base.yaml: seeded as armd composes them (one
  # self-contained document each), where an armd binary is built.
  local armd=build-san/armd; [ -x "$armd" ] || armd=build/armd
  if [ "$t" = config ] && [ -x "$armd" ]; then
    for c in config/sim_*.yaml; do
      [ -e "$corpus/$(basename "$c")" ] || "$armd" config --print "$c" > "$corpus/$(basename "$c")" 2> /dev/null || true
    done
  fi
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    build-san/tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -seed="$seed" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts"/ "$corpus" > "$log" 2>&1 || rc=$?
  local execs rate cov
  execs=$(awk '/stat::number_of_executed_units/ {print $NF}' "$log" | tail -1)
  rate=$(awk '/stat::average_exec_per_sec/ {print $NF}' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
  local line="fuzz_$t: ${seconds} s, ${execs:-?} executions (${rate:-?}/s), ${cov:-cov ?}, corpus $(ls "$corpus" | wc -l) inputs"
  [ $rc -ne 0 ] && line="$line: FAILED (exit $rc), see $log and $artifacts"
  echo "$line" > build-san/fuzz_"$t".line
  return $rc
}

status=0
running=0
for t in "${targets[@]}"; do
  rm -f build-san/fuzz_"$t".line
  fuzz_one "$t" &
  running=$((running + 1))
  if [ $running -ge "$jobs" ]; then
    wait -n || status=1
    running=$((running - 1))
  fi
done
while [ $running -gt 0 ]; do
  wait -n || status=1
  running=$((running - 1))
done
for t in "${targets[@]}"; do
  line=$(cat build-san/fuzz_"$t".line 2> /dev/null || echo "fuzz_$t: no result")
  case "$line" in *FAILED*|*"no result"*) tail -40 build-san/fuzz_"$t".log; status=1 ;; esac
done
for t in "${targets[@]}"; do cat build-san/fuzz_"$t".line 2> /dev/null || echo "fuzz_$t: no result"; done
exit $status
