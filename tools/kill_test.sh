#!/usr/bin/env bash
# SIGKILL at random moments (issue 11): runs armd again and again into one log directory
# (with --replace), kills it with SIGKILL after a random delay, and checks what is left:
# every CSV parses with pandas and at most its last row is cut, every learned-parameter
# file loads with armd's own loader (or is absent), no summary.json after a kill, and no
# output older than the run that was killed (nothing stale looks current).
#
#   tools/kill_test.sh [KILLS_PER_CLOCK=12] [OUT_DIR=logs/kill_test] [ARMD=build/armd]
# Half of the kills hit virtual-clock training runs, half real-time daemon runs. Exit 0 if
# every check passed.
set -euo pipefail
cd "$(dirname "$0")/.."
per_clock=${1:-12}
out=${2:-logs/kill_test}
armd=${3:-build/armd}
rm -rf "$out"
mkdir -p "$out"
run_dir="$out/run"
failures=0
report="$out/report.txt"
: > "$report"
for clock in virtual realtime; do
  for i in $(seq "$per_clock"); do
    if [ "$clock" = virtual ]; then
      args=(--config config/sim_estimate_stationary.yaml)
      delay=$(awk -v r=$RANDOM 'BEGIN {printf "%.3f", 0.05 + 4.0 * r / 32768}')
    else
      args=(--config config/sim_realtime.yaml --set trajectory.phases.2.duration_s=0
            --set realtime.hard_limit_us=10000000 --set realtime.max_consecutive_misses=1000000
            --set "realtime.socket=$out/armd.sock" --set run.params_log_period_s=0.5)
      delay=$(awk -v r=$RANDOM 'BEGIN {printf "%.3f", 0.05 + 6.0 * r / 32768}')
    fi
    start_ns=$(date +%s%N)
    "$armd" "${args[@]}" --log-dir "$run_dir" --replace > "$out/last.txt" 2>&1 &
    pid=$!
    saver=""
    if [ "$clock" = realtime ]; then  # learned_params.yaml being rewritten when the kill comes
      ( while kill -0 "$pid" 2> /dev/null; do "$armd" ctl --timeout 500 --socket "$out/armd.sock" save-params > /dev/null 2>&1; sleep 0.1; done ) &
      saver=$!
    fi
    sleep "$delay"
    killed=1
    kill -KILL "$pid" 2> /dev/null || killed=0  # it may have finished already
    set +e
    wait "$pid"
    code=$?
    set -e
    [ "$killed" = 1 ] && [ "$code" != 137 ] && killed=0
    [ -n "$saver" ] && wait "$saver" 2> /dev/null || true
    verdict=$(/usr/bin/python3 - "$run_dir" "$start_ns" "$killed" "$armd" << 'PY'
import glob, os, subprocess, sys
import pandas as pd
d, start_ns, killed, armd = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4]
problems = []
for name in ("control.csv", "params.csv"):
    p = os.path.join(d, name)
    if not os.path.exists(p):
        continue
    text = open(p).read()
    lines = text.split("\n")
    if text and not text.endswith("\n"):
        lines = lines[:-1]  # the cut last row: the one row a kill may lose
    else:
        lines = lines[:-1]
    if not lines:
        continue
    columns = lines[0].count(",")
    bad = [k for k, l in enumerate(lines) if l.count(",") != columns]
    if bad:
        problems.append(f"{name}: incomplete rows at {bad[:3]}")
    try:
        pd.read_csv(p, nrows=None, skipfooter=0 if text.endswith("\n") else 1, engine="python" if not text.endswith("\n") else "c")
    except Exception as e:
        problems.append(f"{name}: pandas: {e}")
for p in glob.glob(os.path.join(d, "learned_params*.yaml")):
    r = subprocess.run([armd, "--config", "config/sim_train.yaml", "--set", f"params.load={p}", "--check"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        problems.append(f"{os.path.basename(p)} does not load: {r.stdout[-300:]}{r.stderr[-300:]}")
if killed and os.path.exists(os.path.join(d, "summary.json")):
    problems.append("summary.json present after a SIGKILL")
# No mixing: either the killed run never reached the directory (all files older), or every
# file in it is this run's.
# previous/ holds the earlier run's learned parameters, moved there by --replace (issue 18).
files = [p for p in glob.glob(os.path.join(d, "*")) if os.path.basename(p) != "previous"]
older = [os.path.basename(p) for p in files if os.stat(p).st_mtime_ns < start_ns - 10_000_000]
if older and len(older) != len(files):
    problems.append(f"files of an earlier run beside this run's: {older}")
print("ok" if not problems else "; ".join(problems))
PY
)
    rows=$( [ -f "$run_dir/control.csv" ] && wc -l < "$run_dir/control.csv" || echo 0)
    line="$clock kill $i after ${delay}s: $( [ "$killed" = 1 ] && echo killed || echo "exited $code first"), control.csv lines $rows: $verdict"
    echo "$line" | tee -a "$report"
    [ "$verdict" = ok ] || failures=$((failures + 1))
  done
done
echo "failures: $failures" | tee -a "$report"
[ "$failures" = 0 ]
