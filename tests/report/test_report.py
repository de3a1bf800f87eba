#!/usr/bin/python3
"""tools/armd-report on a short simulated run of each kind (issue 21, item 1).

Usage: test_report.py ARMD_BINARY SOURCE_DIR

Runs armd briefly (training, estimation with the threshold on, compliance, the real-time
daemon, MuJoCo when built in, the rig's training config composed with the rig-like plant,
and a run stopped by a fault for the flight recorder), writes a report of each and checks:
  - every figure expected of that kind is embedded, and the report's sidecar says each
    of its axes has something drawn and every line lies inside its axes;
  - the exit code matches the targets' verdicts; a --targets file and --compare work; a
    missing summary.json exits 2 naming the file; the plot scripts still write their PNGs;
  - report.html opens in headless Chromium (one browser for every page, driven over the
    DevTools protocol) with no missing image, and a screenshot of the whole page has more
    than one colour in every figure's box (the boxes from the page's layout).
Without Chromium or PIL the test fails (CI installs them: tools/test.sh).
"""
import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ARMD, SOURCE = Path(sys.argv[1]), Path(sys.argv[2])
PYTHON = "/usr/bin/python3"
REPORT = SOURCE / "tools" / "armd-report"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
WINDOW_WIDTH_PX = 1280
TRAINING = {"parameters", "rbf_coefficients", "friction", "tracking", "timing"}

failures = []
STARTED = time.monotonic()


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"FAIL: {message}", flush=True)
    return condition


def run(cmd, expect=None, **kw):
    started = time.monotonic()
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=SOURCE, **kw)
    print(f"  ({time.monotonic() - started:.1f} s) {' '.join(map(str, cmd))[:160]} -> {p.returncode}",
          flush=True)
    if expect is not None and p.returncode not in expect:
        sys.exit(f"{cmd}: exit {p.returncode}, expected {expect}\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}")
    return p


def armd_run(name, args, expect=(0,)):
    log_dir = WORK / name
    run([ARMD] + args + ["--log-dir", log_dir], expect=expect)
    return log_dir


def pushes(start_s, count):
    """count pushes of 20 N, 2 s apart along x, y, z in turn, from start_s."""
    axes = ["[1, 0, 0]", "[0, 1, 0]", "[0, 0, 1]"]
    items = [f"{{start_s: {start_s + 3 * k}, direction: {axes[k % 3]}, peak_n: 20, rise_s: 0.3, "
             f"hold_s: 1.0}}" for k in range(count)]
    return "sim.external_force.pushes=[" + ", ".join(items) + "]"


def mujoco_built():
    p = run([ARMD, "--config", "config/mujoco_train.yaml", "--check"])
    return p.returncode == 0


def report(log_dir, *extra, expect=(0, 1)):
    p = run([PYTHON, REPORT, log_dir, *extra], expect=expect)
    return p


def sidecar(path):
    return json.loads(path.read_text())


def check_figures(name, data, expected):
    """Every expected figure embedded; each axes drawn, every line inside its axes."""
    figs = {f["id"]: f for r in data["runs"] for f in r["figures"] if f["embedded"]}
    check(expected <= set(figs), f"{name}: figures {sorted(expected - set(figs))} missing "
          f"(embedded: {sorted(figs)})")
    for fig_id, fig in figs.items():
        check(fig["axes"], f"{name}/{fig_id}: no axes")
        for k, ax in enumerate(fig["axes"]):
            check(ax["drawn"], f"{name}/{fig_id}: axes {k} ({ax['title'][:50]!r}) blank")
            for line in ax["lines"]:
                check(line["inside"], f"{name}/{fig_id}: axes {k} line {line['label']!r} "
                      f"outside the axes ({line.get('px_x')}, {line.get('px_y')} vs {ax['axes_px']})")


def check_targets(name, data, code):
    statuses = [t["status"] for r in data["runs"] for t in r["targets"]]
    check(statuses, f"{name}: no targets")
    check(code == (0 if all(s == "pass" for s in statuses) else 1),
          f"{name}: exit {code} for targets {statuses}")
    check(data["exit_code"] == code, f"{name}: sidecar exit_code {data['exit_code']} != {code}")


class Browser:
    """One headless Chromium for every page, driven over the DevTools protocol on a pipe
    (--remote-debugging-pipe: commands on its fd 3, replies on its fd 4, each a JSON
    message ended by a NUL byte)."""

    def __init__(self):
        command_read, self.command_write = os.pipe()
        self.reply_read, reply_write = os.pipe()
        os.set_inheritable(command_read, True)
        os.set_inheritable(reply_write, True)

        def as_fds_3_and_4():
            os.dup2(command_read, 3)
            os.dup2(reply_write, 4)
        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--force-device-scale-factor=1", "--disable-dev-shm-usage", "--remote-debugging-pipe",
             f"--window-size={WINDOW_WIDTH_PX},1000", "about:blank"],
            preexec_fn=as_fds_3_and_4, close_fds=False, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        os.close(command_read)
        os.close(reply_write)
        self.pending, self.last_id = b"", 0
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]

    def send(self, method, page=False, **params):
        self.last_id += 1
        message = {"id": self.last_id, "method": method, "params": params}
        if page:
            message["sessionId"] = self.session
        os.write(self.command_write, json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" not in self.pending:
                chunk = os.read(self.reply_read, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed its DevTools pipe")
                self.pending += chunk
            text, self.pending = self.pending.split(b"\0", 1)
            reply = json.loads(text)
            if reply.get("id") == self.last_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression):
        return self.send("Runtime.evaluate", page=True, expression=expression,
                         returnByValue=True)["result"].get("value")

    def open(self, url, timeout_s=60):
        self.send("Page.navigate", page=True, url=url)
        deadline = time.monotonic() + timeout_s
        while self.evaluate("document.readyState + ' ' + location.href") != f"complete {url}":
            if time.monotonic() > deadline:
                raise RuntimeError(f"{url}: not loaded in {timeout_s} s")
            time.sleep(0.05)

    def screenshot(self, path, height_px):
        shot = self.send("Page.captureScreenshot", page=True, format="png",
                         captureBeyondViewport=True,
                         clip={"x": 0, "y": 0, "width": WINDOW_WIDTH_PX, "height": height_px,
                               "scale": 1})
        path.write_bytes(base64.b64decode(shot["data"]))

    def close(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


IMAGES_JS = """JSON.stringify({height: document.documentElement.scrollHeight,
  images: Array.from(document.images).map(function (img) {
    var r = img.getBoundingClientRect();
    return {id: img.id, loaded: img.complete && img.naturalWidth > 0,
            box: [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height]
                   .map(Math.round)};
  })})"""


def check_in_browser(browser, name, html_path, expected_ids):
    """Open the page in headless Chromium: every <img> loaded, and >1 colour in each box."""
    from PIL import Image  # python3-pil (tools/test.sh installs it)
    browser.open(html_path.resolve().as_uri())
    page = json.loads(browser.evaluate(IMAGES_JS))
    broken = [img["id"] for img in page["images"] if not img["loaded"]]
    check(not broken, f"{name}: images not loaded in Chromium: {broken}")
    boxes = {img["id"]: img["box"] for img in page["images"]}
    check(set(expected_ids) <= set(boxes), f"{name}: images {sorted(set(expected_ids) - set(boxes))} "
          f"not on the page (found {sorted(boxes)})")
    shot = html_path.with_suffix(".screenshot.png")
    browser.screenshot(shot, page["height"])
    image = Image.open(shot).convert("RGB")
    for fig_id, (left, top, width, height_px) in boxes.items():
        inside = (width > 50 and height_px > 50 and left + width <= image.width
                  and top + height_px <= image.height)
        if not check(inside, f"{name}/{fig_id}: box {left, top, width, height_px} not on the "
                     f"{image.size} screenshot"):
            continue
        area = image.crop((left + 2, top + 2, left + width - 2, top + height_px - 2))
        colours = area.getcolors(maxcolors=1 << 22) or []
        check(len(colours) > 1, f"{name}/{fig_id}: one colour only in its box")
        background = max(c for c, _ in colours) if colours else 0
        ink = 1 - background / (area.width * area.height)
        check(ink > 0.005, f"{name}/{fig_id}: {ink:.2%} of its box drawn")


def main():
    print("runs:", flush=True)
    parallel = ThreadPoolExecutor(max_workers=os.cpu_count() or 2)
    # The real-time run first and alone: its cycle timing is on the wall clock.
    realtime = armd_run("realtime", ["--config", "config/sim_realtime.yaml",
                                     "--set", "run.max_duration_s=3",
                                     "--set", f"realtime.socket={WORK / 'armd.sock'}"],
                        expect=(0, 4))  # 4: a deadline stop, if this machine stalls > 200 ms
    virtual_runs = {
        "training": (["--config", "config/sim_train.yaml",
                      "--set", "trajectory.phases.1.duration_s=60"], (0,)),
        "estimation": (["--config", "config/sim_estimate_stationary.yaml",
                        "--set", "trajectory.phases.1.duration_s=40",
                        "--set", "trajectory.phases.3.duration_s=14", "--set", pushes(52.0, 4),
                        "--set", "estimator.threshold.enabled=true"], (0,)),
        "compliance": (["--config", "config/sim_compliance_sensor.yaml",
                        "--set", "trajectory.phases.1.duration_s=40",
                        "--set", "trajectory.phases.3.duration_s=30",
                        "--set", "sim.external_force.pushes=[{start_s: 55, direction: [0, 1, 0], "
                                 "peak_n: 6, rise_s: 0.3, hold_s: 10}]"], (0,)),
        "rig_like": (["--config", "config/train.yaml", "--config", "config/plants/rig_like.yaml",
                      "--set", "trajectory.phases.1.duration_s=40"], (0,)),
        "fault": (["--config", "config/sim_train.yaml", "--set", "trajectory.phases.1.duration_s=20",
                   "--set", "sim.faults=[{type: nan_current, time_s: 8}]"], (4,)),
    }
    with_mujoco = mujoco_built()
    if with_mujoco:
        virtual_runs["mujoco"] = (["--config", "config/mujoco_train.yaml",
                                   "--set", "trajectory.phases.1.duration_s=20"], (0,))
    elif os.environ.get("CI") == "true":
        check(False, "armd was built without MuJoCo: no MuJoCo run to report on in CI")
    dirs = dict(zip(virtual_runs, parallel.map(lambda item: armd_run(item[0], *item[1]),
                                               virtual_runs.items())))
    train, estimate, compliance = dirs["training"], dirs["estimation"], dirs["compliance"]
    rig_like, fault = dirs["rig_like"], dirs["fault"]
    kinds = {"training": (train, TRAINING, ("training", "idealised")),
             "estimation": (estimate, TRAINING | {"force_main", "force_shadow", "threshold"},
                            ("estimation", "idealised")),
             "compliance": (compliance, {"compliance", "tracking", "timing"}, ("compliance", "idealised")),
             "realtime": (realtime, {"timing", "tracking", "parameters"}, (None, "real time")),
             "rig_like": (rig_like, TRAINING, ("training", "rig-like")),
             "fault": (fault, {"fault_ring", "timing", "tracking"}, ("training", "idealised"))}
    if with_mujoco:
        kinds["mujoco"] = (dirs["mujoco"], TRAINING, ("training", "MuJoCo"))

    print(f"reports ({time.monotonic() - STARTED:.1f} s):", flush=True)
    browser = Browser()
    codes = dict(zip(kinds, parallel.map(lambda item: report(item[1][0]).returncode,
                                         kinds.items())))
    # While the browser checks each kind's page, the pool makes the other reports.
    targets_met, targets_mixed, targets_bad = (WORK / f"targets_{k}.yaml" for k in ("met", "mixed", "bad"))
    targets_met.write_text("targets:\n  - {name: short run, key: sim_time_s, max: 1000000}\n"
                           "  - {key: 'significant_error_pct.*', abs_max: 1000000}\n")
    targets_mixed.write_text("include_defaults: true\ntargets:\n"
                             "  - {name: impossible, key: sim_time_s, max: 1}\n"
                             "  - {name: absent key, key: no.such.key, equals: 0}\n")
    targets_bad.write_text("targets:\n  - {key: sim_time_s, below: 3}\n")
    broken = WORK / "broken"
    shutil.copytree(train, broken, ignore=shutil.ignore_patterns("report.*"))
    (broken / "summary.json").unlink()
    not_json = WORK / "not_json"
    shutil.copytree(broken, not_json)
    (not_json / "summary.json").write_text("{not json")
    later = {
        "compare": lambda: report("--compare", train, rig_like, "--out", WORK / "compare.html"),
        "met": lambda: report(train, "--targets", targets_met, "--no-figures", "--out", WORK / "own.html"),
        "mixed": lambda: report(train, "--targets", targets_mixed, "--no-figures",
                                "--out", WORK / "own2.html"),
        "bad": lambda: report(train, "--targets", targets_bad, expect=(2,)),
        "missing": lambda: report(broken, expect=(2,)),
        "not_json": lambda: report(not_json, expect=(2,)),
        "no_dir": lambda: report(WORK / "nonexistent", expect=(2,)),
        "plot_training.py": lambda: run([PYTHON, SOURCE / "tools" / "plot_training.py", train, "--print"]),
        "plot_force.py": lambda: run([PYTHON, SOURCE / "tools" / "plot_force.py", estimate, "--print"]),
        "plot_compliance.py": lambda: run([PYTHON, SOURCE / "tools" / "plot_compliance.py",
                                           compliance, "--print"]),
        "plot_missing": lambda: run([PYTHON, SOURCE / "tools" / "plot_force.py", train / "nonexistent"]),
    }
    futures = {name: parallel.submit(job) for name, job in later.items()}

    print(f"  browser checks ({time.monotonic() - STARTED:.1f} s)", flush=True)
    for name, (log_dir, expected, (task, platform)) in kinds.items():
        html_path = log_dir / "report.html"
        if not check(html_path.is_file() and (log_dir / "report.json").is_file(),
                     f"{name}: no report.html / report.json"):
            continue
        data = sidecar(log_dir / "report.json")
        kind = data["runs"][0]
        check(kind["platform"] == platform and (task is None or kind["task"] == task),
              f"{name}: kind {kind['task']}, {kind['platform']}; expected {task}, {platform}")
        check_figures(name, data, expected)
        check_targets(name, data, codes[name])
        text = html_path.read_text()
        check(not re.search(r"""(src|href)\s*=\s*['"](?!data:)""", text),
              f"{name}: report.html refers to an external resource")
        check_in_browser(browser, name, html_path, [f"fig-{i}" for i in expected])

    print(f"targets file, compare, errors, plot scripts ({time.monotonic() - STARTED:.1f} s):",
          flush=True)
    done = {name: future.result() for name, future in futures.items()}
    p = done["met"]
    check(p.returncode == 0, f"--targets met: exit {p.returncode}\n{p.stdout}{p.stderr}")
    check([t["name"] for t in sidecar(WORK / "own.json")["runs"][0]["targets"]]
          == ["short run", "significant_error_pct.*"], "--targets: not the file's targets")
    check(not sidecar(WORK / "own.json")["runs"][0]["figures"], "--no-figures: figures drawn")
    p = done["mixed"]
    statuses = {t["name"]: t["status"] for t in sidecar(WORK / "own2.json")["runs"][0]["targets"]}
    check(p.returncode == 1 and statuses.get("impossible") == "fail"
          and statuses.get("absent key") == "missing" and "run completed" in statuses,
          f"--targets with defaults: exit {p.returncode}, {statuses}")
    p = done["bad"]
    check("below" in p.stderr and str(targets_bad) in p.stderr, f"bad targets file: {p.stderr!r}")
    p = done["missing"]
    check(str(broken / "summary.json") in p.stderr, f"missing summary.json: {p.stderr!r}")
    p = done["not_json"]
    check("summary.json" in p.stderr and "JSON" in p.stderr, f"bad summary.json: {p.stderr!r}")
    p = done["no_dir"]
    check("nonexistent" in p.stderr, f"missing directory: {p.stderr!r}")
    for script, log_dir, png in (("plot_training.py", train, "training.png"),
                                 ("plot_force.py", estimate, "force.png"),
                                 ("plot_compliance.py", compliance, "compliance.png")):
        p = done[script]
        check(p.returncode == 0 and (log_dir / png).stat().st_size > 10_000,
              f"{script}: exit {p.returncode}\n{p.stderr}")
    p = done["plot_missing"]
    check(p.returncode == 2, f"plot_force.py on a missing directory: exit {p.returncode}")

    data = sidecar(WORK / "compare.json")
    check(len(data["runs"]) == 2, "compare: not two runs")
    check_figures("compare", data, TRAINING)
    check_in_browser(browser, "compare", WORK / "compare.html",
                     [f"fig-{i}-{k}" for i in TRAINING for k in (1, 2)])

    browser.close()
    print(f"({time.monotonic() - STARTED:.1f} s)")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("all checks passed")


if __name__ == "__main__":
    if not Path(CHROMIUM).is_file():
        sys.exit(f"{CHROMIUM} not found: install Debian's chromium (tools/test.sh does)")
    try:
        import PIL  # noqa: F401
    except ImportError:
        sys.exit("PIL not found: install python3-pil (tools/test.sh does)")
    with tempfile.TemporaryDirectory(prefix="armd-report-test-") as tmp:
        WORK = Path(tmp)
        main()
