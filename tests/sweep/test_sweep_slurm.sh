#!/bin/bash
# armd-sweep --slurm against a real single-node Slurm (issue 20): munged, slurmctld and slurmd
# started here as root on localhost from a slurm.conf in a temp dir (proctrack/linuxproc,
# RealMemory from `slurmd -C`, a temporary munge key), a 4-run sweep submitted with the
# generated submit.sh (the job array, then the collection job afterok), and results.csv checked.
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

# Four short training runs (20 s of (4-4): one period of its three sines), a grid over the
# noise seed and the plant's a8, so that the collected truth must follow the plant.
cat > "$T/spec.yaml" << EOF
base: [config/sim_train.yaml]
grid: true
set:
  trajectory.phases.1.duration_s: 20
vary:
  sim.seed: {grid: [1, 2]}
  sim.a_true.7: {grid: [0.9, 1.1], scale: true}
success: {param_tolerance: 0.05}
EOF
cd "$SRC" || fail "cannot cd to $SRC"
"$SRC/tools/armd-sweep" "$T/spec.yaml" --out "$T/sweep" --slurm --jobs 2 --armd "$ARMD" || fail "armd-sweep --slurm failed"
for f in sweep.sbatch collect.sbatch submit.sh manifest.json manifest.csv; do
  [ -f "$T/sweep/$f" ] || fail "no $f"
done
grep -q '^#SBATCH --array=0-3%2$' "$T/sweep/sweep.sbatch" || fail "sweep.sbatch has no --array=0-3%2: $(cat "$T/sweep/sweep.sbatch")"
grep -q 'dependency=afterok' "$T/sweep/submit.sh" || fail "submit.sh does not make the collection depend on the array"
[ ! -e "$T/sweep/runs/0000" ] || fail "--slurm ran something locally"

submitted=$(sh "$T/sweep/submit.sh") || { show_logs; fail "submit.sh failed: $submitted"; }
echo "$submitted"
ARRAY=$(echo "$submitted" | sed -n 's/^array \([0-9]*\), collection \([0-9]*\)$/\1/p')
COLLECT=$(echo "$submitted" | sed -n 's/^array \([0-9]*\), collection \([0-9]*\)$/\2/p')
[ -n "$ARRAY" ] && [ -n "$COLLECT" ] || fail "cannot read the job ids from: $submitted"

job_state() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | sort -u | tr '\n' ' '; }
start=$SECONDS
while :; do
  state=$(job_state "$COLLECT")
  case "$state" in
    "COMPLETED ") break ;;
    *FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      show_logs; scontrol show job "$ARRAY"; fail "the collection job $COLLECT ended $state" ;;
  esac
  if [ $((SECONDS - start)) -gt $TIMEOUT_S ]; then
    show_logs; scontrol show job "$ARRAY"; scontrol show job "$COLLECT"; fail "not done in ${TIMEOUT_S} s (collection: $state)"
  fi
  sleep 1
done
echo "array $ARRAY: $(job_state "$ARRAY"); collection $COLLECT: COMPLETED after $((SECONDS - start)) s"
[ "$(job_state "$ARRAY")" = "COMPLETED " ] || fail "array tasks not all COMPLETED: $(job_state "$ARRAY")"

# The array's outputs, as the collection job read them.
/usr/bin/python3 - "$T/sweep" "$NODE" << 'EOF' || { cat "$T/sweep/slurm/collect.out"; fail "results.csv"; }
import csv, json, os, sys
out, node = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(os.path.join(out, "results.csv"))))
assert len(rows) == 4, f"{len(rows)} rows"
assert [(r["sim.seed"], r["sim.a_true.7"]) for r in rows] == [("1", "0.9"), ("1", "1.1"), ("2", "0.9"), ("2", "1.1")], rows
for i, r in enumerate(rows):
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
    assert os.path.isfile(os.path.join(out, "slurm", f"run_{i}.out")), f"no slurm/run_{i}.out"
# the noise seed does not reach training: same a8 factor, same learned a_hat to the last digit
assert rows[0]["a_hat.a9"] == rows[2]["a_hat.a9"] and rows[1]["a_hat.a9"] == rows[3]["a_hat.a9"], rows
assert os.path.getsize(os.path.join(out, "success_by_factor.png")) > 10000
assert "4 runs, 4 ran, 0 succeeded" in open(os.path.join(out, "slurm", "collect.out")).read()
print("results.csv: 4 rows from the array, exit 0, scores present")
EOF
echo "PASS"
