#!/bin/bash
# armd-sweep --slurm against a real single-node Slurm (issue 20): munged, slurmctld and slurmd
# started here as root on localhost from a slurm.conf in a temp dir (proctrack/linuxproc,
# RealMemory from `slurmd -C`, a temporary munge key, MaxArraySize=4), a 6-run sweep in a
# directory with a space in its name submitted with the generated submit.sh (two job arrays
# below MaxArraySize, the second after the first, then the collection job afterany), and
# results.csv and failed.txt checked: run 4's armd is SIGKILLed (exit.json says so), run 5's
# whole task is SIGKILLed (only Slurm's record says so); the collection still runs, names
# both by manifest index and exits 6; keep: summary dropped the other runs' control.csv. A
# re-submission then redoes runs 4 and 5 only (one array at offset 4) and collects with 0.
# The daemons are stopped on every exit (trap). Exit 77 (CTest SKIP) only when Slurm cannot
# start here, saying why.
#   tests/sweep/test_sweep_slurm.sh ARMD_BINARY SOURCE_DIR
set -u
ARMD=$1
SRC=$2
SKIP=77
TIMEOUT_S=100

skip() { echo "SKIP: $*"; exit $SKIP; }
fail() { echo "FAIL: $*"; exit 1; }

for cmd in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
  command -v "$cmd" > /dev/null || skip "$cmd is not installed (Debian packages slurm-wlm and munge)"
done
[ "$(id -u)" = 0 ] || skip "slurmctld and slurmd are started as root here; running as $(id -un)"
[ -x "$ARMD" ] || fail "$ARMD is not an executable armd"

T=$(mktemp -d /tmp/armd_slurm_XXXXXX)
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill "$pid" 2> /dev/null; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null
  done
  rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
show_logs() { for f in "$T"/*.log; do echo "--- $f"; tail -n 15 "$f"; done; }

# munge with its own key and socket, not the system's.
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged --foreground --force --socket="$T/munge.socket" --key-file="$T/munge.key" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munged.seed" > "$T/munged.out.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$T/munge.socket" ] && break; sleep 0.1; done
[ -S "$T/munge.socket" ] || { show_logs; skip "munged did not start"; }

read -r CTLD_PORT SLURMD_PORT < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
NODE=$(hostname -s)
# The node as slurmd sees it (CPUs, sockets, cores, RealMemory), without the UpTime line.
NODE_LINE=$(slurmd -C | head -n 1)
case "$NODE_LINE" in NodeName=*RealMemory=*) ;; *) skip "slurmd -C gave no node line: $NODE_LINE" ;; esac
mkdir -p "$T/state" "$T/spool"
cat > "$T/slurm.conf" << EOF
ClusterName=armdtest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge.socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
SchedulerParameters=sched_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=600
MaxArraySize=4
$NODE_LINE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf

slurmctld -D -i -f "$SLURM_CONF" > "$T/slurmctld.out.log" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" > "$T/slurmd.out.log" 2>&1 &
PIDS+=($!)
up=0
for _ in $(seq 150); do
  state=$(sinfo -h -n "$NODE" -o %T 2> /dev/null)
  case "$state" in idle*|mix*) up=1; break ;; esac
  for pid in "${PIDS[@]}"; do kill -0 "$pid" 2> /dev/null || { show_logs; skip "a Slurm daemon exited at start"; }; done
  sleep 0.2
done
[ $up = 1 ] || { show_logs; skip "the node did not become idle in 30 s (state '$state')"; }
echo "slurm up: node $NODE ($NODE_LINE), ports $CTLD_PORT/$SLURMD_PORT"

# Six short training runs (20 s of (4-4): one period of its three sines), a grid over the
# noise seed and the plant's a8, so that the collected truth must follow the plant. The
# armd is a wrapper that SIGKILLs itself in run 4, and in run 5 SIGKILLs its armd-sweep
# --task (the Slurm task's own process) and then itself.
cat > "$T/spec.yaml" << EOF
base: [config/sim_train.yaml]
grid: true
keep: summary
set:
  trajectory.phases.1.duration_s: 20
vary:
  sim.seed: {grid: [1, 2, 3]}
  sim.a_true.7: {grid: [0.9, 1.1], scale: true}
success: {param_tolerance: 0.05}
EOF
KILLING_ARMD="$T/killing armd"
cat > "$KILLING_ARMD" << EOF
#!/bin/sh
case "\$*" in
  *runs/0004/log*) kill -KILL \$\$ ;;
  *runs/0005/log*) kill -KILL \$PPID; kill -KILL \$\$ ;;
esac
exec "$ARMD" "\$@"
EOF
chmod +x "$KILLING_ARMD"
OUT="$T/my sweep"
cd "$SRC" || fail "cannot cd to $SRC"
"$SRC/tools/armd-sweep" "$T/spec.yaml" --out "$OUT" --slurm --jobs 2 --armd "$KILLING_ARMD" 2> "$T/slurm_write.txt" ||
  { cat "$T/slurm_write.txt"; fail "armd-sweep --slurm failed"; }
grep -q 'in 2 array(s) below MaxArraySize 4 (scontrol show config)' "$T/slurm_write.txt" ||
  fail "MaxArraySize not read from scontrol show config: $(cat "$T/slurm_write.txt")"
for f in sweep_0.sbatch sweep_1.sbatch collect.sbatch submit.sh manifest.json manifest.csv; do
  [ -f "$OUT/$f" ] || fail "no $f"
done
grep -q '^#SBATCH --array=0-3%2$' "$OUT/sweep_0.sbatch" || fail "sweep_0.sbatch has no --array=0-3%2: $(cat "$OUT/sweep_0.sbatch")"
grep -q '^#SBATCH --array=0-1%2$' "$OUT/sweep_1.sbatch" || fail "sweep_1.sbatch has no --array=0-1%2: $(cat "$OUT/sweep_1.sbatch")"
grep -q 'dependency=afterany' "$OUT/submit.sh" || fail "submit.sh does not make the collection depend on the arrays"
[ ! -e "$OUT/runs/0000" ] || fail "--slurm ran something locally"

submitted=$(sh "$OUT/submit.sh") || { show_logs; fail "submit.sh failed: $submitted"; }
echo "$submitted"
ARRAY0=$(echo "$submitted" | sed -n 's/^arrays \([0-9]*\) \([0-9]*\), collection \([0-9]*\)$/\1/p')
ARRAY1=$(echo "$submitted" | sed -n 's/^arrays \([0-9]*\) \([0-9]*\), collection \([0-9]*\)$/\2/p')
COLLECT=$(echo "$submitted" | sed -n 's/^arrays \([0-9]*\) \([0-9]*\), collection \([0-9]*\)$/\3/p')
[ -n "$ARRAY0" ] && [ -n "$ARRAY1" ] && [ -n "$COLLECT" ] || fail "cannot read the job ids from: $submitted"

job_state() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '; }
start=$SECONDS
while :; do
  state=$(job_state "$COLLECT")
  case "$state" in
    "FAILED ") break ;;  # exit 6: the collection ran and found the killed runs
    *COMPLETED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      show_logs; cat "$OUT/slurm/collect.out"; fail "the collection job $COLLECT ended $state, not FAILED (exit 6)" ;;
  esac
  if [ $((SECONDS - start)) -gt $TIMEOUT_S ]; then
    show_logs; scontrol show job "$ARRAY0"; scontrol show job "$ARRAY1"; scontrol show job "$COLLECT"
    fail "not done in ${TIMEOUT_S} s (collection: $state)"
  fi
  sleep 1
done
echo "arrays $ARRAY0: $(job_state "$ARRAY0")$ARRAY1: $(job_state "$ARRAY1")collection $COLLECT: FAILED after $((SECONDS - start)) s"
scontrol show job "$COLLECT" | grep -q 'ExitCode=6:0' ||
  fail "collection exit code: $(scontrol show job "$COLLECT" | grep -o ' ExitCode=[0-9:]*')"
[ "$(job_state "$ARRAY0")" = "COMPLETED " ] || fail "array $ARRAY0's tasks not all COMPLETED: $(job_state "$ARRAY0")"
[ "$(job_state "$ARRAY1")" = "FAILED " ] || fail "array $ARRAY1's tasks not both FAILED: $(job_state "$ARRAY1")"

# The arrays' outputs, as the collection job read them.
/usr/bin/python3 - "$OUT" "$NODE" "$ARRAY1" << 'EOF' || { cat "$OUT/slurm/collect.out"; fail "results.csv"; }
import csv, json, os, sys
out, node, array1 = sys.argv[1], sys.argv[2], sys.argv[3]
rows = list(csv.DictReader(open(os.path.join(out, "results.csv"))))
assert len(rows) == 6, f"{len(rows)} rows"
assert [(r["sim.seed"], r["sim.a_true.7"]) for r in rows] == [
    ("1", "0.9"), ("1", "1.1"), ("2", "0.9"), ("2", "1.1"), ("3", "0.9"), ("3", "1.1")], rows
failed = open(os.path.join(out, "failed.txt")).read().splitlines()
assert "2 of 6 runs failed" in failed[0] and "(runs 4-5)" in failed[0], failed
assert failed[1] == "run 4 (runs/0004): armd killed by signal 9 (SIGKILL): no summary.json", failed
assert failed[2].startswith("run 5 (runs/0005): no exit record (not run, or its task was killed before armd-sweep "
                            f"recorded the exit); Slurm: job {array1}_1 FAILED, killed by signal 9 (SIGKILL)"), failed
assert len(failed) == 3, failed
collect_out = open(os.path.join(out, "slurm", "collect.out")).read()
assert "run 4 (runs/0004): armd killed by signal 9 (SIGKILL)" in collect_out, collect_out
assert "6 runs, 4 ran, 0 succeeded" in collect_out, collect_out
for name in ("task_0_0", "task_0_1", "task_0_2", "task_0_3", "task_4_0", "task_4_1"):
    assert os.path.isfile(os.path.join(out, "slurm", name + ".out")), f"no slurm/{name}.out"
for i, r in enumerate(rows[:4]):
    assert r["exit_code"] == "0" and r["exit_reason"] == "completed", r
    # the truth scored is the plant's: a8 = -3.104 x the factor
    assert abs(float(r["a_true.a8"]) - (-3.104 * float(r["sim.a_true.7"]))) < 1e-12, r
    for p in ("a1", "a3", "a8", "a9"):
        float(r[f"error_pct.{p}"]), float(r[f"a_hat.{p}"])
    # 20 s of training is far from converged (a9 is off by tens of per cent): not a success,
    # and the cause names the parameters
    assert r["success"] == "False" and "a9" in r["missed"] and "tolerance 5 %" in r["failure_cause"], r
    assert 22.4 < float(r["sim_time_s"]) < 22.6, r["sim_time_s"]  # 0.5 + 20 + 2 s
    run = json.load(open(os.path.join(out, "runs", f"{i:04d}", "exit.json")))
    assert run["exit_code"] == 0 and run["host"].split(".")[0] == node, run
    # keep: summary: the task dropped control.csv, and only it
    log = os.path.join(out, "runs", f"{i:04d}", "log")
    assert [d["file"] for d in run["dropped"]] == ["log/control.csv"] and run["dropped"][0]["bytes"] > 100000, run
    assert not os.path.exists(os.path.join(log, "control.csv")), log
    assert all(os.path.isfile(os.path.join(log, n)) for n in ("summary.json", "effective_config.yaml",
                                                            "learned_params.yaml", "params.csv")), os.listdir(log)
# the noise seed does not reach training: same a8 factor, same learned a_hat to the last digit
assert rows[0]["a_hat.a9"] == rows[2]["a_hat.a9"] and rows[1]["a_hat.a9"] == rows[3]["a_hat.a9"], rows
assert os.path.getsize(os.path.join(out, "success_by_factor.png")) > 10000
print("results.csv: 6 rows from two arrays, 4 with exit 0 and scores; failed.txt names runs 4 and 5")
EOF

# A re-submission redoes the two killed runs, and only them (the armd no longer kills):
# one array at offset 4, then a collection that finds every summary and exits 0.
printf '#!/bin/sh\nexec "%s" "$@"\n' "$ARMD" > "$KILLING_ARMD"
"$SRC/tools/armd-sweep" "$T/spec.yaml" --out "$OUT" --slurm --jobs 2 --armd "$KILLING_ARMD" 2> "$T/slurm_write.txt" ||
  { cat "$T/slurm_write.txt"; fail "the re-submission's armd-sweep --slurm failed"; }
grep -q '2 of 6 runs in 1 array(s) below MaxArraySize 4' "$T/slurm_write.txt" || fail "re-submission: $(cat "$T/slurm_write.txt")"
[ ! -e "$OUT/sweep_1.sbatch" ] || fail "the earlier second array's script was left behind"
grep -q '^#SBATCH --array=0-1%2$' "$OUT/sweep_0.sbatch" || fail "re-submission's array: $(cat "$OUT/sweep_0.sbatch")"
grep -q '"$((4 + SLURM_ARRAY_TASK_ID))"' "$OUT/sweep_0.sbatch" || fail "re-submission's offset: $(cat "$OUT/sweep_0.sbatch")"
submitted=$(sh "$OUT/submit.sh") || { show_logs; fail "submit.sh failed: $submitted"; }
echo "$submitted"
COLLECT=$(echo "$submitted" | sed -n 's/^arrays \([0-9]*\), collection \([0-9]*\)$/\2/p')
[ -n "$COLLECT" ] || fail "cannot read the job ids from: $submitted"
start=$SECONDS
while :; do
  state=$(job_state "$COLLECT")
  case "$state" in
    "COMPLETED ") break ;;
    *FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      show_logs; cat "$OUT/slurm/collect.out"; fail "the re-submission's collection $COLLECT ended $state" ;;
  esac
  [ $((SECONDS - start)) -le $TIMEOUT_S ] || { show_logs; fail "re-submission not done in ${TIMEOUT_S} s ($state)"; }
  sleep 1
done
echo "re-submission: collection $COLLECT COMPLETED after $((SECONDS - start)) s"
grep -qx '.*: every one of the 6 runs has a summary.json' "$OUT/failed.txt" || fail "failed.txt: $(cat "$OUT/failed.txt")"
/usr/bin/python3 - "$OUT" << 'EOF' || fail "results.csv after the re-submission"
import csv, os, sys
rows = list(csv.DictReader(open(os.path.join(sys.argv[1], "results.csv"))))
assert [r["exit_code"] for r in rows] == ["0"] * 6, [r["exit_code"] for r in rows]
# seed 3 trains as seeds 1 and 2 do (the seed does not reach training)
assert rows[4]["a_hat.a9"] == rows[0]["a_hat.a9"] and rows[5]["a_hat.a9"] == rows[1]["a_hat.a9"], rows
assert not any(os.path.exists(os.path.join(sys.argv[1], "runs", f"{i:04d}", "log", "control.csv")) for i in range(6))
print("results.csv: 6 rows, exit 0, runs 4 and 5 redone")
EOF
echo "PASS"
