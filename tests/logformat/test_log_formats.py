#!/usr/bin/python3
"""The log formats armd writes against docs/log_formats.md (issue 21, item 2).

  tests/logformat/test_log_formats.py ARMD_BINARY SOURCE_DIR [--doc FILE] [--keep DIR]

Runs armd on short simulated runs of each kind (training on the idealised and the rig-like
plant with validation, estimation against the truth and against the simulated JR3,
compliance with a push and against the wall, a collision, the real-time daemon shortened,
a deadline stop that writes fault_ring.csv), then compares, both ways:

  - every column of control.csv, params.csv and fault_ring.csv with the rows of the
    document's table for that file (each written column documented, in the documented
    order; each documented column written);
  - every key path of every summary.json with the rows of the summary.json table (each
    written key documented; each key documented as written "always" present in every
    run; a conditional key may be absent from all of them).

Every failure names the column or key, the file and the run. --doc checks another copy of
the document (to see the test fail); --keep keeps the runs' directories.
"""

import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

DOC_FILES = ("control.csv", "params.csv", "fault_ring.csv", "summary.json")


# --- the document ------------------------------------------------------------------------

def cells(line):
    """The cells of a markdown table row (escaped pipes \\| kept inside a cell)."""
    body = line.strip()
    if body.startswith("|"):
        body = body[1:]
    if body.endswith("|"):
        body = body[:-1]
    parts = re.split(r"(?<!\\)\|", body)
    return [p.strip() for p in parts]


class DocRow:
    def __init__(self, name, file, index, conditional, line):
        self.name = name
        self.file = file
        self.index = index          # position in its table
        self.conditional = conditional
        self.line = line
        self.pattern = "<" in name
        if file == "summary.json":
            piece = r"[^.]+"         # a placeholder is one key
        else:
            piece = r"-?[0-9]+"      # a placeholder in a column name is an integer
        regex = "".join(piece if part.startswith("<") else re.escape(part)
                        for part in re.split(r"(<[^>]+>)", name) if part)
        self.regex = re.compile("^" + regex + "$")

    def matches(self, name):
        return self.regex.match(name) is not None


def parse_doc(path):
    """{file: [DocRow]} from the tables under '## <file>' headings."""
    rows = {f: [] for f in DOC_FILES}
    problems = []
    section = None
    written_col = None
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    for number, line in enumerate(lines, 1):
        heading = re.match(r"^##\s+(\S+)\s*$", line)
        if heading:
            section = heading.group(1) if heading.group(1) in DOC_FILES else None
            written_col = None
            continue
        if line.startswith("#"):
            section = None if line.startswith("## ") else section
            continue
        if section is None or not line.lstrip().startswith("|"):
            continue
        row = cells(line)
        first = row[0] if row else ""
        m = re.fullmatch(r"`([^`]+)`", first)
        if not m:
            # A table's header row: where the "written" column is.
            lowered = [c.lower() for c in row]
            if "written" in lowered:
                written_col = lowered.index("written")
            continue
        name = m.group(1)
        conditional = False
        if section == "summary.json":
            if written_col is None or written_col >= len(row):
                problems.append(f"{path}:{number}: summary.json row `{name}` has no 'written' cell")
                continue
            conditional = row[written_col].strip() != "always"
        if any(r.name == name for r in rows[section]):
            problems.append(f"{path}:{number}: `{name}` is listed twice under {section}")
            continue
        rows[section].append(DocRow(name, section, len(rows[section]), conditional, number))
    for f in DOC_FILES:
        if not rows[f]:
            problems.append(f"{path}: no table rows under '## {f}'")
    return rows, problems


# --- what armd wrote ---------------------------------------------------------------------

def key_paths(obj, prefix=""):
    """Every key path of a JSON document: objects and their keys as dotted paths, the
    elements of an array of objects as path[].key; other arrays and scalars are leaves."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            path = f"{prefix}.{k}" if prefix else k
            out.append(path)
            out.extend(key_paths(v, path))
    elif isinstance(obj, list) and obj and all(isinstance(e, dict) for e in obj):
        for element in obj:
            out.extend(key_paths(element, prefix + "[]"))
    return out


def csv_header(path):
    with open(path, newline="", encoding="utf-8") as f:
        return next(csv.reader(f))


# --- the runs ----------------------------------------------------------------------------

def runs(work):
    """(name, [args], expected exit code, keys the run is there to write)."""
    rig_train = os.path.join(work, "train_rig_like")
    return [
        ("train_sim",
         ["--config", "config/sim_train.yaml", "--set", "trajectory.phases.1.duration_s=20"],
         0, ["excitation.<phase>.min_eigenvalue", "timing.compute_us.includes"]),
        ("train_rig_like",
         ["--config", "config/train.yaml", "--config", "config/plants/rig_like.yaml",
          "--set", "trajectory.phases.1.duration_s=20", "--set", "trajectory.phases.3.duration_s=10",
          "--set", "trajectory.phases.4.duration_s=10", "--set", "trajectory.phases.5.duration_s=1"],
         0, ["validation.phases.<phase>", "hinge.positive_nm", "a_true_controller_units"]),
        ("estimate_stationary",
         ["--config", "config/sim_estimate_stationary.yaml", "--set", "trajectory.phases.1.duration_s=20",
          "--set", "trajectory.phases.3.duration_s=8",
          "--set", "sim.external_force.pushes=[{start_s: 26, direction: [1, 0, 0], peak_n: 20, rise_s: 0.3, hold_s: 1}]"],
         0, ["force_estimate.main.samples", "force_estimate.shadow.delay_ms"]),
        ("estimate_sensor",
         ["--config", "config/estimate.yaml", "--config", "config/plants/rig_like.yaml",
          "--config", "config/experiments/estimate_pushes.yaml",
          "--set", "params.load=" + os.path.join(rig_train, "learned_params.yaml"),
          "--set", "run.max_duration_s=16"],
         0, ["force_estimate.truth.main.rms_n", "force_estimate.truth.shadow.rms_n"]),
        ("compliance",
         ["--config", "config/sim_compliance_sensor.yaml", "--set", "trajectory.phases.1.duration_s=20",
          "--set", "trajectory.phases.3.duration_s=14",
          "--set", "sim.external_force.pushes=[{start_s: 27, direction: [0, 1, 0], peak_n: 6, rise_s: 0.3, hold_s: 4}]"],
         0, ["compliance.pushes[].deflection_error_pct", "compliance.no_push_limit_cycle.limit_cycle"]),
        ("wall",
         ["--config", "config/sim_wall.yaml", "--set", "trajectory.phases.1.duration_s=20",
          "--set", "trajectory.phases.4.duration_s=4"],
         0, ["compliance.wall.settled_force_n"]),
        ("collision",  # 60 s of training: detection arms after 30 s below every threshold
         ["--config", "config/sim_collision.yaml", "--set", "trajectory.phases.1.duration_s=60",
          "--set", "trajectory.phases.3.duration_s=10",
          "--set", "sim.external_force.pushes=[{start_s: 72, direction: [0.396, 0.682, 0.615], peak_n: 20, "
                   "rise_s: 0.02, hold_s: 0.2}]"],
         0, ["collision.events[].latency_ms"]),
        ("realtime",
         ["--config", "config/sim_realtime.yaml", "--set", "trajectory.phases.0.settle_s=0.1",
          "--set", "trajectory.phases.1.duration_s=2",
          "--set", "trajectory.phases.1.joint1=[{amplitude_rad: 0.05, frequency_hz: 0.5}]",
          "--set", "trajectory.phases.1.joint2=[{amplitude_rad: 0.05, frequency_hz: 0.5}]",
          "--set", "trajectory.phases.2.duration_s=0.5", "--set", "sim.external_force.pushes=[]",
          "--set", "realtime.socket=" + os.path.join(work, "armd.sock"),
          # Only the formats are checked: no deadline stop when ctest loads the machine.
          "--set", "realtime.hard_limit_us=5000000", "--set", "realtime.max_consecutive_misses=1000000",
          # The telemetry block (to the default port: whether anyone listens does not matter).
          "--set", "telemetry.udp.enabled=true"],
         0, ["timing.wakeup_latency_us.p99", "memory.rss_max_mib", "telemetry.udp.datagrams_sent"]),
        ("fault",
         ["--config", "config/sim_train.yaml", "--set", "trajectory.phases.1.duration_s=20",
          "--set", "sim.faults=[{type: stall, time_s: 3, duration_s: 0.03}]"],
         4, ["fault", "stop"]),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("armd")
    ap.add_argument("source_dir")
    ap.add_argument("--doc", help="the document to check (default SOURCE_DIR/docs/log_formats.md)")
    ap.add_argument("--keep", help="run in this directory and keep it")
    args = ap.parse_args()
    armd = os.path.abspath(args.armd)
    doc_path = args.doc or os.path.join(args.source_dir, "docs", "log_formats.md")
    doc, problems = parse_doc(doc_path)
    failures = list(problems)
    by_run = {}  # message -> runs it holds for

    def fail(message, run):
        by_run.setdefault(message, []).append(run)

    if args.keep:
        work = os.path.abspath(args.keep)
        os.makedirs(work, exist_ok=True)
    else:
        work = tempfile.mkdtemp(prefix="armd-logformat-")
    started = time.monotonic()
    csv_seen = {f: [] for f in DOC_FILES if f.endswith(".csv")}  # file -> [(run, header)]
    summaries = []  # (run, [paths])
    try:
        for name, extra, expected_code, wanted in runs(work):
            log_dir = os.path.join(work, name)
            cmd = [armd] + extra + ["--log-dir", log_dir, "--replace"]
            t0 = time.monotonic()
            r = subprocess.run(cmd, cwd=args.source_dir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, timeout=120)
            print(f"run {name}: exit {r.returncode} in {time.monotonic() - t0:.1f} s")
            if r.returncode != expected_code:
                failures.append(f"run {name}: exit {r.returncode}, expected {expected_code}: {' '.join(cmd)}\n"
                                + "\n".join(r.stdout.splitlines()[-15:]))
                continue
            for f in csv_seen:
                path = os.path.join(log_dir, f)
                if os.path.exists(path):
                    csv_seen[f].append((name, csv_header(path)))
            summary_path = os.path.join(log_dir, "summary.json")
            if not os.path.exists(summary_path):
                failures.append(f"run {name}: no summary.json")
                continue
            with open(summary_path, encoding="utf-8") as fh:
                paths = key_paths(json.load(fh))
            summaries.append((name, paths))
            # The run still writes what it is in the list for (a shortened run that lost
            # its push or its event would check nothing).
            for w in wanted:
                row = next((r for r in doc["summary.json"] if r.name == w), None)
                hit = any(row.matches(p) for p in paths) if row else w in paths
                if not hit:
                    failures.append(f"run {name}: summary.json has no `{w}`, which this run is meant to write")
        if not csv_seen["fault_ring.csv"]:
            failures.append("no run wrote fault_ring.csv (the fault run should)")

        # CSVs, both ways, and the order.
        for f, seen in csv_seen.items():
            rows = doc[f]
            for run, header in seen:
                if len(set(header)) != len(header):
                    dup = sorted({c for c in header if header.count(c) > 1})
                    fail(f"{f}: repeated columns {dup}", run)
                last = -1
                matched = set()
                for column in header:
                    row = next((r for r in rows if not r.pattern and r.name == column), None)
                    row = row or next((r for r in rows if r.pattern and r.matches(column)), None)
                    if row is None:
                        fail(f"{f}: column `{column}` is not in the document", run)
                        continue
                    matched.add(row.name)
                    if row.index < last:
                        fail(f"{f}: column `{column}` comes after a column the document lists after it "
                             f"(its row: line {row.line})", run)
                    last = max(last, row.index)
                for row in rows:
                    if row.name not in matched:
                        fail(f"{f}: documented column `{row.name}` (line {row.line}) is not in the header", run)

        # summary.json, both ways.
        rows = doc["summary.json"]
        used = set()
        for run, paths in summaries:
            present = set()
            for p in paths:
                hits = [r for r in rows if r.matches(p)]
                exact = [r for r in hits if not r.pattern]
                hits = exact or hits
                if not hits:
                    fail(f"summary.json: key `{p}` is not in the document", run)
                for r in hits:
                    present.add(r.name)
                    used.add(r.name)
            for r in rows:
                if not r.conditional and r.name not in present:
                    fail(f"summary.json: `{r.name}` is documented as written always (line {r.line}) but is missing",
                         run)
        for r in rows:
            if r.name not in used and not r.conditional:
                failures.append(f"summary.json: `{r.name}` (line {r.line}) is written by none of the runs")
        unused = [r.name for r in rows if r.name not in used and r.conditional]
        if unused:
            print(f"conditional keys none of these runs wrote ({len(unused)}): " + ", ".join(unused))
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)

    for message, where in by_run.items():
        failures.append(f"{message} (runs: {', '.join(where)})")
    checked = sum(len(s) for s in csv_seen.values())
    print(f"{len(summaries)} summaries and {checked} CSV headers checked against {doc_path} "
          f"in {time.monotonic() - started:.1f} s")
    if failures:
        print(f"FAIL: {len(failures)} problem(s)")
        for f in failures:
            print("  " + f)
        return 1
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
