#!/usr/bin/env bash
# armd ctl watch in a tmux pane against the simulated daemon paced in real time
# (config/sim_realtime.yaml, cut to 8 s): the pane is read back twice, 1 s apart; both
# screens must show every section, and the time, the tracking error and the wake-up count
# must differ between them. Usage: test_ctl_watch_tmux.sh ARMD REPO
set -euo pipefail
armd=$1
repo=$2
if ! command -v tmux > /dev/null; then
  if [[ ${CI:-} == true ]]; then echo "FAIL: tmux is not installed (tools/test.sh installs it)"; exit 1; fi
  echo "SKIP: tmux is not installed"; exit 77
fi
work=$(mktemp -d)
session=armd-watch-$$
cleanup() {
  tmux kill-session -t "$session" 2> /dev/null || true
  [[ -n ${daemon:-} ]] && kill "$daemon" 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
sock=$work/armd.sock
"$armd" --config "$repo/config/sim_realtime.yaml" --log-dir "$work/logs" \
  --set "realtime.socket=$sock" --set run.max_duration_s=8 > "$work/armd.out" 2>&1 &
daemon=$!
for _ in $(seq 100); do [[ -S $sock ]] && break; sleep 0.1; done
[[ -S $sock ]] || { echo "FAIL: no command socket"; cat "$work/armd.out"; exit 1; }

tmux new-session -d -s "$session" -x 110 -y 40 "$armd ctl watch --socket $sock; sleep 30"
sleep 2
tmux capture-pane -p -t "$session" > "$work/screen1"
sleep 1
tmux capture-pane -p -t "$session" > "$work/screen2"
echo "--- screen 1"; cat "$work/screen1"
echo "--- screen 2"; cat "$work/screen2"

fail=0
for screen in "$work/screen1" "$work/screen2"; do
  for part in "phase " "tracking error e" "a_hat" "a9" "estimate (main)" "estimate (shadow)" "sensor (JR3)" \
              "truth (simulated)" "wake-up p50" "p99" "misses"; do
    grep -qF "$part" "$screen" || { echo "FAIL: '$part' not on $(basename "$screen")"; fail=1; }
  done
done
for what in "t [0-9.]* s" "tracking error e" "over [0-9]* cycles"; do
  a=$(grep -o -m1 "$what.*" "$work/screen1" || true)
  b=$(grep -o -m1 "$what.*" "$work/screen2" || true)
  if [[ -z $a || $a == "$b" ]]; then echo "FAIL: '$what' did not change: '$a' / '$b'"; fail=1; fi
done
t1=$(grep -o -m1 "t [0-9.]* s" "$work/screen1" | awk '{print $2}')
t2=$(grep -o -m1 "t [0-9.]* s" "$work/screen2" | awk '{print $2}')
# Read 1 s apart on a 10 Hz stream: the run time moved by about 1 s.
awk -v a="$t1" -v b="$t2" 'BEGIN { d = b - a; exit !(d > 0.5 && d < 1.6) }' ||
  { echo "FAIL: t moved from $t1 to $t2 s in 1 s"; fail=1; }
wait "$daemon"
rc=$?
daemon=
[[ $rc -eq 0 ]] || { echo "FAIL: armd exited $rc"; tail -5 "$work/armd.out"; fail=1; }
exit $fail
