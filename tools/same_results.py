#!/usr/bin/env python3
"""Compares two output trees of tools/same_results.sh file by file: every CSV and the
learned parameters byte for byte, summary.json key by key except what measures the
machine (timing, wall time, memory). Prints each difference; exit 1 if any.

    tools/same_results.py BEFORE AFTER
"""
import json
import pathlib
import sys

# summary.json keys that measure the machine, not the run.
MACHINE_KEYS = {"timing", "wall_time_s"}


def flatten(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            if k in MACHINE_KEYS:
                continue
            yield from flatten(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, node


def main():
    before, after = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    problems = 0
    runs = sorted(p for p in before.iterdir() if p.is_dir())
    for run in runs:
        other = after / run.name
        rc_a, rc_b = (run.parent / f"{run.name}.rc"), (after / f"{run.name}.rc")
        code_a = rc_a.read_text().strip() if rc_a.exists() else "0"
        code_b = rc_b.read_text().strip() if rc_b.exists() else "0"
        if code_a != code_b:
            print(f"{run.name}: exit {code_a} -> {code_b}")
            problems += 1
        files = sorted(p.relative_to(run) for p in run.rglob("*") if p.is_file())
        same = skipped = 0
        for rel in files:
            a, b = run / rel, other / rel
            if not b.exists():
                print(f"{run.name}/{rel}: missing after")
                problems += 1
                continue
            if rel.name == "summary.json":
                ja, jb = dict(flatten(json.loads(a.read_text()))), dict(flatten(json.loads(b.read_text())))
                for k in sorted(set(ja) | set(jb)):
                    if ja.get(k, "<absent>") != jb.get(k, "<absent>"):
                        print(f"{run.name}/summary.json {k}: {ja.get(k, '<absent>')} -> {jb.get(k, '<absent>')}")
                        problems += 1
            elif rel.name in ("effective_config.yaml", ".armd-manifest"):
                skipped += 1  # its paths name the output tree; the manifest, inodes and times
                continue
            elif a.read_bytes() != b.read_bytes():
                print(f"{run.name}/{rel}: differs")
                problems += 1
                continue
            same += 1
        print(f"{run.name}: {same} of {len(files) - skipped} files identical ({skipped} naming paths or inodes not compared)")
    print("no differences" if problems == 0 else f"{problems} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
