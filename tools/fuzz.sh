#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang, ASan and UBSan in build-fuzz/ and
# runs each for FUZZ_SECONDS (default 60) from its seed corpus (tests/fuzz/corpus/<name>,
# plus the shipped configurations for the config loader). Prints executions and time per
# target. A crash is left in build-fuzz/artifacts/<name>/; copy it to
# tests/fuzz/regressions/<name>/ (after the fix) so every ctest run replays it.
# FUZZ_SEED (default 1) makes the test command's run repeatable: what passed here passes on
# CI unless CI's machine gets further in the same time. FUZZ_SEED=0 lets libFuzzer pick one
# (use it, with a longer FUZZ_SECONDS, to hunt for new bugs).
#
#   FUZZ_SECONDS=60 FUZZ_SEED=1 tools/fuzz.sh [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
seed=${FUZZ_SEED:-1}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(config learned_params force_csv command_line)
  [ -f /usr/include/mujoco/mujoco.h ] && targets+=(mjcf)  # the MJCF reader, where armd builds with MuJoCo
fi
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
  -DARMD_FUZZ=ON -DARMD_SANITIZE=address,undefined -DARMD_BUILD_BENCH=OFF -DARMD_WITH_COMEDI=OFF \
  "${launcher[@]}" > /dev/null
cmake --build build-fuzz -j "$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")
status=0
summary=()
for t in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$t
  artifacts=build-fuzz/artifacts/$t
  mkdir -p "$corpus" "$artifacts"
  cp -n tests/fuzz/corpus/"$t"/* "$corpus"/ 2> /dev/null || true
  [ -d tests/fuzz/regressions/"$t" ] && cp -n tests/fuzz/regressions/"$t"/* "$corpus"/ 2> /dev/null || true
  if [ "$t" = config ]; then cp -n config/sim*.yaml "$corpus"/; fi
  log=build-fuzz/fuzz_$t.log
  set +e
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    build-fuzz/tests/fuzz/fuzz_"$t" -max_total_time="$seconds" -seed="$seed" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$artifacts"/ "$corpus" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(awk '/stat::number_of_executed_units/ {print $NF}' "$log" | tail -1)
  rate=$(awk '/stat::average_exec_per_sec/ {print $NF}' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  line="fuzz_$t: ${seconds} s, ${execs:-?} executions (${rate:-?}/s), ${cov:-cov ?}, corpus $(ls "$corpus" | wc -l) inputs"
  if [ $rc -ne 0 ]; then
    line="$line: FAILED (exit $rc), see $log and $artifacts"
    tail -40 "$log"
    status=1
  fi
  summary+=("$line")
done
printf '%s\n' "${summary[@]}"
exit $status
