#!/usr/bin/python3
"""tools/armd-sweep run locally (issue 20), against the build's armd.

  tests/sweep/test_sweep_local.py ARMD_BINARY SOURCE_DIR

A bad key or a malformed SPEC is refused before anything runs, naming the file and the key;
grid and samples expand as docs/sweep.md says, deterministically; two full 600 s trainings
run at once, are scored against the plant's own truth and collected into results.csv;
a re-run skips them, a half-run is redone, another sweep in the same directory is refused.
Issue 31 item 4: a 1500-run grid written as Slurm arrays below MaxArraySize (every index
once, the scripts' paths quoted, submit.sh run against a recording sbatch); a second
invocation on a sweep directory in use is refused (exit 5) naming the holder; keep: summary
drops control.csv by armd's manifest and nothing armd did not write; a run killed by SIGKILL
is named by index in failed.txt (exit 6).
"""
import csv
import fcntl
import json
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

ARMD = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else ""
SRC = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else ""
TOOL = os.path.join(SRC, "tools", "armd-sweep")
NOMINAL_A = [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]


def sweep(*args):
    r = subprocess.run([TOOL, *args, "--armd", ARMD] if args and args[0] != "--collect" else [TOOL, *args],
                       cwd=SRC, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
    return r.returncode, r.stdout, r.stderr


def expand_ranges(text):
    """The indices of a Slurm --array value without its %throttle: "0-3,7" -> [0, 1, 2, 3, 7]."""
    out = []
    for part in text.split("%")[0].split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def sbatch_lines(path):
    """{option: value} of a script's #SBATCH lines, each read as sbatch reads it (quotes group)."""
    options = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#SBATCH "):
                key, _, value = shlex.split(line[len("#SBATCH "):])[0].partition("=")
                options[key] = value
    return options


def write_script(path, text):
    with open(path, "w") as f:
        f.write(textwrap.dedent(text))
    os.chmod(path, 0o755)
    return path


def is_locked(path):
    """True while another process holds a flock on path."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except BlockingIOError:
        return True
    finally:
        os.close(fd)


def read(path):
    with open(path) as f:
        return f.read()


def wait_for(predicate, timeout_s=60):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


SHORT_SPEC = """\
    base: [config/sim_train.yaml]
    grid: true
    KEEP
    set:
      trajectory.phases.1.duration_s: 20
    vary:
      sim.a_true.7: {grid: [0.9, 1.1], scale: true}
    """


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class SweepTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="armd_sweep_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def spec(self, text, name="spec.yaml"):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(textwrap.dedent(text))
        return path

    def test_a_key_armd_refuses_stops_the_sweep_before_any_run(self):
        spec = self.spec("""\
            base: [config/sim_train.yaml]
            samples: 3
            seed: 1
            vary:
              sim.seed: {choice: [1, 2]}
              sim.friction.joint1.viscous_nm_s_rad: {uniform: [0.15, 0.4]}
              sim.friction.joint1.viscus_nm_s_rad: {uniform: [0.15, 0.4]}
            """)
        out = os.path.join(self.tmp, "out")
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 2, err)
        self.assertIn(f"{spec}: vary: sim.friction.joint1.viscus_nm_s_rad: armd --check refuses", err)
        self.assertIn("unknown key", err)
        self.assertFalse(os.path.exists(out), "nothing may be written before the keys are checked")
        # a key below a map that does not exist: armd names the map, as the file's key
        spec = self.spec("base: [config/sim_train.yaml]\ngrid: true\nvary:\n  sim.nothere.x: {grid: [1, 2]}\n")
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 2, err)
        self.assertIn(f"{spec}: vary: sim.nothere.x: armd --check refuses sim.nothere.x=1", err)
        self.assertFalse(os.path.exists(out))

    def test_a_value_out_of_armd_range_at_an_end_of_the_range_is_refused(self):
        # uniform [-0.1, 0.4]: the low end is checked, and viscous friction is >= 0
        spec = self.spec("""\
            base: [config/sim_train.yaml]
            samples: 2
            seed: 1
            vary:
              sim.friction.joint2.viscous_nm_s_rad: {uniform: [-0.1, 0.4]}
            """)
        code, _, err = sweep(spec, "--out", os.path.join(self.tmp, "out"))
        self.assertEqual(code, 2, err)
        self.assertIn("vary: sim.friction.joint2.viscous_nm_s_rad: armd --check refuses", err)
        self.assertIn("out of range [0, inf]", err)

    def test_malformed_specs_name_the_file_and_the_key(self):
        cases = [
            ("vary:\n  sim.seed: {choise: [1, 2]}\n", "vary: sim.seed: unknown distribution or option 'choise'"),
            ("vary:\n  sim.seed: {uniform: [2, 1]}\nsamples: 2\nseed: 1\n", "vary: sim.seed: uniform: expected [low, high]"),
            ("vary:\n  sim.seed: {choice: [1, 2]}\n", "samples: required with random factors"),
            ("vary:\n  sim.seed: {choice: [1, 2]}\nsamples: 2\n", "seed: required"),
            ("vary:\n  sim.a_true.0: {uniform: [0.9, 1.1]}\ngrid: true\n", "uniform cannot be enumerated with grid: true"),
            ("vary:\n  sim.current_loop_time_constant_s: {grid: [1, 2], scale: true}\n",
             "scale: true multiplies the base value of sim.current_loop_time_constant_s, and the base gives 0"),
            ("vary:\n  sim.nothere: {grid: [1, 2], scale: true}\n",
             "scale: true needs the base value of sim.nothere, and armd's effective configuration"),
            ("vary:\n  sim.seed: {grid: [1]}\nsamplez: 1\n", "samplez: unknown key"),
            ("vary:\n  sim.seed: {grid: [1]}\n  sim.seed: {grid: [2]}\n", "key 'sim.seed' given twice"),
            ("vary:\n  sim.seed: {grid: [1]}\nsuccess: {param_tolerance: 5}\n", "success: param_tolerance: expected a fraction"),
            ("vary:\n  sim.seed: {grid: [1]}\nkeep: control\n", "keep: expected one of: all, summary"),
        ]
        for body, message in cases:
            with self.subTest(message=message):
                spec = self.spec("base: [config/sim_train.yaml]\n" + body)
                code, _, err = sweep(spec, "--out", os.path.join(self.tmp, "out"))
                self.assertEqual(code, 2, err)
                self.assertIn(spec, err)
                self.assertIn(message, err)
                self.assertFalse(os.path.exists(os.path.join(self.tmp, "out")))

    def test_grid_and_samples_expand_deterministically(self):
        # grid: true takes the product of every discrete factor, the last fastest
        spec = self.spec("""\
            base: [config/sim_train.yaml]
            grid: true
            vary:
              sim.seed: {choice: [1, 2, 3]}
              controller.gamma.0: {grid: [500, 2000]}
            """)
        out = os.path.join(self.tmp, "grid")
        code, _, err = sweep(spec, "--out", out, "--slurm")
        self.assertEqual(code, 0, err)
        manifest = rows_of(os.path.join(out, "manifest.csv"))
        self.assertEqual([(r["sim.seed"], r["controller.gamma.0"]) for r in manifest],
                         [("1", "500"), ("1", "2000"), ("2", "500"), ("2", "2000"), ("3", "500"), ("3", "2000")])
        self.assertEqual([r["dir"] for r in manifest], [f"runs/{i:04d}" for i in range(6)])
        # samples: N draws per point of the grid factors; scale multiplies the base value
        spec = self.spec("""\
            base: [config/sim_train.yaml]
            samples: 3
            seed: 7
            vary:
              controller.gamma.0: {grid: [500, 2000]}
              sim.a_true.0: {uniform: [0.85, 1.15], scale: true}
              friction:
                keys: [sim.friction.joint1.coulomb_nm, sim.friction.joint2.coulomb_nm]
                loguniform: [0.5, 2]
                scale: true
            """, "samples.yaml")
        runs = []
        for name in ("s1", "s2"):
            out = os.path.join(self.tmp, name)
            code, _, err = sweep(spec, "--out", out, "--slurm")
            self.assertEqual(code, 0, err)
            with open(os.path.join(out, "manifest.json")) as f:
                runs.append(json.load(f)["runs"])
        self.assertEqual(runs[0], runs[1], "the same SPEC and seed give the same draws")
        self.assertEqual(len(runs[0]), 6)
        self.assertEqual([r["draws"]["controller.gamma.0"] for r in runs[0]], [500] * 3 + [2000] * 3)
        for r in runs[0]:
            sets = dict(r["sets"])
            factor = r["draws"]["sim.a_true.0"]
            self.assertTrue(0.85 <= factor <= 1.15)
            self.assertEqual(float(sets["sim.a_true.0"]), 1.012 * factor)  # exact: repr round-trips
            f = r["draws"]["friction"]
            self.assertTrue(0.5 <= f <= 2.0)
            self.assertEqual(float(sets["sim.friction.joint1.coulomb_nm"]), 0.25 * f)  # one draw, both keys
            self.assertEqual(sets["sim.friction.joint1.coulomb_nm"], sets["sim.friction.joint2.coulomb_nm"])
        self.assertEqual(len({r["draws"]["sim.a_true.0"] for r in runs[0]}), 6, "every run draws anew")

    def test_full_trainings_collected_rerun_skips_and_half_runs_are_redone(self):
        spec_text = """\
            base: [config/sim_train.yaml]
            grid: true
            vary:
              sim.a_true.7: {grid: [0.9, 1.1], scale: true}
            success: {param_tolerance: TOL}
            """
        spec = self.spec(spec_text.replace("TOL", "0.05"))
        out = os.path.join(self.tmp, "train")
        code, stdout, err = sweep(spec, "--out", out, "--jobs", "2")
        self.assertEqual(code, 0, err)
        self.assertIn("2 runs in", err)
        self.assertIn("2/2 runs, 0 exit != 0", err)  # the progress bar's last line
        rows = rows_of(os.path.join(out, "results.csv"))
        self.assertEqual(len(rows), 2)
        for r in rows:
            self.assertEqual(r["exit_code"], "0")
            self.assertEqual(r["exit_reason"], "completed")
            # the plant's a8 is the truth the summary scores against; the others are nominal
            self.assertAlmostEqual(float(r["a_true.a8"]), -3.104 * float(r["sim.a_true.7"]), places=12)
            self.assertEqual(float(r["a_true.a1"]), NOMINAL_A[0])
            # 600 s of (4-4) on the idealised plant: every significant parameter within 5 %
            # (a1 -1.5 %, a9 +2.1 % nominal)
            self.assertEqual(r["success"], "True", r["failure_cause"])
            for p in ("a1", "a3", "a8", "a9"):
                self.assertLess(abs(float(r[f"error_pct.{p}"])), 5.0, p)
            self.assertGreater(float(r["worst_abs_error_pct"]), 1.0)
            self.assertLess(float(r["friction_error_pct_of_peak.joint1"]), 10.0)
            self.assertAlmostEqual(float(r["sim_time_s"]), 602.5, places=3)
        self.assertNotEqual(rows[0]["a_hat.a8"], rows[1]["a_hat.a8"])  # the plant's a8 reaches a_hat
        self.assertIn("2 runs, 2 ran, 2 succeeded (100.0 %", stdout)
        self.assertGreater(os.path.getsize(os.path.join(out, "success_by_factor.png")), 10000)

        # A re-run skips every complete run; a tighter tolerance judges the same runs again
        # and names the parameter that misses, with its error.
        mtimes = [os.path.getmtime(os.path.join(out, "runs", f"{i:04d}", "exit.json")) for i in range(2)]
        self.spec(spec_text.replace("TOL", "0.015"))
        code, stdout, err = sweep(spec, "--out", out)
        self.assertEqual(code, 0, err)
        self.assertIn("2 already complete, 0 to run", err)
        self.assertEqual(mtimes, [os.path.getmtime(os.path.join(out, "runs", f"{i:04d}", "exit.json")) for i in range(2)])
        rows = rows_of(os.path.join(out, "results.csv"))
        self.assertIn("failed, missed", stdout)
        for r in rows:  # nominal: a1 -1.5 %, a9 +2.1 %
            self.assertEqual(r["success"], str(float(r["worst_abs_error_pct"]) <= 1.5))
            if r["success"] == "True":
                continue
            worst = r["worst_param"]
            self.assertIn(worst, r["missed"].split())
            self.assertIn(f"{worst} {float(r['error_pct.' + worst]):+.2f} %", r["failure_cause"])
            self.assertIn("(tolerance 1.5 %)", r["failure_cause"])

        # A run killed half-way (no exit.json) is redone, and only it.
        os.remove(os.path.join(out, "runs", "0001", "exit.json"))
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 0, err)
        self.assertIn("1 already complete, 1 to run", err)
        self.assertEqual(rows_of(os.path.join(out, "results.csv"))[1]["a_hat.a8"], rows[1]["a_hat.a8"])

        # Another sweep in the same directory is refused.
        other = self.spec(spec_text.replace("0.9, 1.1", "0.8, 1.2").replace("TOL", "0.05"), "other.yaml")
        code, _, err = sweep(other, "--out", out)
        self.assertEqual(code, 2, err)
        self.assertIn("holds a different sweep", err)

        # --collect alone reads the same outputs.
        os.remove(os.path.join(out, "results.csv"))
        code, stdout, err = sweep("--collect", out)
        self.assertEqual(code, 0, err)
        self.assertEqual(len(rows_of(os.path.join(out, "results.csv"))), 2)

    def test_a_1500_run_grid_becomes_arrays_below_max_array_size(self):
        # 5 x 5 x 5 x 4 x 3 = 1500 runs (5 armd --check calls: the longest grid), written as
        # Slurm scripts into a directory with a space and quotes in its name, nothing submitted.
        spec = self.spec("""\
            base: [config/sim_train.yaml]
            grid: true
            vary:
              sim.seed: {grid: [1, 2, 3, 4, 5]}
              controller.gamma.0: {grid: [200, 400, 600, 800, 1000]}
              controller.gamma.2: {grid: [200, 400, 600, 800, 1000]}
              controller.gamma.7: {grid: [250, 500, 750, 1000]}
              controller.gamma.8: {grid: [500, 1000, 1500]}
            """)
        out = os.path.join(self.tmp, "a sweep 'dir'")
        for size, how in ((1001, ["--max-array-size", "1001"]), (300, "scontrol says 300"),
                          (1001, "scontrol fails: Slurm's default")):
            with self.subTest(max_array_size=size, how=how):
                env = dict(os.environ)
                if not isinstance(how, list):  # a scontrol of our own first on PATH
                    bin_dir = os.path.join(self.tmp, "bin")
                    os.makedirs(bin_dir, exist_ok=True)
                    write_script(os.path.join(bin_dir, "scontrol"),
                                 "#!/bin/sh\necho 'MaxArraySize            = 300'\n" if size == 300 else
                                 "#!/bin/sh\necho 'scontrol: error: no controller' >&2; exit 1\n")
                    env["PATH"] = bin_dir + os.pathsep + env["PATH"]
                    how = []
                r = subprocess.run([TOOL, spec, "--out", out, "--slurm", "--jobs", "50", "--armd", ARMD, *how],
                                   cwd=SRC, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   timeout=120)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertIn(f"below MaxArraySize {size}", r.stderr)
                scripts = sorted((f for f in os.listdir(out) if re.fullmatch(r"sweep_\d+\.sbatch", f)),
                                 key=lambda f: int(f[6:-7]))
                self.assertEqual(len(scripts), -(-1500 // size))  # stale chunks of the run before are gone
                covered = []
                for name in scripts:
                    path = os.path.join(out, name)
                    options = sbatch_lines(path)
                    tasks = expand_ranges(options["--array"])
                    self.assertTrue(options["--array"].endswith("%50"))
                    self.assertLessEqual(len(tasks), size)
                    self.assertTrue(all(0 <= t < size for t in tasks), f"{name}: an index >= {size}")
                    self.assertEqual(options["--chdir"], SRC)
                    self.assertTrue(options["--output"].startswith(os.path.join(out, "slurm", "task_")))
                    # The task line as bash runs it, for every task id of the array.
                    line = [x for x in read(path).splitlines() if x.startswith("exec ")][0]
                    loop = ("for SLURM_ARRAY_TASK_ID in " + " ".join(map(str, tasks)) + "; do " +
                            line.replace("exec ", "printf '%s\\n' ", 1) + "; done")
                    words = subprocess.run(["bash", "-c", loop], stdout=subprocess.PIPE, text=True,
                                           check=True).stdout.split("\n")
                    for k in range(len(tasks)):
                        python, tool, task_flag, index, out_flag, out_dir = words[6 * k:6 * k + 6]
                        self.assertEqual((tool, task_flag, out_flag, out_dir),
                                         (os.path.realpath(TOOL), "--task", "--out", out))
                        covered.append(int(index))
                self.assertEqual(sorted(covered), list(range(1500)), "every manifest index exactly once")

                # submit.sh against an sbatch that records its arguments and answers job ids
                fake = os.path.join(self.tmp, "fake_sbatch")
                os.makedirs(fake, exist_ok=True)
                write_script(os.path.join(fake, "sbatch"), """\
                    #!/bin/sh
                    n=$(($(cat "$0.count" 2>/dev/null || echo 100) + 1)); echo $n > "$0.count"
                    printf '%s\\n' "$@" > "$0.$n.args"
                    echo "$n;cluster"
                    """)
                for f in os.listdir(fake):
                    if f != "sbatch":
                        os.remove(os.path.join(fake, f))
                r = subprocess.run(["sh", os.path.join(out, "submit.sh")], env=dict(env, PATH=fake + ":" + env["PATH"]),
                                   stdout=subprocess.PIPE, text=True, check=True)
                ids = list(range(101, 101 + len(scripts)))
                self.assertEqual(r.stdout, f"arrays {' '.join(map(str, ids))}, collection {ids[-1] + 1}\n")
                calls = [read(os.path.join(fake, f"sbatch.{n}.args")).split("\n")[:-1]
                         for n in ids + [ids[-1] + 1]]
                for k, args in enumerate(calls[:-1]):  # each array after the one before
                    self.assertEqual(args, ["--parsable"] + ([f"--dependency=afterany:{ids[k - 1]}"] if k else []) +
                                     [f"sweep_{k}.sbatch"])
                offsets = [k * size for k in range(len(scripts))]
                self.assertEqual(calls[-1], ["--parsable", "--dependency=afterany:" + ":".join(map(str, ids)),
                                             "collect.sbatch"] +
                                 [x for j, o in zip(ids, offsets) for x in ("--array-job", f"{j}:{o}")])
        self.assertFalse(os.path.exists(os.path.join(out, "runs", "0000")), "--slurm ran something")
        # What an #SBATCH line cannot say is refused before anything is written.
        for name, char in (("100%", "'%'"), ("back\\slash", "'\\\\'")):
            bad = os.path.join(self.tmp, name)
            code, _, err = sweep(spec, "--out", bad, "--slurm")
            self.assertEqual(code, 2, err)
            self.assertIn(f"{bad}: --output: a path with {char} cannot be written into an #SBATCH line", err)
            self.assertFalse(os.path.exists(bad))

    def test_a_sweep_directory_in_use_is_refused_naming_the_holder(self):
        # an armd that takes 3 s to start (and says when it has), so that the first sweep
        # holds its lock meanwhile
        started = os.path.join(self.tmp, "started")
        slow = write_script(os.path.join(self.tmp, "slow_armd"), f"""\
            #!/bin/sh
            case "$*" in *--log-dir*) touch {shlex.quote(started)}; sleep 3 ;; esac
            exec {shlex.quote(ARMD)} "$@"
            """)
        spec = self.spec(SHORT_SPEC.replace("KEEP", ""))
        out = os.path.join(self.tmp, "busy sweep")
        first = subprocess.Popen([TOOL, spec, "--out", out, "--jobs", "2", "--armd", slow], cwd=SRC,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        holder = os.path.join(out, "sweep.lock.holder")
        self.assertTrue(wait_for(lambda: os.path.isfile(holder)), "the first sweep never took its lock")
        lock = os.path.join(out, "sweep.lock")
        for args, what in (([spec, "--out", out, "--armd", ARMD], "a local run refused"),
                           ([spec, "--out", out, "--slurm", "--armd", ARMD], "--slurm (writing the scripts) refused"),
                           (["--collect", out], "--collect refused"),
                           (["--task", "0", "--out", out], "--task 0 refused")):
            with self.subTest(what=what):
                r = subprocess.run([TOOL, *args], cwd=SRC, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   timeout=60)
                self.assertEqual(r.returncode, 5, r.stderr)
                self.assertIn(f"{lock}: {what}: armd-sweep pid {first.pid} on {os.uname().nodename} holds it "
                              "(a local run, since ", r.stderr)
                self.assertIn("nothing was done (exit 5)", r.stderr)
        stdout, stderr = first.communicate(timeout=120)
        self.assertEqual(first.returncode, 0, stderr)
        self.assertFalse(os.path.exists(holder))
        self.assertEqual(len(rows_of(os.path.join(out, "results.csv"))), 2)

        # Two tasks of one run at once (an index submitted twice): the second does nothing.
        os.remove(os.path.join(out, "runs", "0001", "exit.json"))
        task = subprocess.Popen([TOOL, "--task", "1", "--out", out], cwd=SRC, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)  # the manifest's armd is the slow one
        self.assertTrue(wait_for(lambda: is_locked(os.path.join(out, "runs", "0001", "run.lock"))))
        r = subprocess.run([TOOL, "--task", "1", "--out", out], cwd=SRC, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(r.returncode, 5, r.stderr)
        self.assertIn(f"{os.path.join(out, 'runs', '0001', 'run.lock')}: another armd-sweep task runs run 1 now", r.stderr)
        # ... and while a task runs, a re-submission (or a local run) is refused: it would
        # rewrite the scripts and the manifest under the array
        r = subprocess.run([TOOL, spec, "--out", out, "--slurm", "--armd", ARMD], cwd=SRC, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(r.returncode, 5, r.stderr)
        self.assertIn(f"{lock}: --slurm (writing the scripts) refused: armd-sweep --task processes hold it "
                      f"(a Slurm array runs in {out})", r.stderr)
        task.communicate(timeout=120)
        self.assertEqual(task.returncode, 0)
        with open(os.path.join(out, "runs", "0001", "exit.json")) as f:
            self.assertEqual(json.load(f)["exit_code"], 0)

        # A holder killed by SIGKILL mid-run leaves no lock behind (the kernel drops a flock),
        # and the run it left half-done (its armd.log half-written) is redone.
        os.remove(os.path.join(out, "runs", "0001", "exit.json"))
        os.remove(started)
        killed = subprocess.Popen([TOOL, spec, "--out", out, "--armd", slow], cwd=SRC, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL, start_new_session=True)
        self.assertTrue(wait_for(lambda: os.path.exists(started)))
        os.killpg(killed.pid, signal.SIGKILL)  # in the slow armd's sleep: mid-run
        killed.wait()
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 0, err)
        self.assertIn("1 already complete, 1 to run", err)

    def test_keep_summary_drops_only_what_armd_wrote(self):
        spec = self.spec(SHORT_SPEC.replace("KEEP", "keep: all"))
        out = os.path.join(self.tmp, "kept sweep")
        code, _, err = sweep(spec, "--out", out, "--jobs", "2")
        self.assertEqual(code, 0, err)
        logs = [os.path.join(out, "runs", f"{i:04d}", "log") for i in range(2)]
        self.assertTrue(all(os.path.getsize(os.path.join(d, "control.csv")) > 100000 for d in logs))
        before = rows_of(os.path.join(out, "results.csv"))
        # What armd did not write: a user's file in a run's log/, and in run 1 a control.csv
        # that is not the one armd left (another inode).
        with open(os.path.join(logs[0], "notes.txt"), "w") as f:
            f.write("mine\n")
        with open(os.path.join(logs[1], "control.csv")) as f:
            mine = f.read()
        os.remove(os.path.join(logs[1], "control.csv"))
        with open(os.path.join(logs[1], "control.csv"), "w") as f:
            f.write(mine)
        summaries = [read(os.path.join(d, "summary.json")) for d in logs]

        # keep: summary judges the same runs again and drops what armd's manifest says it wrote.
        self.spec(SHORT_SPEC.replace("KEEP", "keep: summary"))
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 0, err)
        self.assertIn("2 already complete, 0 to run", err)
        self.assertFalse(os.path.exists(os.path.join(logs[0], "control.csv")))
        self.assertEqual(read(os.path.join(logs[0], "notes.txt")), "mine\n")
        self.assertEqual(read(os.path.join(logs[1], "control.csv")), mine, "a control.csv armd did not write")
        for d, text in zip(logs, summaries):
            self.assertEqual(read(os.path.join(d, "summary.json")), text)
            for name in ("effective_config.yaml", "learned_params.yaml", "params.csv"):
                self.assertTrue(os.path.isfile(os.path.join(d, name)), name)
        names = [line.split(" ", 4)[4] for line in read(os.path.join(logs[0], ".armd-manifest")).splitlines()
                 if line[:2] in ("f ", "g ")]
        self.assertNotIn("control.csv", names)
        self.assertIn("summary.json", names)
        with open(os.path.join(out, "runs", "0000", "exit.json")) as f:
            dropped = json.load(f)["dropped"]
        self.assertEqual([d["file"] for d in dropped], ["log/control.csv"])
        self.assertGreater(dropped[0]["bytes"], 100000)
        after = rows_of(os.path.join(out, "results.csv"))
        self.assertEqual([r["a_hat.a8"] for r in after], [r["a_hat.a8"] for r in before])

        # The manifest stays armd's: a re-run of run 0 is armd's --replace of that log/, and
        # its new control.csv goes as soon as the run is complete.
        os.remove(os.path.join(out, "runs", "0000", "exit.json"))
        code, _, err = sweep(spec, "--out", out)
        self.assertEqual(code, 0, err)
        self.assertIn("1 already complete, 1 to run", err)
        self.assertFalse(os.path.exists(os.path.join(logs[0], "control.csv")))
        self.assertEqual(read(os.path.join(logs[0], "notes.txt")), "mine\n")
        self.assertEqual(rows_of(os.path.join(out, "results.csv"))[0]["a_hat.a8"], before[0]["a_hat.a8"])

    def test_a_run_killed_by_sigkill_is_named_by_index(self):
        killer = write_script(os.path.join(self.tmp, "killer_armd"), f"""\
            #!/bin/sh
            case "$*" in *runs/0001/log*) kill -KILL $$ ;; esac
            exec {shlex.quote(ARMD)} "$@"
            """)
        spec = self.spec(SHORT_SPEC.replace("KEEP", ""))
        out = os.path.join(self.tmp, "killed")
        r = subprocess.run([TOOL, spec, "--out", out, "--armd", killer], cwd=SRC, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=120)
        self.assertEqual(r.returncode, 6, r.stderr)
        with open(os.path.join(out, "failed.txt")) as f:
            failed = f.read().splitlines()
        self.assertIn("1 of 2 runs failed", failed[0])
        self.assertEqual(failed[1:], ["run 1 (runs/0001): armd killed by signal 9 (SIGKILL): no summary.json"])
        self.assertIn("run 1 (runs/0001): armd killed by signal 9 (SIGKILL)", r.stderr)
        rows = rows_of(os.path.join(out, "results.csv"))
        self.assertEqual(rows[0]["exit_code"], "0")
        self.assertEqual(rows[1]["failure_cause"], "exit -9: stopped by a signal (a re-run redoes it)")


if __name__ == "__main__":
    if not (os.access(ARMD, os.X_OK) and os.path.isfile(TOOL)):
        sys.exit(f"usage: {sys.argv[0]} ARMD_BINARY SOURCE_DIR")
    unittest.main(argv=[sys.argv[0], "-v"])
