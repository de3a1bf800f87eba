#!/usr/bin/python3
"""The tools keep armd's promises (issue 29): the output rule (tools/armd_outputs.py) in
armd-report, armd-sweep and the plot scripts; every size bounded; the exit contract (2 with
the file and the key for bad input, 1 only for targets missed, never a traceback), checked
by feeding corrupt JSON, YAML and CSV to armd-report and armd-sweep.

  tests/tools/test_tools_contract.py ARMD_BINARY SOURCE_DIR
"""
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

ARMD = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else ""
SRC = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else ""
REPORT = os.path.join(SRC, "tools", "armd-report")
SWEEP = os.path.join(SRC, "tools", "armd-sweep")
PLOT = os.path.join(SRC, "tools", "plot_training.py")
PYTHON = "/usr/bin/python3"  # the tools' interpreter (Debian's matplotlib & co)
FUZZ_CASES = 15              # per corrupted file kind; random.Random(29): the same cases every run


def tool(*cmd, timeout=120):
    r = subprocess.run([PYTHON, *cmd], cwd=SRC, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


class ToolsContract(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="armd_tools_contract_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        r = subprocess.run([ARMD, "--config", "config/sim_train.yaml", "--set", "trajectory.phases.1.duration_s=4",
                            "--set", "trajectory.phases.2.duration_s=2", "--log-dir", cls.run_dir],
                           cwd=SRC, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def copy_run(self, name):
        d = os.path.join(self.tmp, name)
        shutil.copytree(self.run_dir, d)
        return d

    def read(self, path):
        with open(path, "rb") as f:
            return f.read()

    def assertBadInput(self, code, err, *named):
        self.assertEqual(code, 2, err)
        self.assertNotIn("Traceback", err)
        for text in named:
            self.assertIn(text, err)

    # ------------------------------------------------------------ the output rule

    def test_report_never_follows_a_symlink_nor_overwrites_a_run_file(self):
        d = self.copy_run("rule")
        mine = os.path.join(self.tmp, "users_file.txt")
        with open(mine, "w") as f:
            f.write("the user's\n")
        os.symlink(mine, os.path.join(d, "report.html"))
        code, _, err = tool(REPORT, d, "--no-figures")
        self.assertBadInput(code, err, os.path.join(d, "report.html"), "symbolic link")
        self.assertEqual(self.read(mine), b"the user's\n")
        os.unlink(os.path.join(d, "report.html"))
        # --out onto the run's own outputs: refused, the files unchanged (main: destroyed).
        for name in ("summary.json", "control.csv", "summary.html", "params.csv", "effective_config.yaml"):
            before = {n: self.read(os.path.join(d, n)) for n in ("summary.json", "control.csv")}
            code, _, err = tool(REPORT, d, "--no-figures", "--out", os.path.join(d, name))
            self.assertBadInput(code, err, d)
            self.assertEqual(before, {n: self.read(os.path.join(d, n)) for n in before}, name)
        # A file no tool wrote is not overwritten; the report's own files are, on a re-run.
        with open(os.path.join(d, "notes.html"), "w") as f:
            f.write("notes\n")
        code, _, err = tool(REPORT, d, "--no-figures", "--out", os.path.join(d, "notes.html"))
        self.assertBadInput(code, err, "notes.html", "no armd tool wrote it")
        self.assertEqual(self.read(os.path.join(d, "notes.html")), b"notes\n")
        for _ in range(2):
            code, _, err = tool(REPORT, d, "--no-figures")
            self.assertIn(code, (0, 1), err)
        manifest = json.loads(self.read(os.path.join(d, ".armd-derived.json")))["files"]
        self.assertEqual(sorted(manifest), ["report.html", "report.json"])
        self.assertEqual(manifest["report.html"]["size"], os.path.getsize(os.path.join(d, "report.html")))
        # Changed since the report wrote it: no longer the report's to overwrite.
        with open(os.path.join(d, "report.html"), "a") as f:
            f.write("edited by hand\n")
        code, _, err = tool(REPORT, d, "--no-figures")
        self.assertBadInput(code, err, "report.html", "changed since")
        # The plot scripts keep the same rule.
        os.symlink(mine, os.path.join(d, "training.png"))
        code, _, err = tool(PLOT, d)
        self.assertBadInput(code, err, "training.png", "symbolic link")
        self.assertEqual(self.read(mine), b"the user's\n")

    def test_sweep_refuses_a_directory_it_did_not_make_and_a_file(self):
        spec = os.path.join(self.tmp, "spec.yaml")
        with open(spec, "w") as f:
            f.write("base: [config/sim_train.yaml]\nsamples: 2\nseed: 1\nvary:\n  sim.seed: {choice: [1, 2]}\n")
        users = os.path.join(self.tmp, "users_dir")
        os.makedirs(os.path.join(users, "runs", "0000"))
        for name, text in (("results.csv", "mine\n"), ("report.txt", "mine\n"), ("runs/0000/notes.txt", "notes\n")):
            with open(os.path.join(users, name), "w") as f:
                f.write(text)
        code, _, err = tool(SWEEP, spec, "--out", users, "--armd", ARMD)
        self.assertBadInput(code, err, users, "did not create")
        for name, text in (("results.csv", b"mine\n"), ("report.txt", b"mine\n"), ("runs/0000/notes.txt", b"notes\n")):
            self.assertEqual(self.read(os.path.join(users, name)), text)
        self.assertEqual(sorted(os.listdir(users)), ["report.txt", "results.csv", "runs"])
        code, _, err = tool(SWEEP, spec, "--out", spec, "--armd", ARMD)  # main: a traceback
        self.assertBadInput(code, err, spec, "not a directory")
        # A directory it made is its own: the same sweep again is accepted.
        own = os.path.join(self.tmp, "own_sweep")
        for _ in range(2):
            code, _, err = tool(SWEEP, spec, "--out", own, "--armd", ARMD, "--slurm")
            self.assertEqual(code, 0, err)

    # ------------------------------------------------------------ sizes

    def test_sweep_samples_times_grid_is_capped_before_any_work(self):
        spec = os.path.join(self.tmp, "huge.yaml")
        for plan in ("samples: 1000000000\nseed: 1\nvary:\n  sim.seed: {choice: [1, 2]}\n",
                     "samples: 1000\nseed: 1\nvary:\n  sim.seed: {grid: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]}\n"
                     "  controller.gamma.0: {uniform: [900, 1100]}\n"
                     "  run.rate_hz: {grid: [1000, 2000, 3000, 500, 750, 1500, 2500, 1200, 900, 800]}\n"):
            with open(spec, "w") as f:
                f.write("base: [config/sim_train.yaml]\n" + plan)
            start = time.monotonic()
            code, _, err = tool(SWEEP, spec, "--out", os.path.join(self.tmp, "huge"), "--armd", ARMD, timeout=30)
            self.assertLess(time.monotonic() - start, 10.0)  # main: 1.65 GB after 12 s, and growing
            self.assertBadInput(code, err, spec, "samples", "more than armd-sweep's cap of 100000")
            self.assertFalse(os.path.exists(os.path.join(self.tmp, "huge")))

    def test_report_refuses_a_broken_last_row_and_flags_a_short_control_csv(self):
        d = self.copy_run("truncated")
        path = os.path.join(d, "control.csv")
        data = self.read(path)
        lines = data.split(b"\n")
        # Cut off in the middle of a row: refused (main: a report of part of the run, no word).
        with open(path, "wb") as f:
            f.write(b"\n".join(lines[: len(lines) // 2]) + b"\n" + lines[len(lines) // 2][:7])
        code, _, err = tool(REPORT, d, "--no-figures", "--out", os.path.join(self.tmp, "t1.html"))
        self.assertBadInput(code, err, path, "cut off")
        # Garbage appended after whole rows: refused.
        with open(path, "wb") as f:
            f.write(b"\n".join(lines[: len(lines) // 2]) + b"\n" + b"\x00garbage,1,2\n")
        code, _, err = tool(REPORT, d, "--no-figures", "--out", os.path.join(self.tmp, "t2.html"))
        self.assertBadInput(code, err, path, "broken")
        # Whole rows, but ending at 40 % of the run: the page and report.json say so.
        with open(path, "wb") as f:
            f.write(b"\n".join(lines[: int(len(lines) * 0.4)]) + b"\n")
        out = os.path.join(self.tmp, "t3.html")
        code, _, err = tool(REPORT, d, "--out", out)
        self.assertIn(code, (0, 1), err)
        page = self.read(out).decode()
        self.assertIn("id='control-damaged'", page)
        self.assertIn("damaged or truncated", page)
        side = json.loads(self.read(os.path.join(self.tmp, "t3.json")))
        self.assertIn("control.csv ends at t = ", side["runs"][0]["control_damaged"])

    # ------------------------------------------------------------ exit contract

    def test_a_wrong_typed_summary_value_is_exit_2_naming_file_and_key(self):
        d = self.copy_run("typed")
        path = os.path.join(d, "summary.json")
        summary = json.loads(self.read(path))
        for key, value in (("sim_time_s", "long"), ("training_phase", [1]), ("force_estimate", 3),
                           ("config_files", {"a": 1}), ("timing", "fast")):
            with open(path, "w") as f:
                json.dump({**summary, key: value}, f)
            code, _, err = tool(REPORT, d, "--out", os.path.join(self.tmp, "typed.html"))
            self.assertBadInput(code, err, path, f"key {key}")

    def corrupt(self, rng, data):
        """One random corruption of a file's bytes: truncation, a flipped byte, garbage, a
        value replaced in a JSON or YAML text."""
        choice = rng.randrange(5)
        if choice == 0 and data:
            return data[: rng.randrange(len(data))]
        if choice == 1 and data:
            i = rng.randrange(len(data))
            return data[:i] + bytes([rng.randrange(256)]) + data[i + 1:]
        if choice == 2:
            i = rng.randrange(len(data) + 1)
            return data[:i] + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))) + data[i:]
        if choice == 3:
            tokens = [b"null", b"[]", b"{}", b'"x"', b"-1e999", b"true", b"[[[[", b"1"]
            for _ in range(3):
                for sep in (b": ", b":"):
                    i = data.find(sep, rng.randrange(len(data) + 1))
                    if i >= 0:
                        j = i + len(sep)
                        end = min([k for k in (data.find(b",", j), data.find(b"\n", j), data.find(b"}", j)) if k >= 0]
                                  or [len(data)])
                        data = data[:j] + rng.choice(tokens) + data[end:]
                        break
            return data
        return b""

    def test_fuzz_corrupt_files_give_the_contract_not_a_traceback(self):
        rng = random.Random(29)
        d = self.copy_run("fuzz")
        originals = {n: self.read(os.path.join(d, n)) for n in ("summary.json", "effective_config.yaml")}
        control = self.read(os.path.join(d, "control.csv"))
        originals["control.csv"] = control[:20000] + control[20000:].split(b"\n", 1)[0] + b"\n"  # whole rows
        codes = {}
        for name, original in originals.items():
            for case in range(FUZZ_CASES):
                for n, text in originals.items():
                    with open(os.path.join(d, n), "wb") as f:
                        f.write(text)
                bad = self.corrupt(rng, original)
                with open(os.path.join(d, name), "wb") as f:
                    f.write(bad)
                code, _, err = tool(REPORT, d, "--no-figures", "--out", os.path.join(self.tmp, "fuzz.html"))
                where = f"{name} case {case}: {bad[:120]!r}"
                self.assertNotIn("Traceback", err, where)
                self.assertIn(code, (0, 1, 2), where + err)
                if code == 2:
                    self.assertIn(d, err, where)  # the message names the run's file
                codes[code] = codes.get(code, 0) + 1
        self.assertGreater(codes.get(2, 0), FUZZ_CASES // 2)  # most corruptions are bad input

    def test_fuzz_corrupt_sweep_files_give_the_contract_not_a_traceback(self):
        rng = random.Random(2929)
        spec_text = (b"base: [config/sim_train.yaml]\nsamples: 2\nseed: 1\nvary:\n"
                     b"  sim.seed: {choice: [1, 2]}\n  controller.gamma.0: {uniform: [900, 1100]}\n"
                     b"success: {param_tolerance: 0.05}\n")
        spec = os.path.join(self.tmp, "fuzz_spec.yaml")
        for case in range(FUZZ_CASES):
            bad = self.corrupt(rng, spec_text)
            with open(spec, "wb") as f:
                f.write(bad)
            out = os.path.join(self.tmp, f"fuzz_sweep_{case}")
            code, _, err = tool(SWEEP, spec, "--out", out, "--armd", ARMD, "--slurm")
            where = f"SPEC case {case}: {bad!r}"
            self.assertNotIn("Traceback", err, where)
            self.assertIn(code, (0, 2), where + err)
            if code == 2:
                self.assertIn("fuzz_spec.yaml", err, where)
        # A sweep directory with a finished run, then its manifest, exit record and summary corrupted.
        with open(spec, "wb") as f:
            f.write(spec_text)
        out = os.path.join(self.tmp, "fuzz_collect")
        code, _, err = tool(SWEEP, spec, "--out", out, "--armd", ARMD, "--slurm")
        self.assertEqual(code, 0, err)
        for run in ("0000", "0001"):  # both runs finished: a complete sweep collects with 0
            shutil.copytree(self.run_dir, os.path.join(out, "runs", run, "log"))
            with open(os.path.join(out, "runs", run, "exit.json"), "w") as f:
                json.dump({"exit_code": 0, "wall_s": 1.0}, f)
        files = {n: self.read(os.path.join(out, n)) for n in ("manifest.json", "runs/0000/exit.json",
                                                                  "runs/0000/log/summary.json")}
        code, _, err = tool(SWEEP, "--collect", out)
        self.assertEqual(code, 0, err)
        for name, original in files.items():
            for case in range(FUZZ_CASES):
                for n, text in files.items():
                    with open(os.path.join(out, n), "wb") as f:
                        f.write(text)
                bad = self.corrupt(rng, original)
                with open(os.path.join(out, name), "wb") as f:
                    f.write(bad)
                for cmd in (["--collect", out], ["--task", "0", "--out", out]):
                    code, _, err = tool(SWEEP, *cmd)
                    where = f"{name} case {case} ({cmd[0]}): {bad[:160]!r}"
                    self.assertNotIn("Traceback", err, where)
                    # 6 (issue 31 item 4): collected, and a run has no usable summary (a
                    # corrupted exit record that is still one, e.g. a negative exit code)
                    self.assertIn(code, (0, 2, 6) if cmd[0] == "--collect" else (0, 2), where + err)
                    if code == 2:
                        self.assertIn(out, err, where)
                    if code == 6:
                        self.assertIn("run 0 (runs/0000): ", self.read(os.path.join(out, "failed.txt")).decode(),
                                      where)


    # ------------------------------------------------------------ the kind of run (issue 31 item 5)

    def test_the_platform_comes_from_the_run_not_from_file_names(self):
        named_rig = os.path.join(self.tmp, "rig_like.yaml")  # an idealised plant under the rig-like name
        with open(named_rig, "w") as f:
            f.write(f"armd_config: 1\nextends: {SRC}/config/sim_train.yaml\n")
        renamed = os.path.join(self.tmp, "my_plant.yaml")  # the rig-like plant under another name
        with open(renamed, "w") as f:
            f.write(f"armd_config: 1\nextends: {SRC}/config/plants/rig_like.yaml\n")
        runs = {"idealised": ["--config", named_rig, "--set", "trajectory.phases.1.duration_s=4",
                              "--set", "trajectory.phases.2.duration_s=2"],
                "rig-like": ["--config", "config/train.yaml", "--config", renamed,
                             "--set", "trajectory.phases.1.duration_s=4", "--set", "run.max_duration_s=6"]}
        for platform, args in runs.items():
            d = os.path.join(self.tmp, "kind_" + platform)
            r = subprocess.run([ARMD, *args, "--log-dir", d], cwd=SRC, capture_output=True, text=True, timeout=120)
            self.assertIn(r.returncode, (0,), r.stderr[-2000:])
            code, _, err = tool(REPORT, d, "--no-figures")
            self.assertIn(code, (0, 1), err)
            side = json.loads(self.read(os.path.join(d, "report.json")))
            self.assertEqual(side["runs"][0]["platform"], platform, args)

    # ------------------------------------------------------------ derived files (issue 31 item 2)

    def test_replace_moves_the_tools_derived_files_into_previous(self):
        d = os.path.join(self.tmp, "derived")
        args = [ARMD, "--config", "config/sim_train.yaml", "--set", "trajectory.phases.1.duration_s=4",
                "--set", "trajectory.phases.2.duration_s=2", "--log-dir", d]
        self.assertEqual(subprocess.run(args, cwd=SRC, capture_output=True).returncode, 0)
        code, _, err = tool(REPORT, d, "--no-figures")
        self.assertIn(code, (0, 1), err)
        r = subprocess.run([ARMD, "identify", d], cwd=SRC, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(d, "notes.html"), "w") as f:
            f.write("the user's\n")
        derived = {n: self.read(os.path.join(d, n)) for n in ("report.html", "report.json", "identified.json")}
        for generation in range(2):  # the second replaces the generation armd moved there
            r = subprocess.run(args + ["--replace"], cwd=SRC, capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr[-2000:])
            for name, text in derived.items():
                self.assertFalse(os.path.exists(os.path.join(d, name)), name)
                self.assertEqual(self.read(os.path.join(d, "previous", name)), text, name)
                self.assertIn(f"moved {name} to previous/{name} (derived from the earlier run)", r.stdout + r.stderr)
            self.assertEqual(self.read(os.path.join(d, "notes.html")), b"the user's\n")  # not armd's: stays
            code, _, err = tool(REPORT, d, "--no-figures")  # the new run's report, new files
            self.assertIn(code, (0, 1), err)
            self.assertEqual(subprocess.run([ARMD, "identify", d], cwd=SRC, capture_output=True).returncode, 0)
            derived = {n: self.read(os.path.join(d, n)) for n in derived}
        # A derived file edited since the tool wrote it is not the tool's any more: it stays.
        with open(os.path.join(d, "report.html"), "ab") as f:
            f.write(b"<!-- edited -->")
        r = subprocess.run(args + ["--replace"], cwd=SRC, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertTrue(self.read(os.path.join(d, "report.html")).endswith(b"<!-- edited -->"))
        self.assertEqual(self.read(os.path.join(d, "previous", "report.json")), derived["report.json"])

if __name__ == "__main__":
    if not (os.access(ARMD, os.X_OK) and os.path.isfile(REPORT)):
        sys.exit(f"usage: {sys.argv[0]} ARMD_BINARY SOURCE_DIR")
    unittest.main(argv=[sys.argv[0], "-v"])
