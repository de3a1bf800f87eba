#!/usr/bin/python3
"""tools/armd-sweep run locally (issue 20), against the build's armd.

  tests/sweep/test_sweep_local.py ARMD_BINARY SOURCE_DIR

A bad key or a malformed SPEC is refused before anything runs, naming the file and the key;
grid and samples expand as docs/sweep.md says, deterministically; two full 600 s trainings
run at once, are scored against the plant's own truth and collected into results.csv;
a re-run skips them, a half-run is redone, another sweep in the same directory is refused.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

ARMD = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else ""
SRC = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else ""
TOOL = os.path.join(SRC, "tools", "armd-sweep")
NOMINAL_A = [1.012, 0.004, 0.974, 0.003, -0.008, 0.003, 0.004, -3.104, 0.219]


def sweep(*args):
    r = subprocess.run([TOOL, *args, "--armd", ARMD] if args and args[0] != "--collect" else [TOOL, *args],
                       cwd=SRC, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
    return r.returncode, r.stdout, r.stderr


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


if __name__ == "__main__":
    if not (os.access(ARMD, os.X_OK) and os.path.isfile(TOOL)):
        sys.exit(f"usage: {sys.argv[0]} ARMD_BINARY SOURCE_DIR")
    unittest.main(argv=[sys.argv[0], "-v"])
