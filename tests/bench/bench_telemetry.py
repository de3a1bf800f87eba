#!/usr/bin/env python3
"""Telemetry's cost to the control thread (issue 21): config/sim_realtime.yaml, paced in
real time on the SCHED_FIFO thread (when permitted), run alternately with telemetry off and
on (telemetry.udp at --rate Hz to a listener in this process), --reps times each, in ABBA
order (off on, on off, ...) so that a drift of the machine falls on both settings alike.

For every run: the control thread's wake-up latency p50 / p99 / p99.9 / max and its
deadline misses (summary.json "timing"), and for telemetry on the datagrams sent, dropped
and received. Then per setting the median of each percentile and its spread (min..max)
across the repetitions of that setting, and the difference of the medians against that
spread: "within noise" means |median(on) - median(off)| <= the larger of the two spreads.

    tests/bench/bench_telemetry.py [--armd build/armd] [--reps 4] [--duration 20] [--rate 100]
    cmake --build build --target armd_bench_telemetry      # the same, with the defaults

Not a pass/fail test (this 2-core VM is no RT target: its tails are noisy); it prints
numbers to judge, and exits 1 only if a run fails or telemetry did not flow.
"""
import argparse
import itertools
import json
import os
import pathlib
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

KEYS = ("p50", "p99", "p99.9", "max")


class Listener:
    """Counts (and parses) the datagrams on a free localhost port, as PlotJuggler would receive them."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.received = 0
        self.bad = 0
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while self.running:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            self.received += 1
            try:
                if len(data) >= 2048 or "t_s" not in json.loads(data):
                    self.bad += 1
            except ValueError:
                self.bad += 1

    def stop(self):
        time.sleep(0.2)
        self.running = False
        self.thread.join()
        self.sock.close()


def rank_test(off, on):
    """The share of (off, on) pairs in which on is larger (ties count half: 0.5 = no shift),
    and the exact two-sided permutation p-value of that statistic (Mann-Whitney U) over
    every split of the pooled runs into two groups of these sizes."""
    def share(a, b):
        return sum(1.0 if y > x else 0.5 if y == x else 0.0 for x in a for y in b) / (len(a) * len(b))
    observed = share(off, on)
    pooled = off + on
    extreme = total = 0
    for idx in itertools.combinations(range(len(pooled)), len(off)):
        a = [pooled[i] for i in idx]
        b = [pooled[i] for i in range(len(pooled)) if i not in idx]
        total += 1
        if abs(share(a, b) - 0.5) >= abs(observed - 0.5) - 1e-12:
            extreme += 1
    return observed, extreme / total


def run_once(args, out, name, telemetry):
    log_dir = out / name
    cmd = [args.armd, "--config", "config/sim_realtime.yaml", "--log-dir", str(log_dir),
           "--set", f"run.max_duration_s={args.duration}",
           "--set", f"realtime.socket={out / 'armd.sock'}",
           # Relaxed so that one of this VM's 10-100 ms tails does not end the run (exit 4).
           "--set", "realtime.hard_limit_us=10000000", "--set", "realtime.max_consecutive_misses=1000000"]
    listener = None
    if telemetry:
        listener = Listener()
        cmd += ["--set", "telemetry.udp.enabled=true", "--set", f"telemetry.udp.rate_hz={args.rate}",
                "--set", f"telemetry.udp.port={listener.port}"]
    with open(out / f"{name}.log", "w") as log:
        rc = subprocess.call(cmd, cwd=args.source, stdout=log, stderr=subprocess.STDOUT)
    if listener:
        listener.stop()
    if rc != 0:
        raise SystemExit(f"{name}: armd exited {rc}; see {out / (name + '.log')}")
    summary = json.loads((log_dir / "summary.json").read_text())
    timing = summary["timing"]
    row = {"name": name, "telemetry": telemetry,
           "realtime_scheduling": timing.get("realtime_scheduling"),
           "deadline_misses": timing.get("deadline_misses"),
           "samples": timing["wakeup_latency_us"]["samples"],
           "compute_p99": timing["compute_us"]["p99"]}
    for k in KEYS:
        row[k] = timing["wakeup_latency_us"][k]
    if telemetry:
        udp = summary["telemetry"]["udp"]
        row.update(sent=udp["datagrams_sent"], dropped=udp["datagrams_dropped"], received=listener.received,
                   bad=listener.bad, max_bytes=udp["max_datagram_bytes"])
    return row


def main():
    here = pathlib.Path(__file__).resolve().parents[2]
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--armd", default=str(here / "build" / "armd"))
    p.add_argument("--source", default=str(here), help="the source tree (config/ is read from it)")
    p.add_argument("--reps", type=int, default=4, help="runs of each setting")
    p.add_argument("--duration", type=float, default=20.0, help="seconds per run (run.max_duration_s)")
    p.add_argument("--rate", type=float, default=100.0, help="telemetry.udp.rate_hz")
    p.add_argument("--out", help="keep the runs here (default: a temporary directory, removed)")
    p.add_argument("--json", help="write the rows and the verdict to this file")
    args = p.parse_args()

    out = pathlib.Path(args.out) if args.out else pathlib.Path(tempfile.mkdtemp(prefix="armd_bench_telemetry_"))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    try:
        for rep in range(args.reps):
            order = (False, True) if rep % 2 == 0 else (True, False)
            for telemetry in order:
                name = f"rep{rep + 1}_{'on' if telemetry else 'off'}"
                print(f"running {name} ({args.duration:g} s) ...", file=sys.stderr, flush=True)
                rows.append(run_once(args, out, name, telemetry))
    finally:
        if not args.out:
            shutil.rmtree(out, ignore_errors=True)

    print(f"\nconfig/sim_realtime.yaml, {args.duration:g} s per run, telemetry {args.rate:g} Hz; "
          f"wake-up latency of the control thread in us (summary.json timing.wakeup_latency_us)\n")
    print(f"{'run':<10} {'sched':<6} {'p50':>7} {'p99':>7} {'p99.9':>8} {'max':>9} {'misses':>7} "
          f"{'cmp p99':>8}  telemetry")
    for r in rows:
        tel = (f"sent {r['sent']} dropped {r['dropped']} received {r['received']} (bad {r['bad']}, "
               f"<= {r['max_bytes']} B)" if r["telemetry"] else "off")
        sched = "FIFO" if r["realtime_scheduling"] else "other"
        print(f"{r['name']:<10} {sched:<6} {r['p50']:7.1f} {r['p99']:7.1f} {r['p99.9']:8.1f} {r['max']:9.1f} "
              f"{r['deadline_misses']:7d} {r['compute_p99']:8.1f}  {tel}")

    verdict = {}
    print(f"\n{'':<10} {'median off':>11} {'spread off':>17} {'median on':>10} {'spread on':>17} "
          f"{'on - off':>9}  {'P(on>off)':>9} {'p':>6}  within noise")
    for k in KEYS:
        off = [r[k] for r in rows if not r["telemetry"]]
        on = [r[k] for r in rows if r["telemetry"]]
        m_off, m_on = statistics.median(off), statistics.median(on)
        spread = max(max(off) - min(off), max(on) - min(on))
        within = abs(m_on - m_off) <= spread
        share, p_value = rank_test(off, on)
        verdict[k] = {"median_off": m_off, "median_on": m_on, "min_off": min(off), "max_off": max(off),
                      "min_on": min(on), "max_on": max(on), "difference": m_on - m_off, "within_noise": within,
                      "share_on_greater": share, "rank_test_p": p_value}
        print(f"{k:<10} {m_off:11.1f} {f'{min(off):.1f}..{max(off):.1f}':>17} {m_on:10.1f} "
              f"{f'{min(on):.1f}..{max(on):.1f}':>17} {m_on - m_off:+9.1f}  {share:9.2f} {p_value:6.3f}  "
              f"{'yes' if within else 'NO'}")
    print("\nwithin noise: |median(on) - median(off)| <= the larger spread across repetitions. P(on>off): the "
          "share of\n(off, on) pairs in which on is larger (0.5 = no shift); p: its exact two-sided permutation "
          "p-value.")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"rows": rows, "verdict": verdict}, indent=2) + "\n")
    flowed = all(r["sent"] > 0 and r["received"] > 0 and r["bad"] == 0 for r in rows if r["telemetry"])
    if not flowed:
        print("telemetry did not flow in every 'on' run", file=sys.stderr)
    return 0 if flowed else 1


if __name__ == "__main__":
    sys.exit(main())
