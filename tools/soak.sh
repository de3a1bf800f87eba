#!/usr/bin/env bash
# A soak of the simulated daemon in real time (issue 11): runs config/sim_realtime.yaml
# until stopped, sends a random operator command (status, hold, retrain, estimate,
# save-params) every 0.5-3 s through `armd ctl`, samples the daemon's resident memory
# every 10 s, stops it after DURATION_S and reports: exit code, memory at start and end,
# rows written and dropped, deadline misses, faults, commands answered / refused.
#
#   tools/soak.sh [DURATION_S=3600] [OUT_DIR=logs/soak] [ARMD=build/armd]
set -euo pipefail
cd "$(dirname "$0")/.."
duration_s=${1:-3600}
out=${2:-logs/soak}
armd=${3:-build/armd}
rm -rf "$out"
mkdir -p "$out"
sock="$out/armd.sock"
"$armd" --config config/sim_realtime.yaml --log-dir "$out/run" --set "realtime.socket=$sock" \
  --set trajectory.phases.2.duration_s=0 --set realtime.hard_limit_us=10000000 \
  --set realtime.max_consecutive_misses=1000000 > "$out/daemon.txt" 2>&1 &
pid=$!
for _ in $(seq 100); do
  "$armd" ctl --socket "$sock" status > /dev/null 2>&1 && break
  sleep 0.1
done
rss() { awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2> /dev/null || echo 0; }
echo "t_s rss_kb" > "$out/rss.txt"
start=$(date +%s)
next_rss=0
declare -A answered=() refused=()
commands=(status hold retrain estimate save-params status)
while :; do
  now=$(( $(date +%s) - start ))
  (( now >= duration_s )) && break
  kill -0 "$pid" 2> /dev/null || { echo "the daemon exited early" >&2; break; }
  if (( now >= next_rss )); then
    echo "$now $(rss)" >> "$out/rss.txt"
    next_rss=$(( next_rss + 10 ))
  fi
  c=${commands[RANDOM % ${#commands[@]}]}
  if reply=$("$armd" ctl --socket "$sock" "$c" 2>&1); then
    answered[$c]=$(( ${answered[$c]:-0} + 1 ))
  else
    refused[$c]=$(( ${refused[$c]:-0} + 1 ))
    echo "$now $c: $reply" >> "$out/refused.txt"
  fi
  sleep "$(awk -v r=$RANDOM 'BEGIN {printf "%.2f", 0.5 + 2.5 * r / 32768}')"
done
echo "$(( $(date +%s) - start )) $(rss)" >> "$out/rss.txt"
"$armd" ctl --socket "$sock" stop > /dev/null 2>&1 || kill -TERM "$pid"
set +e
wait "$pid"
code=$?
set -e
{
  echo "exit code: $code"
  echo "rss first/last (kB): $(sed -n 2p "$out/rss.txt" | cut -d' ' -f2) / $(tail -1 "$out/rss.txt" | cut -d' ' -f2)"
  for c in "${!answered[@]}"; do echo "answered $c: ${answered[$c]}"; done
  for c in "${!refused[@]}"; do echo "refused $c: ${refused[$c]}"; done
  /usr/bin/python3 - "$out/run" << 'PY'
import json, sys
import pandas as pd
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
print("exit_reason:", s.get("exit_reason"))

for k in ("log", "timing", "fault", "stop", "memory", "cycles", "sim_time_s"):
    if k in s: print(k + ":", json.dumps(s[k]))
c = pd.read_csv(d + "/control.csv")
print("control.csv rows:", len(c), "t monotone:", bool((c["t_s"].diff().dropna() > 0).all()))
PY
} | tee "$out/report.txt"
