"""Try mjilc's fault cases, per class, against the installed program, and print how each ends (docs/faults.md,
"Cases tried per class").

    python scripts/probe_faults.py [--keep DIR] [--only CLASS]

What it probes: the promises of docs/faults.md and docs/promises.md, as a careless or unlucky user would meet
them. Every case runs the real `mjilc` program in a subprocess (`python -m mjilc.cli`, in a temporary folder,
SIGINT and SIGTERM at their defaults) and checks its ending: exit 2, one line and nothing written for input
refused before the first trial; exit 1, status "failed" and the iterations kept for a fault found during the
run; exit 130, one line and a summary.json / sweep.json saying "interrupted" for SIGINT and SIGTERM; never a
traceback or death by a signal; summary.json's lists true to the folder (every file listed as written is there,
every other file is listed as stale, no temporary file left) and nothing created outside --out. Classes:

- user code: plug-in classes that raise, exit, have the wrong signature or return wrong values;
- physics: simulations that blew up (MuJoCo's instability warnings, a plant 1000 rad off);
- bounds: absurd magnitudes and resource requests in an experiment file;
- outputs: the summary and the disk after a success, a failure, an interrupt, a kill -9, under --force;
  collisions, symlinks, long names, a read-only parent, a full disk;
- endings: SIGINT and SIGTERM at start-up, mid-run and while writing for run, paper, sweep, crosscheck, bench,
  replay and identify; a second signal; kill -9 then a rerun; a sweep's workers after their parent's end;
- cli and dask: --scheduler-timeout against silent, closed and real schedulers, the threads reported, the
  bounds messages of the counts, non-finite arrays and CSVs, billion-sample and billion-trial requests;
- arm, lugre and drift: bad arm, LuGre and drift inputs refused up front, and their runs and endings.

Waiting is for conditions (a file appears, a handler is installed, CPU time used), each with a bound; no case
sleeps a fixed time. Prints one line per case, then a table of the classes (cases, end as promised, seconds);
exits 1 if any case breaks its promise.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

PLUGIN = textwrap.dedent('''
    import os, sys
    import numpy as np
    MODE = os.environ.get("PROBE_IMPORT", "")
    if MODE == "exit3":
        sys.exit(3)
    if MODE == "exit0":
        sys.exit(0)
    if MODE == "raise":
        raise RuntimeError("import boom")

    class Bad:
        def __init__(self, mode="ok", at=1, *, T=None, N=None, n_joints=1, model=None):
            if mode == "init":
                raise RuntimeError("init boom")
            if mode == "init_exit":
                sys.exit(4)
            self.mode, self.at, self.k = mode, at, 0

        def update(self, u, e):
            self.k += 1
            m = self.mode if self.k >= self.at else "ok"
            if m == "raise":
                raise RuntimeError("update boom")
            if m == "exit":
                sys.exit(5)
            if m == "exit0":
                sys.exit(0)
            if m == "shape":
                return np.zeros(3)
            if m == "strings":
                return ["a"] * len(u)
            if m == "nan":
                return np.full(len(u), np.nan)
            if m == "inf":
                return np.full(len(u), np.inf)
            if m == "none":
                return None
            if m == "complex":
                return np.zeros(len(u), complex)
            if m == "2d":
                return np.zeros((len(u), 2))
            return np.asarray(u) + 0.5 * np.asarray(e)

    class WrongSig:
        def __init__(self, *, T=None, N=None, n_joints=1, model=None):
            pass

        def update(self, u):
            return u

    class NoKeywords:
        def __init__(self):
            pass

        def update(self, u, e):
            return u
''')

# (class, case name, plug-in class, mode, at, import mode, expected ending: "refused" or "failed")
CASES = [
    ("user code", "module calls sys.exit(3) on import", "Bad", "ok", 1, "exit3", "refused"),
    ("user code", "module calls sys.exit(0) on import", "Bad", "ok", 1, "exit0", "refused"),
    ("user code", "module raises on import", "Bad", "ok", 1, "raise", "refused"),
    ("user code", "__init__ raises", "Bad", "init", 1, "", "refused"),
    ("user code", "__init__ calls sys.exit(4)", "Bad", "init_exit", 1, "", "refused"),
    ("user code", "__init__ takes no T/N/n_joints/model", "NoKeywords", "", 1, "", "refused"),
    ("user code", "update(u) has the wrong signature", "WrongSig", "", 1, "", "refused"),
]
CASES += [("user code", f"update {what} at its {'1st' if at == 1 else '2nd'} call", "Bad", mode, at, "", "failed")
          for mode, what in (("raise", "raises"), ("exit", "calls sys.exit(5)"), ("exit0", "calls sys.exit(0)"),
                             ("shape", "returns shape (3,)"), ("strings", "returns strings"),
                             ("nan", "returns NaN"), ("inf", "returns inf"), ("none", "returns None"),
                             ("complex", "returns complex"), ("2d", "returns (N, 2)"))
          for at in (1, 2)]


# The physics class runs the Python API in a subprocess (the up-front checks of a TOML file refuse these
# inputs before anything runs): (case name, code printing the result's status and message)
PHYSICS_PRELUDE = textwrap.dedent('''
    import mjilc
    from mjilc import learn, reference
    from mjilc.control.feedback import ControllerParams

    class Runaway:  # a user's plant, finite, 1000 rad off from sample `at` on
        def __init__(self, at):
            self.inner, self.at, self.calls, self.n_joints = mjilc.AnalyticJoint(), at, 0, 1
            self.params = self.inner.params
        def reset(self, q=0.0, qd=0.0):
            self.inner.reset(q, qd)
        def state(self):
            return self.inner.state()
        def step(self, torque, duration):
            self.calls += 1
            q, qd = self.inner.step(torque, duration)
            return (q + 1000.0 if self.calls >= self.at else q), qd
''')
PHYSICS = [
    (f"MuJoCo joint at K_P = {kp:g} (MuJoCo warns: unstable)",
     f"res = learn('conventional', plant=mjilc.MujocoJoint(), reference=reference.paper(), iterations=2, "
     f"controller=ControllerParams(kp={kp!r}, kd=0.0))")
    for kp in (1e7, 1e9, 1e12)
] + [
    ("a user's plant 1000 rad off in trial 0 (beyond 100 spans)",
     "res = learn('conventional', plant=Runaway(8), reference=reference.paper(), iterations=3)"),
    ("a user's plant 1000 rad off in trial 1 (the divergence test first)",
     "res = learn('conventional', plant=Runaway(408), reference=reference.paper(), iterations=3)"),
]


# The bounds class: an experiment file with one absurd value, run as `mjilc run`; each must be refused up front
# (exit 2, one line naming the key, nothing written; mjilc.limits). (case name, TOML text, what the line names)
_JOINT = '[experiment]\nname = "probe"\niterations = 3\n[plant]\nkind = "analytic"\n'
_ARM = ('[experiment]\nname = "probe"\niterations = 2\n[plant]\nrobot = "two_link"\nkind = "mujoco"\n'
        '[reference]\nkind = "paper"\nduration = 1.0\n')
BOUNDS = [
    ("thermal ambient -1e6 deg C", _JOINT + '[plant.drift]\nkind = "thermal"\ntheta_amb = -1e6\n', "theta_amb"),
    ("thermal ambient -300 deg C", _JOINT + '[plant.drift]\nkind = "thermal"\ntheta_amb = -300.0\n', "theta_amb"),
    ("scheduled f_c of 1e12 N m", _JOINT + '[plant.drift]\nkind = "schedule"\nfc = [0.2, 1e12]\n', "drift.fc[1]"),
    ("ramp to f_c = 1e12 N m", _JOINT + '[plant.drift]\nkind = "schedule"\nfc_end = 1e12\n', "fc_end"),
    ("ramp over 1e9 trials", _JOINT + '[plant.drift]\nkind = "schedule"\nfc_end = 0.1\ntrials = 1000000000\n',
     "drift.trials"),
    ("drift file with iterations = 1e9", _JOINT.replace("iterations = 3", "iterations = 1000000000")
     + '[plant.drift]\nkind = "schedule"\nfc_end = 0.1\n', "experiment.iterations"),
    ("LuGre file with iterations = 1e9", _JOINT.replace("iterations = 3", "iterations = 1000000000")
     + 'friction = "lugre"\n', "experiment.iterations"),
    ("arm with iterations = 1e9", _ARM.replace("iterations = 2", "iterations = 1000000000"), "experiment.iterations"),
    ("plant.fv = 1e25", _JOINT + "fv = 1e25\n", "plant.fv"),
    ("LuGre sigma1 = 1e25", _JOINT + 'friction = "lugre"\nsigma1 = 1e25\n', "plant.sigma1"),
    ("joint kp = 1e25", _JOINT + "[controller]\nkp = 1e25\n", "controller.kp"),
    ("arm kp = 1e25", _ARM + "[controller]\nkp = 1e25\n", "kp"),
    ("arm kd = 1e25", _ARM + "[controller]\nkd = 1e25\n", "kd"),
    ("arm amplitudes = [1e25]", _ARM + "amplitudes = [1e25]\n", "reference.amplitudes"),
    ("arm MJCF tool site 1e30 m away", _ARM.replace('kind = "mujoco"', 'kind = "mujoco"\nmjcf = "arm_far.xml"'),
     "1000 m"),
    ("arm MJCF tool site at NaN", _ARM.replace('kind = "mujoco"', 'kind = "mujoco"\nmjcf = "arm_nan.xml"'),
     "not finite"),
    ("joint MJCF body at NaN", _JOINT.replace('kind = "analytic"', 'kind = "mujoco"\nmjcf = "joint_nan.xml"'),
     "not finite"),
    ("reference CSV with NaN", _JOINT + '[reference]\nkind = "csv"\nfile = "nan.csv"\n', "non-finite"),
    ("reference CSV with inf", _JOINT + '[reference]\nkind = "csv"\nfile = "inf.csv"\n', "non-finite"),
    ("noise.variance = nan", _JOINT + "[noise]\nvariance = nan\n", "variance"),
    ("approach gamma = inf", _JOINT + '[[approach]]\nkind = "conventional"\ngamma = inf\n', "gamma"),
]


def bounds_files(folder: Path) -> None:
    """The MJCF and CSV files the bounds cases name."""
    import re

    from mjilc.plants.arm import asset_path as arm_asset
    from mjilc.plants.mujoco import asset_path

    src = arm_asset("two_link").read_text()
    site = re.search(r'<site name="tool" pos="[^"]*"', src).group(0)
    (folder / "arm_far.xml").write_text(src.replace(site, '<site name="tool" pos="1e30 0 0"'))
    (folder / "arm_nan.xml").write_text(src.replace(site, '<site name="tool" pos="nan 0 0"'))
    (folder / "joint_nan.xml").write_text(asset_path().read_text().replace('<body name="arm">',
                                                                            '<body name="arm" pos="0 NaN 0">'))
    (folder / "nan.csv").write_text("t,r\n0,0\n0.01,nan\n0.02,0\n")
    (folder / "inf.csv").write_text("t,r\n0,0\n0.01,inf\n0.02,0\n")


def run_bounds(folder: Path, text: str) -> dict:
    exp = folder / "e.toml"
    exp.write_text(text)
    out = folder / "out"
    proc = subprocess.run([sys.executable, "-m", "mjilc.cli", "run", str(exp), "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=600)
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    return {"exit": proc.returncode, "line": lines[-1] if lines else "", "lines": len(lines),
            "traceback": "Traceback" in proc.stderr, "written": out.exists()}


def run_physics(code: str) -> dict:
    full = PHYSICS_PRELUDE + code + "\nprint(res.status)\nprint(res.message)\n"
    proc = subprocess.run([sys.executable, "-c", full], capture_output=True, text=True, timeout=600)
    out = proc.stdout.splitlines()
    return {"exit": proc.returncode, "status": out[0] if out else None, "message": out[1] if len(out) > 1 else "",
            "traceback": "Traceback" in proc.stderr}


def experiment(folder: Path, cls: str, mode: str, at: int) -> Path:
    options = f'[approach.options]\nmode = "{mode}"\nat = {at}\n' if cls == "Bad" else ""
    text = textwrap.dedent(f'''
        [experiment]
        name = "probe"
        iterations = 3
        [plant]
        kind = "analytic"
        [outputs]
        figures = false
        rerun = false
        [[approach]]
        name = "mine"
        kind = "plugin.py:{cls}"
    ''') + options
    path = folder / "e.toml"
    path.write_text(text)
    return path


def run_case(folder: Path, cls: str, mode: str, at: int, imp: str) -> dict:
    (folder / "plugin.py").write_text(PLUGIN)
    exp = experiment(folder, cls, mode, at)
    out = folder / "out"
    env = {**os.environ, "PROBE_IMPORT": imp}
    proc = subprocess.run([sys.executable, "-m", "mjilc.cli", "run", str(exp), "--out", str(out), "--quiet"],
                          capture_output=True, text=True, env=env, timeout=600)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    got = {"exit": proc.returncode, "stderr": lines[-1] if lines else "", "lines": len(lines),
           "traceback": "Traceback" in proc.stderr, "status": None, "done": None, "rows": None,
           "written": out.exists()}
    summary = out / "summary.json"
    if summary.exists():
        s = json.loads(summary.read_text())
        got["status"], got["done"] = s["status"], s.get("iterations_done")
        norms = out / "error_norms.csv"
        if norms.exists():
            with open(norms) as f:
                got["rows"] = len(list(csv.DictReader(f)))
        else:
            got["rows"] = 0
    return got


def holds(expected: str, got: dict) -> bool:
    if got["traceback"] or got["lines"] != 1:
        return False
    if expected == "refused":
        return got["exit"] == 2 and not got["written"]
    return got["exit"] == 1 and got["status"] == "failed" and got["done"] == got["rows"]


# ------------------------------------------------------------------ the program, its processes and the disk

PROGRAM = [sys.executable, "-m", "mjilc.cli"]
DATA = Path(__file__).resolve().parents[1] / "mjilc" / "data" / "bam-xl330"
HIDDEN = re.compile(r"^\.")  # a temporary (".NAME.XXXXXXXX.tmp") or a probe file: none may stay after an ending
BOUND_S = 600.0  # every wait is for a condition; this bound only turns a hang into a failed case
Case = tuple[str, bool, str]  # (name, ends as promised, what was seen)


def _default_signals() -> None:
    """In the child: SIGINT and SIGTERM at their defaults (a probe started with `&` inherits SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def ending(code: int, err: str) -> dict:
    lines = [line for line in err.splitlines() if line.strip()]
    return {"exit": code, "line": lines[-1] if lines else "", "lines": len(lines), "traceback": "Traceback" in err,
            "err": err}


def program(args: list[str], cwd: Path, *, env: dict | None = None, prefix: list[str] | None = None) -> dict:
    """`mjilc ARGS` in `cwd`, to its end; its ending."""
    t0 = time.monotonic()
    proc = subprocess.run([*(prefix or []), *PROGRAM, *args], cwd=cwd, capture_output=True, text=True, env=env,
                          timeout=BOUND_S * 2, preexec_fn=_default_signals)
    got = ending(proc.returncode, proc.stderr)
    got["seconds"] = time.monotonic() - t0
    Path(f"{cwd}.stderr").write_text(proc.stderr)  # beside the case's folder, for a failure's whole story
    return got


def one_line(got: dict, code: int) -> bool:
    return got["exit"] == code and got["lines"] == 1 and not got["traceback"]


def said(got: dict) -> str:
    return f"exit {got['exit']}, {got['lines']} line(s); {got['line'][:150]}"


class Spawned:
    """`mjilc ARGS` started in a session of its own, stderr read by a thread; leaving the block kills the group
    by its id (SIGKILL) and reaps it, so no case leaves a process behind."""

    def __init__(self, args: list[str], cwd: Path, *, python: list[str] | None = None):
        self.proc = subprocess.Popen(python or [*PROGRAM, *args], cwd=cwd, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, start_new_session=True,
                                     preexec_fn=_default_signals)
        self.chunks: list[str] = []
        self.reader = threading.Thread(target=lambda: self.chunks.extend(iter(self.proc.stderr.readline, "")),
                                       daemon=True)
        self.reader.start()

    def __enter__(self) -> "Spawned":
        return self

    def __exit__(self, *exc) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait()

    def err(self) -> str:
        return "".join(self.chunks)

    def finish(self) -> dict:
        """Wait (bounded) for the end; its ending."""
        try:
            self.proc.wait(timeout=BOUND_S)
        except subprocess.TimeoutExpired:
            return ending(-999, "hung: no ending within the bound\n")
        self.reader.join(timeout=60)
        return ending(self.proc.returncode, self.err())


def wait_for(condition, proc: subprocess.Popen | None = None, *, bound: float = BOUND_S, poll: float = 0.002) -> bool:
    """Poll `condition()` until true (True), the process ends first or `bound` s pass (False)."""
    deadline = time.monotonic() + bound
    while not condition():
        if proc is not None and proc.poll() is not None:
            return bool(condition())
        if time.monotonic() > deadline:
            return False
        time.sleep(poll)
    return True


def catches(pid: int, sig: int) -> bool:
    """Whether `pid` has a handler for `sig` (SigCgt of /proc/PID/status)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return False


def cpu(pid: int) -> float:
    """CPU seconds (user + system) of `pid`, 0 when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
                cmd = Path(f"/proc/{entry}/cmdline").read_bytes()
            except OSError:
                continue
            if int(stat.rpartition(")")[2].split()[1]) == pid and b"resource_tracker" not in cmd:
                out.append(int(entry))
    return out


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        return False


_IMPORT_CPU: list[float] = []


def import_cpu() -> float:
    """CPU seconds of `import mjilc.cli` in a child, measured once: "mid-run" is this plus 1 s of CPU."""
    if not _IMPORT_CPU:
        import resource

        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-c", "import mjilc.cli"], check=True, timeout=BOUND_S)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        _IMPORT_CPU.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return _IMPORT_CPU[0]


_HEAVY_CPU: list[float] = []
HEAVY = ("import mjilc.cli as c; c.build_parser(); import mjilc.learning.driver, mjilc.experiments.runner, "
         "mjilc.experiments.crosscheck, mjilc.experiments.bench, mjilc.servo.replay, mjilc.servo.identify, "
         "matplotlib.pyplot, mujoco, scipy.optimize")


def heavy_cpu() -> float:
    """CPU seconds of a child importing what the commands import (numpy, scipy, MuJoCo, matplotlib and mjilc's
    modules), measured once: "mid-run" for crosscheck, bench, replay and identify is this plus 0.5 s of CPU."""
    if not _HEAVY_CPU:
        import resource

        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-c", HEAVY], check=True, timeout=BOUND_S, stdout=subprocess.DEVNULL)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        _HEAVY_CPU.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return _HEAVY_CPU[0]


def entries(folder: Path) -> set[str]:
    try:
        return set(os.listdir(folder))
    except OSError:
        return set()


def leftovers(folder: Path) -> list[str]:
    return sorted(n for n in entries(folder) if HIDDEN.match(n))


def csv_rows(path: Path) -> int:
    with open(path) as f:
        return len(list(csv.DictReader(f)))


def disk_truth(out: Path, *, status: str | None = None, stale: set[str] | None = None) -> tuple[bool, str]:
    """summary.json against the folder: written = on disk, the rest of the folder listed as stale, nothing
    listed missing that is on disk unless stale, no temporary left, iterations_done = the CSV's rows; `status`
    and `stale` when given must match."""
    path = out / "summary.json"
    if not path.is_file():
        return False, f"no summary.json in {out.name} ({sorted(entries(out))})"
    s = json.loads(path.read_text())
    outs = s.get("outputs", {})
    written, missing, listed_stale = set(outs.get("written", [])), set(outs.get("missing", [])), set(outs.get("stale", []))
    disk = {n for n in entries(out) if not HIDDEN.match(n)}
    problems = []
    if written - disk:
        problems.append(f"listed as written, not on disk: {sorted(written - disk)}")
    if disk - written - listed_stale:
        problems.append(f"on disk, not listed: {sorted(disk - written - listed_stale)}")
    if listed_stale - disk:
        problems.append(f"listed as stale, not on disk: {sorted(listed_stale - disk)}")
    if (missing & disk) - listed_stale:
        problems.append(f"listed as missing, on disk: {sorted((missing & disk) - listed_stale)}")
    if leftovers(out):
        problems.append(f"temporaries left: {leftovers(out)}")
    if "error_norms.csv" in written and csv_rows(out / "error_norms.csv") != s.get("iterations_done"):
        problems.append(f"iterations_done {s.get('iterations_done')} but {csv_rows(out / 'error_norms.csv')} CSV rows")
    if status is not None and s.get("status") != status:
        problems.append(f"status {s.get('status')!r}, expected {status!r}")
    if stale is not None and listed_stale != stale:
        problems.append(f"stale {sorted(listed_stale)}, expected {sorted(stale)}")
    return not problems, (f"status {s.get('status')}, written {len(written)}, missing {len(missing)}, stale "
                          f"{len(listed_stale)}" + ("; " + "; ".join(problems) if problems else ""))


def experiment_text(*, name: str = "p", iterations: int = 3, figures: bool = True, rerun: bool = True,
                    csv_on: bool = True, extra: str = "") -> str:
    return (f'[experiment]\nname = "{name}"\niterations = {iterations}\n[plant]\nkind = "analytic"\n'
            f"[outputs]\nfigures = {str(figures).lower()}\nrerun = {str(rerun).lower()}\ncsv = {str(csv_on).lower()}\n"
            + extra)


def fresh(root: Path, name: str) -> Path:
    folder = root / name
    if folder.exists():
        import shutil

        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    return folder


def case_folder(root: Path, klass: str):
    counter = iter(range(10**6))
    return lambda: fresh(root, f"{klass.replace(' ', '_')}{next(counter):03d}")


# ------------------------------------------------------------------ outputs and the summary

def _interrupt_run(folder: Path, text: str, sig: int, moment: str, args: list[str] | None = None) -> tuple[dict, Path]:
    """`mjilc run` (or `args`) signalled mid-learning (error_norms.csv written: a trial done) or while writing
    (its first figure there); its ending and its --out."""
    (folder / "e.toml").write_text(text)
    out = folder / "out"
    args = args or ["run", "e.toml", "--out", str(out), "--quiet"]
    with Spawned(args, folder) as p:
        mark = {"mid-learning": "error_norms.csv", "while writing": "*.png"}[moment]  # a trial done; a figure
        if not wait_for(lambda: _appeared(out, mark), p.proc, poll=0.0005):
            got = p.finish()
            got["line"] = f"ended before {mark} appeared: " + got["line"]
            return got, out
        p.proc.send_signal(sig)
        return p.finish(), out


def outputs_cases(root: Path):
    new = case_folder(root, "outputs")

    def run(folder: Path, text: str, *args: str, out: str = "out") -> dict:
        (folder / "e.toml").write_text(text)
        return program(["run", "e.toml", "--out", out, "--quiet", *args], folder)

    f = new()
    got = run(f, experiment_text(rerun=True))
    ok, what = disk_truth(f / "out", status="completed", stale=set())
    yield "a success with CSV, figures and recording", got["exit"] == 0 and ok, what
    f = new()
    got = run(f, experiment_text(figures=False, rerun=False, csv_on=False))
    ok, what = disk_truth(f / "out", status="completed", stale=set())
    ok = ok and entries(f / "out") == {"summary.json"}
    yield "a success writing the summary only", got["exit"] == 0 and ok, what
    f = new()
    got = program(["paper", "--plant", "analytic", "--iterations", "1", "--no-rerun", "--out", "out", "--quiet"], f)
    ok, what = disk_truth(f / "out", status="completed", stale=set())
    yield "paper with one iteration (no fig4.png)", got["exit"] == 0 and ok and not (f / "out" / "fig4.png").exists(), what
    for at in (1, 2):
        f = new()
        (f / "plugin.py").write_text(PLUGIN)
        text = experiment_text() + ('[[approach]]\nname = "mine"\nkind = "plugin.py:Bad"\n'
                                    f'[approach.options]\nmode = "raise"\nat = {at}\n')
        got = run(f, text)
        ok, what = disk_truth(f / "out", status="failed")
        yield f"a plug-in failure at update call {at}", one_line(got, 1) and ok, what
    for moment in ("mid-learning", "while writing"):
        for sig in (signal.SIGINT, signal.SIGTERM):
            f = new()
            got, out = _interrupt_run(f, experiment_text(iterations=400 if moment == "mid-learning" else 3), sig,
                                      moment)
            ok, what = disk_truth(out, status="interrupted")
            yield f"{sig.name} {moment}", one_line(got, 130) and ok, f"{said(got)}; {what}"
    # --force over an earlier run's outputs
    f = new()
    run(f, experiment_text())
    before = entries(f / "out") - {"summary.json"}
    got = run(f, experiment_text(figures=False, rerun=False), "--force")
    ok, what = disk_truth(f / "out", status="completed", stale=before - {"error_norms.csv"})
    yield "--force over a run with figures and recording, now without", got["exit"] == 0 and ok, what
    f = new()
    run(f, experiment_text())
    got = run(f, experiment_text(), "--force")
    ok, what = disk_truth(f / "out", status="completed", stale=set())
    yield "--force over the same run (every file rewritten)", got["exit"] == 0 and ok, what
    f = new()
    run(f, experiment_text(rerun=False))
    (f / "out" / "notes.txt").write_text("mine")
    got = run(f, experiment_text(rerun=False, figures=False), "--force")
    ok, what = disk_truth(f / "out", status="completed")
    s = json.loads((f / "out" / "summary.json").read_text())
    ok = ok and "notes.txt" not in s["outputs"]["written"] and (f / "out" / "notes.txt").read_text() == "mine"
    yield "--force beside a user's own file (kept, never listed as written)", got["exit"] == 0 and ok, what
    f = new()
    run(f, experiment_text(rerun=False))
    before = {n: (f / "out" / n).stat().st_mtime_ns for n in entries(f / "out")}
    got = run(f, experiment_text(rerun=False))
    after = {n: (f / "out" / n).stat().st_mtime_ns for n in entries(f / "out")}
    yield "a non-empty --out without --force", one_line(got, 2) and before == after, said(got)
    # collisions and containment, found before the first trial
    outside = root / "outside.json"

    def collide(name: str, make) -> Case:
        f = new()
        out = f / "out"
        out.mkdir()
        (out / "keep.txt").write_text("x")
        outside.write_text("{}")
        make(out / name, f)
        before = entries(out)
        got = run(f, experiment_text(), "--force")
        ok = one_line(got, 2) and entries(out) == before and outside.read_text() == "{}"
        return ok, said(got)

    for name in ("error_norms.csv", "fig3.png", "p.rrd", "summary.json", "friction.png"):
        ok, what = collide(name, lambda p, f: p.mkdir())
        yield f"--out holds a folder named {name}", ok, what
    ok, what = collide("fig4.png", lambda p, f: os.mkfifo(p))
    yield "--out holds a FIFO named fig4.png", ok, what
    for name in ("summary.json", "fig3.png", "error_norms.csv"):
        ok, what = collide(name, lambda p, f: p.symlink_to(outside))
        yield f"{name} is a symlink out of --out", ok, what
    ok, what = collide("p.rrd", lambda p, f: p.symlink_to(root / "nowhere" / "x.rrd"))
    yield "p.rrd is a dangling symlink out of --out", ok, what
    ok, what = collide("fig5.png", lambda p, f: p.symlink_to("keep.txt"))
    yield "fig5.png is a symlink inside --out", ok, what
    # --out itself
    for label, make in (("an existing regular file", lambda f: (f / "out").write_text("x")),
                        ("beneath a regular file", lambda f: (f / "file").write_text("x"))):
        f = new()
        make(f)
        got = run(f, experiment_text(), out="out" if "existing" in label else "file/sub")
        yield f"--out is {label}", one_line(got, 2) and entries(f) == {"e.toml", "out" if "existing" in label else "file"}, said(got)
    f = new()
    got = run(f, experiment_text(), out="/dev/null")
    yield "--out is /dev/null", one_line(got, 2), said(got)
    for n, code in ((300, 2), (256, 2), (255, 0)):
        f = new()
        got = run(f, experiment_text(), out="x" * n)
        made = entries(f) - {"e.toml"}
        good = one_line(got, 2) and not made if code == 2 else got["exit"] == 0 and disk_truth(f / ("x" * n))[0]
        yield f"--out named with {n} bytes", good, said(got)
    f = new()
    deep = "/".join(["d" * 200] * 21)  # 4220 bytes > PATH_MAX = 4096
    got = run(f, experiment_text(), out=deep)
    yield "--out path of 4220 bytes", one_line(got, 2) and entries(f) == {"e.toml"}, said(got)
    for n, code in ((300, 2), (101, 2), (100, 0)):
        f = new()
        got = run(f, experiment_text(name="n" * n))
        good = one_line(got, 2) and entries(f) == {"e.toml"} if code == 2 else got["exit"] == 0 and disk_truth(f / "out")[0]
        yield f"experiment.name of {n} characters", good, said(got)
    f = new()
    (f / "parent").mkdir()
    got = run(f, experiment_text(), out="parent/out")
    yield "nothing is created beside a new --out", got["exit"] == 0 and entries(f / "parent") == {"out"}, said(got)
    # a read-only parent: root ignores the mode, so the program runs without CAP_DAC_OVERRIDE (docs/faults.md)
    nocap = ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner",
             "--inh-caps", "-dac_override,-dac_read_search,-fowner"]
    for label, pre_made, code in (("an existing --out in a read-only parent", True, 0),
                                  ("a new --out in a read-only parent", False, 2)):
        f = new()
        (f / "parent").mkdir()
        if pre_made:
            (f / "parent" / "out").mkdir()
        (f / "e.toml").write_text(experiment_text())
        os.chmod(f / "parent", 0o555)
        try:
            got = program(["run", "e.toml", "--out", "parent/out", "--quiet"], f, prefix=nocap)
        finally:
            os.chmod(f / "parent", 0o755)
        ok = entries(f / "parent") == ({"out"} if pre_made else set())
        ok = ok and (got["exit"] == 0 and disk_truth(f / "parent" / "out")[0] if code == 0 else one_line(got, 2))
        yield label + " (temporaries inside --out only)", ok, said(got)
    f = new()
    (f / "out").mkdir()
    (f / "e.toml").write_text(experiment_text())
    os.chmod(f / "out", 0o555)
    try:
        got = program(["run", "e.toml", "--out", "out", "--quiet", "--force"], f, prefix=nocap)
    finally:
        os.chmod(f / "out", 0o755)
    yield "a read-only --out", one_line(got, 2) and entries(f / "out") == set(), said(got)
    # a full disk: a private tmpfs (the mount dies with the namespace; the folder is copied out to be checked)
    for label, size, fill, code in (("a disk full before the run (150 KiB tmpfs, filled)", "150k", True, 2),
                                    ("a disk that fills while the recording is written (1.5 MiB tmpfs)", "1500k",
                                     False, 1)):
        f = new()
        (f / "e.toml").write_text(experiment_text(iterations=3))
        (f / "disk").mkdir()
        script = (f"mount -t tmpfs -o size={size} tmpfs disk && "
                  + ("dd if=/dev/zero of=disk/fill bs=1k count=200 2>/dev/null; " if fill else "")
                  + f"{sys.executable} -m mjilc.cli run e.toml --out disk/out --quiet; echo \"exit=$?\" >&2; "
                  "if [ -d disk/out ]; then cp -a disk/out copy; fi")
        proc = subprocess.run(["unshare", "-m", "sh", "-c", script], cwd=f, capture_output=True, text=True,
                              timeout=BOUND_S, preexec_fn=_default_signals)
        m = re.search(r"exit=(\d+)", proc.stderr)
        if m is None or "mount" in proc.stderr.split("exit=")[0].lower() and "permission" in proc.stderr.lower():
            yield label, False, f"could not make the tmpfs: {proc.stderr.strip()[:150]}"
            continue
        got = ending(int(m.group(1)), proc.stderr.split("exit=")[0])
        if code == 2:
            ok, what = one_line(got, 2) and not (f / "copy").exists(), said(got)
        else:
            truth, what = disk_truth(f / "copy", status="failed")
            ok, what = one_line(got, 1) and truth, f"{said(got)}; {what}"
        yield label, ok, what
    # the sweep's folder
    sweep = experiment_text(rerun=False) + "[sweep]\nseed_count = 2\n"

    def sweep_run(folder: Path, text: str, *args: str, out: str = "out") -> dict:
        (folder / "s.toml").write_text(text)
        return program(["sweep", "s.toml", "--out", out, "--quiet", "--workers", "1", *args], folder)

    f = new()
    got = sweep_run(f, sweep)
    full = {"sweep.csv", "sweep_summary.csv", "fig4_band.png", "sweep.json"}
    problems = sweep_truth(f / "out", "completed")
    yield "a sweep's success", got["exit"] == 0 and entries(f / "out") == full and not problems, "; ".join(problems) or said(got)
    got = sweep_run(f, sweep.replace("figures = true", "figures = false"), "--force")
    problems = sweep_truth(f / "out", "completed")
    yield ("a sweep --force over one with a figure, now without", got["exit"] == 0 and not problems
           and entries(f / "out") == full - {"fig4_band.png"}, "; ".join(problems) or sorted(entries(f / "out")))
    for name, make in (("sweep.json", lambda p: p.mkdir()), ("sweep.csv", lambda p: p.symlink_to(outside))):
        f = new()
        (f / "out").mkdir()
        outside.write_text("{}")
        make(f / "out" / name)
        got = sweep_run(f, sweep, "--force")
        yield f"a sweep whose --out holds {'a folder' if name == 'sweep.json' else 'a symlink out of it'} named {name}", one_line(got, 2) and outside.read_text() == "{}", said(got)
    f = new()
    got = sweep_run(f, sweep, out="s" * 300)
    yield "a sweep --out named with 300 bytes", one_line(got, 2) and entries(f) == {"s.toml"}, said(got)
    # kill -9, then the same command again with --force
    for moment in ("mid-learning", "while writing"):
        f = new()
        (f / "e.toml").write_text(experiment_text(iterations=400 if moment == "mid-learning" else 3))
        with Spawned(["run", "e.toml", "--out", "out", "--quiet"], f) as p:
            mark = "error_norms.csv" if moment == "mid-learning" else "fig3.png"
            reached = wait_for(lambda: (f / "out" / mark).exists(), p.proc)
            p.proc.send_signal(signal.SIGKILL)
            p.finish()
        (f / "e.toml").write_text(experiment_text(iterations=3))
        got = program(["run", "e.toml", "--out", "out", "--quiet", "--force"], f)
        ok, what = disk_truth(f / "out", status="completed", stale=set())
        yield f"kill -9 {moment}, then the run again with --force", reached and got["exit"] == 0 and ok, what


# ------------------------------------------------------------------ endings of every command

ENDING_EXPERIMENT = experiment_text(iterations=400, rerun=False)
WRITING_EXPERIMENT = experiment_text(iterations=3, rerun=True)


def command_args(name: str, folder: Path, moment: str) -> tuple[list[str], Path | None, str | None]:
    """(arguments, the --out folder or None, the file whose appearance means "writing") for `name`."""
    long = moment != "while writing"
    (folder / "e.toml").write_text(ENDING_EXPERIMENT if long else WRITING_EXPERIMENT)
    (folder / "s.toml").write_text((ENDING_EXPERIMENT if long else experiment_text(iterations=3, rerun=False))
                                   + f"[sweep]\nseed_count = {400 if long else 4}\n")
    logs = [str(p) for p in sorted((DATA / "processed").glob("*.json"))]
    out = folder / "out"
    return {
        "run": (["run", "e.toml", "--out", str(out), "--quiet"], out, "fig3.png"),
        "paper": (["paper", "--plant", "analytic", "--out", str(out), "--quiet"]
                  + ([] if long else ["--iterations", "3"]), out, "fig3.png"),
        "sweep": (["sweep", "s.toml", "--out", str(out), "--workers", "1", "--quiet"], out, "sweep_summary.csv"),
        "crosscheck": (["crosscheck"], None, None),
        "bench": (["bench", "--quick", "--out", str(folder / "bench.json")], None, None),
        "replay": (["replay", str(DATA / "bam-params" / "m1.json"), *logs, "--out", str(out)], out, "*.png"),
        "identify": (["identify", *logs, "--out", str(out)], out, "*.png"),
    }[name]


def _appeared(out: Path, mark: str) -> bool:
    if mark.startswith("*"):
        return any(n.endswith(mark[1:]) and not n.startswith(".") for n in entries(out))
    return (out / mark).exists()


def sweep_truth(out: Path, status: str) -> list[str]:
    """sweep.json against the folder: its status, and its "outputs" (written on disk, nothing else of the
    sweep's there, nothing listed missing on disk, no temporary)."""
    if not (out / "sweep.json").is_file():
        return [f"no sweep.json ({sorted(entries(out))})"]
    s = json.loads((out / "sweep.json").read_text())
    problems = [] if s.get("status") == status else [f"sweep.json status {s.get('status')!r}"]
    outs = s.get("outputs")
    if outs is None:
        return problems + ["sweep.json lists no outputs"]
    disk = {n for n in entries(out) if not HIDDEN.match(n)}
    written, missing = set(outs["written"]), set(outs["missing"])
    if written - disk or disk - written or missing & disk:
        problems.append(f"written {sorted(written)}, missing {sorted(missing)}, on disk {sorted(disk)}")
    if leftovers(out):
        problems.append(f"temporaries left: {leftovers(out)}")
    return problems


def judge_ending(name: str, got: dict, folder: Path, out: Path | None, moment: str) -> tuple[bool, str]:
    """The promise of an interrupted `name`: exit 130, one line, no traceback, no temporary; run and paper: a
    summary true to the disk saying "interrupted" (or, at start-up, no folder at all); sweep: sweep.json
    "interrupted" and its outputs true to the disk; the others: the line naming the command and the signal, and
    their closing files (bench.json, replay.json, identified.toml and identify.json) never written."""
    if got["exit"] == 0 and moment == "while writing":
        return False, "finished before the signal came: " + said(got)
    problems = [] if one_line(got, 130) else [said(got)]
    if out is not None and leftovers(out):
        problems.append(f"temporaries left: {leftovers(out)}")
    if name in ("run", "paper"):
        if out.exists():
            ok, what = disk_truth(out, status="interrupted")
            if not ok:
                problems.append(what)
    elif name == "sweep":
        if out.exists():
            problems += sweep_truth(out, "interrupted")
    else:
        closing = {"bench": [folder / "bench.json"], "replay": [folder / "out" / "replay.json"],
                   "identify": [folder / "out" / "identify.json", folder / "out" / "identified.toml"],
                   "crosscheck": []}[name]
        problems += [f"{c.name} written by an interrupted {name}" for c in closing if c.exists()]
        # two signals sent together: Python runs the lower-numbered one's handler first, and either may be named
        want = {f"mjilc: interrupted: mjilc {name} ended by {s} before it finished; its outputs are not complete"
                for s in got.get("sigs", [got.get("sig", "")])}
        if moment != "start-up" and got["line"] not in want:
            problems.append(f"said {got['line']!r}")
    return not problems, "; ".join(problems) or said(got)


def signal_at(name: str, sig: int, moment: str, folder: Path, *, second: int | None = None,
              after_line: bool = False) -> dict:
    args, out, mark = command_args(name, folder, moment)
    with Spawned(args, folder) as p:
        if moment == "start-up":  # as soon as mjilc.startup's handler is there
            reached = wait_for(lambda: catches(p.proc.pid, signal.SIGTERM), p.proc, poll=0.0005)
        elif moment == "while importing":  # in the command's own imports of numpy, scipy, MuJoCo, matplotlib
            busy = import_cpu() + 1.0
            reached = wait_for(lambda: cpu(p.proc.pid) >= busy, p.proc)
        elif moment == "mid-run" and name in ("run", "paper", "sweep"):  # a trial done; the tasks started
            mark = "sweep.json" if name == "sweep" else "error_norms.csv"
            reached = wait_for(lambda: (out / mark).exists(), p.proc)
        elif moment == "mid-run":  # past those imports
            busy = heavy_cpu() + 0.5
            reached = wait_for(lambda: cpu(p.proc.pid) >= busy, p.proc)
        else:
            reached = wait_for(lambda: _appeared(out, mark), p.proc, poll=0.0005)
        if reached:
            p.proc.send_signal(sig)
            if second is not None:
                if after_line:  # while the program shuts down, after its line
                    wait_for(lambda: p.err().strip() != "", p.proc, poll=0.0005)
                try:
                    p.proc.send_signal(second)
                except ProcessLookupError:
                    pass
        got = p.finish()
    Path(f"{folder}.stderr").write_text(got["err"])  # beside the case's folder, for a failure's whole story
    got["sig"] = signal.Signals(sig).name
    got["sigs"] = [got["sig"]] + ([signal.Signals(second).name] if second is not None and not after_line else [])
    if not reached:
        got["exit"] = got["exit"] if got["exit"] != 0 else -998
        got["line"] = f"the {moment} moment never came: " + got["line"]
    return got


def endings_cases(root: Path):
    new = case_folder(root, "endings")
    for name in ("run", "paper", "sweep", "crosscheck", "bench", "replay", "identify"):
        moments = ["start-up", "while importing", "mid-run"] + (["while writing"] if name in ("run", "paper", "sweep", "replay",
                                                                          "identify") else [])
        for moment in moments:
            for sig in (signal.SIGINT, signal.SIGTERM):
                f = new()
                got = signal_at(name, sig, moment, f)
                out = command_args(name, f, moment)[1]
                ok, what = judge_ending(name, got, f, out, moment)
                yield f"{name}: {sig.name} {moment}", ok, what
    # a second signal
    for name, moment, first, second, after in (
            ("run", "mid-run", signal.SIGINT, signal.SIGINT, False),
            ("run", "mid-run", signal.SIGTERM, signal.SIGTERM, False),
            ("run", "mid-run", signal.SIGINT, signal.SIGTERM, False),
            ("run", "while importing", signal.SIGTERM, signal.SIGTERM, False),
            ("run", "while importing", signal.SIGINT, signal.SIGTERM, False),
            ("bench", "mid-run", signal.SIGTERM, signal.SIGINT, False),
            ("paper", "while writing", signal.SIGTERM, signal.SIGTERM, False),
            ("paper", "while writing", signal.SIGINT, signal.SIGINT, True),
            ("sweep", "mid-run", signal.SIGINT, signal.SIGINT, False),
            ("sweep", "while writing", signal.SIGTERM, signal.SIGINT, True),
            ("replay", "mid-run", signal.SIGTERM, signal.SIGTERM, False),
            ("crosscheck", "mid-run", signal.SIGINT, signal.SIGTERM, True)):
        f = new()
        got = signal_at(name, first, moment, f, second=second, after_line=after)
        out = command_args(name, f, moment)[1]
        ok, what = judge_ending(name, got, f, out, moment)
        when = "after its line" if after else "at once"
        yield f"{name}: {first.name} {moment}, then {second.name} {when}", ok, what
    # kill -9, then a rerun with --force
    for name in ("run", "paper", "sweep"):
        f = new()
        args, out, _ = command_args(name, f, "mid-run")
        with Spawned(args, f) as p:
            busy = import_cpu() + 1.0
            reached = wait_for(lambda: cpu(p.proc.pid) >= busy and out.exists(), p.proc)
            p.proc.send_signal(signal.SIGKILL)
            p.finish()
        args, out, _ = command_args(name, f, "while writing")
        got = program([*args, "--force"], f)
        if name == "sweep":
            problems = sweep_truth(out, "completed")
            ok, what = not problems, "; ".join(problems) or f"sweep.json completed; {sorted(entries(out))}"
        else:
            ok, what = disk_truth(out, status="completed", stale=set())
        yield f"{name}: kill -9 mid-run, then again with --force", reached and got["exit"] == 0 and ok, what
    # a sweep's workers after their parent's end
    for label, sig, group in (("kill -9 of the parent", signal.SIGKILL, False),
                              ("SIGTERM of the parent", signal.SIGTERM, False),
                              ("SIGINT to the whole group (Ctrl-C)", signal.SIGINT, True)):
        f = new()
        (f / "s.toml").write_text(experiment_text(iterations=50, rerun=False) + "[sweep]\nseed_count = 400\n")
        with Spawned(["sweep", "s.toml", "--out", "out", "--workers", "2", "--threads", "1"], f) as p:
            # the pool is up and working: two workers, each past its imports (1 s of CPU)
            up = wait_for(lambda: len(children(p.proc.pid)) == 2
                          and all(cpu(w) >= 1.0 for w in children(p.proc.pid)), p.proc)
            workers = children(p.proc.pid)
            (os.killpg if group else os.kill)(p.proc.pid, sig)
            got = p.finish()
            gone = wait_for(lambda: not any(alive(w) for w in workers), bound=120)
        Path(f"{f}.stderr").write_text(got["err"])
        status = json.loads((f / "out" / "sweep.json").read_text())["status"] if (f / "out" / "sweep.json").exists() else None
        if sig == signal.SIGKILL:
            ok = up and len(workers) == 2 and gone
        else:
            ok = up and len(workers) == 2 and gone and got["exit"] == 130 and status == "interrupted" and not got["traceback"]
        yield (f"sweep, 2 workers: {label}", ok, f"{len(workers)} workers, gone: {gone}; exit {got['exit']}, "
               f"sweep.json {status}" + ("; a traceback: " + got["line"] if got["traceback"] else ""))


# ------------------------------------------------------------------ CLI options and Dask

class Listener:
    """A TCP listener on 127.0.0.1 that accepts and then stays silent, closes at once or writes junk."""

    def __init__(self, behaviour: str):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.behaviour, self.conns = behaviour, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            if self.behaviour == "close":
                conn.close()
            elif self.behaviour == "junk":
                conn.sendall(b"HTTP/1.1 200 OK\r\n\r\nhello")
                self.conns.append(conn)
            else:
                self.conns.append(conn)

    def close(self) -> None:
        self.sock.close()
        for c in self.conns:
            c.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# [reference] last: a case's extra reference keys (amplitudes, start_pose) are appended to it
ARM_TEXT = ('[experiment]\nname = "arm"\niterations = 2\n[plant]\nrobot = "two_link"\nkind = "mujoco"\n'
            '[outputs]\nrerun = false\nfigures = false\n[reference]\nkind = "paper"\nduration = 1.0\n')
JOINT = experiment_text(rerun=False, figures=False)


def refused(folder: Path, text: str, needle: str | tuple[str, ...], *args: str, command: str = "run",
            files: dict[str, str] | None = None) -> Case:
    """`mjilc COMMAND file ARGS`: exit 2, one line naming `needle`, nothing written."""
    for name, content in (files or {}).items():
        (folder / name).write_text(content)
    (folder / "e.toml").write_text(text)
    got = program([command, "e.toml", "--out", "out", "--quiet", *args], folder)
    needles = (needle,) if isinstance(needle, str) else needle
    ok = one_line(got, 2) and not (folder / "out").exists() and all(n in got["line"] for n in needles)
    ok = ok and "unknown key" not in got["line"]  # refused for the case's reason, not a typo of the probe's
    return ok, said(got)


def cli_cases(root: Path):
    new = case_folder(root, "cli")
    sweep = experiment_text(rerun=False) + "[sweep]\nseed_count = 2\n"
    # --scheduler-timeout: the time to a refusal past the import of distributed (measured by the closed port)
    f = new()
    (f / "s.toml").write_text(sweep)
    closed = program(["sweep", "s.toml", "--out", "out", "--quiet", "--scheduler",
                      f"tcp://127.0.0.1:{free_port()}", "--scheduler-timeout", "3"], f)
    yield "a closed port with --scheduler-timeout 3", one_line(closed, 2) and "within 3 s" in closed["line"], \
        f"{closed['seconds']:.1f} s; {said(closed)}"
    for behaviour in ("silent", "close", "junk"):
        f = new()
        (f / "s.toml").write_text(sweep)
        lis = Listener(behaviour)
        try:
            got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--scheduler",
                           f"tcp://127.0.0.1:{lis.port}", "--scheduler-timeout", "3"], f)
        finally:
            lis.close()
        # bounded: the timeout (3 s) past the closed port's time (the same start-up), plus 10 s of a busy machine
        bounded = got["seconds"] <= closed["seconds"] + 3 + 10
        yield (f"a listener that {'accepts and stays silent' if behaviour == 'silent' else 'closes at once' if behaviour == 'close' else 'writes junk'}"
               f", --scheduler-timeout 3", one_line(got, 2) and bounded and not (f / "out").exists(),
               f"{got['seconds']:.1f} s (closed port {closed['seconds']:.1f} s); {said(got)}")
    for value in ("0", "-1", "nan", "inf", "abc"):
        f = new()
        (f / "s.toml").write_text(sweep)
        got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--scheduler", "tcp://127.0.0.1:1",
                       "--scheduler-timeout", value], f)
        yield f"--scheduler-timeout {value}", one_line(got, 2) and "--scheduler-timeout" in got["line"], said(got)
    for address, extra in (("localhost:8786:x", []), ("", []), ("tcp://127.0.0.1:1", ["--workers", "2"])):
        f = new()
        (f / "s.toml").write_text(sweep)
        got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--scheduler", address, *extra], f)
        yield f"--scheduler {address!r} {' '.join(extra)}".strip(), one_line(got, 2), said(got)
    # a real Dask cluster: one worker of 2 threads; the tasks run MuJoCo on 1 thread and sweep.json says 1
    f = new()
    port = free_port()
    dask = str(Path(sys.executable).with_name("dask"))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=f, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        procs.append(subprocess.Popen([dask, "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "2", "--nworkers",
                                       "1", "--no-dashboard"], cwd=f, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))
        (f / "s.toml").write_text(sweep)
        got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--scheduler", f"tcp://127.0.0.1:{port}",
                       "--scheduler-timeout", "120"], f)
        ex = json.loads((f / "out" / "sweep.json").read_text())["execution"] if (f / "out" / "sweep.json").exists() else {}
        yield "a Dask cluster: sweep.json's threads as the tasks ran", got["exit"] == 0 and ex.get("mode") == "dask" \
            and ex.get("threads") == 1, f"{said(got)}; execution {ex}"
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
    cores = len(os.sched_getaffinity(0))
    for workers, threads, want in (("1", None, cores), ("1", "1", 1), (str(cores), None, 1)):
        f = new()
        (f / "s.toml").write_text(sweep)
        got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--workers", workers]
                      + (["--threads", threads] if threads else []), f)
        ex = json.loads((f / "out" / "sweep.json").read_text())["execution"]
        yield (f"sweep --workers {workers}" + (f" --threads {threads}" if threads else "") + f": threads {want}",
               got["exit"] == 0 and ex["threads"] == want, f"execution {ex}")
    for command in ("run", "sweep"):
        for value, needle in (("-1", ">= 1"), ("0", ">= 1"), ("abc", "--threads"), ("1.5", "--threads"),
                              (str(cores + 1), f"the {cores} cores")):
            if command == "run" and value == str(cores + 1):
                # no bound for one process: MuJoCo may run more threads than cores (the sweep's rule is
                # threads x workers <= the cores, its workers competing for them)
                f = new()
                (f / "e.toml").write_text(JOINT)
                got = program(["run", "e.toml", "--out", "out", "--quiet", "--threads", value], f)
                yield f"run --threads {value} (more than the {cores} cores: allowed)", got["exit"] == 0, said(got)
                continue
            f = new()
            text = sweep if command == "sweep" else JOINT
            extra = ["--workers", "1"] if command == "sweep" else []
            ok, what = refused(f, text, needle, "--threads", value, *extra, command=command)
            yield f"{command} --threads {value}", ok, what
    for value in ("0", "-1", "abc"):
        f = new()
        ok, what = refused(f, sweep, ("--workers", ">= 1") if value != "abc" else "--workers", "--workers", value,
                           command="sweep")
        yield f"sweep --workers {value}", ok, what
    for value in ("0", "-1", "abc", "1000000000"):
        f = new()
        ok, what = refused(f, JOINT, "iterations", "--iterations", value)
        yield f"run --iterations {value}", ok, what
    f = new()
    got = program(["paper", "--plant", "analytic", "--iterations", "1000000000", "--out", "out", "--quiet"], f)
    yield "paper --iterations 1000000000", one_line(got, 2) and not (f / "out").exists(), said(got)
    f = new()
    got = program(["analyze", "--T", "1e-6"], f)
    yield "analyze --T 1e-6 (N = 4e6 dense)", one_line(got, 2), said(got)
    # non-finite numbers in parameter arrays (TOML's nan and inf)
    arrays = [
        ("plant.drift.fc = [0.2, nan]", JOINT + '[plant.drift]\nkind = "schedule"\nfc = [0.2, nan]\n', "fc"),
        ("plant.drift.fv = [inf]", JOINT + '[plant.drift]\nkind = "schedule"\nfv = [inf]\n', "fv"),
        ("plant.cogging = [nan, 4, 0]", JOINT.replace('kind = "analytic"\n', 'kind = "analytic"\ncogging = [nan, 4.0, 0.0]\n'),
         "cogging"),
        ("plant.mujoco.solimp_friction with nan", JOINT.replace('kind = "analytic"', 'kind = "mujoco"')
         + "[plant.mujoco]\nsolimp_friction = [0.9, nan, 0.001, 0.5, 2.0]\n", "solimp_friction"),
        ("approach.breakpoints = [-1, nan, 1]", JOINT + '[[approach]]\nkind = "parametric"\nbasis = "bspline"\n'
         "breakpoints = [-1.0, nan, 1.0]\n", "breakpoints"),
        ("arm reference.amplitudes = [nan, 0.5]", ARM_TEXT + "amplitudes = [nan, 0.5]\n", "amplitudes"),
        ("arm controller.bandwidth = [inf]", ARM_TEXT + "[controller]\nbandwidth = [inf]\n", "bandwidth"),
        ("arm controller.damping_ratio = [nan]", ARM_TEXT + "[controller]\ndamping_ratio = [nan]\n", "damping_ratio"),
        ("arm controller.mass_scale = [-inf]", ARM_TEXT + "[controller]\nmass_scale = [-inf]\n", "mass_scale"),
        ("arm noise.per_joint = [inf, 0]", ARM_TEXT + "[noise]\nper_joint = [inf, 0.0]\n", "per_joint"),
        ("sensor.variance = [nan]", JOINT + '[sensor]\nkind = "noise"\nvariance = [nan]\n', "variance"),
        ("sensor.counts_per_rev = [inf]", JOINT + '[sensor]\nkind = "encoder"\ncounts_per_rev = [inf]\n', "counts_per_rev"),
    ]
    for name, text, needle in arrays:
        ok, what = refused(new(), text, needle)
        yield name, ok, what
    csvs = [("-inf in r", "t,r\n0,0\n0.01,-inf\n0.02,0\n"), ("NaN in t", "t,r\n0,0\nnan,0.1\n0.02,0\n"),
            ("t not increasing", "t,r\n0,0\n0.02,0.1\n0.01,0\n"), ("no r column", "t,x\n0,0\n0.01,0\n0.02,0\n"),
            ("an empty file", ""), ("a header only", "t,r\n"), ("a word in r", "t,r\n0,0\n0.01,abc\n0.02,0\n"),
            ("nan in velocity", "t,r,velocity\n0,0,0\n0.01,0.1,nan\n0.02,0,0\n")]
    for name, content in csvs:
        ok, what = refused(new(), JOINT + '[reference]\nkind = "csv"\nfile = "r.csv"\n', "r.csv",
                           files={"r.csv": content})
        yield f"reference CSV with {name}", ok, what
    # billion-sample and billion-trial requests: refused up front, never a MemoryError or the kernel's kill
    huge = [
        ("duration = 1e7 s at T = 10 ms (1e9 samples)", JOINT + "[reference]\nduration = 1e7\n", "duration"),
        ("T = 1e-9 s over 4 s (4e9 samples)", JOINT + "[controller]\nT = 1e-9\n", ("T",)),
        ("arm duration = 1e7 s", ARM_TEXT.replace("duration = 1.0", "duration = 1e7"), "duration"),

        ("LuGre file with iterations = 1e9", JOINT.replace("iterations = 3", "iterations = 1000000000")
         .replace('kind = "analytic"\n', 'kind = "analytic"\nfriction = "lugre"\n'), "iterations"),
        ("drift file with trials = 1e9 and iterations = 1e9",
         JOINT.replace("iterations = 3", "iterations = 1000000000")
         + '[plant.drift]\nkind = "schedule"\nfc_end = 0.1\ntrials = 1000000000\n', "trials"),
    ]
    for name, text, needle in huge:
        ok, what = refused(new(), text, needle)
        yield name, ok, what
    for name, text in (("a LuGre file run with --iterations 1000000000", _LUGRE),
                       ("a drift file run with --iterations 1000000000", _DRIFT + "fc_end = 0.1\n")):
        ok, what = refused(new(), text, "iterations", "--iterations", "1000000000")
        yield name, ok, what
    grid = ('seed_count = 1000\n[sweep.grid]\n"noise.variance" = [' + ", ".join(f"{1e-6 * (k + 1):.6g}" for k in range(1000))
            + ']\n"plant.fc" = [' + ", ".join(f"{0.001 * (k + 1):.6g}" for k in range(1000)) + "]\n")
    for name, table, needle in (("sweep.seed_count = 1e9", "seed_count = 1000000000", "seed_count"),
                                ("a sweep of 1e9 tasks (1000 seeds x 1000 x 1000 grid values)", grid, "sweep.grid")):
        f = new()
        (f / "s.toml").write_text(experiment_text(rerun=False) + "[sweep]\n" + table + "\n")
        got = program(["sweep", "s.toml", "--out", "out", "--quiet", "--workers", "1"], f)
        yield name, one_line(got, 2) and not (f / "out").exists() and needle in got["line"], said(got)


# ------------------------------------------------------------------ the arm, LuGre and drift

_LUGRE = JOINT.replace('kind = "analytic"\n', 'kind = "analytic"\nfriction = "lugre"\n')
_DRIFT = JOINT + '[plant.drift]\nkind = "schedule"\n'
_THERMAL = JOINT + '[plant.drift]\nkind = "thermal"\n'


def _arm(extra_plant: str = "", extra: str = "") -> str:
    return ARM_TEXT.replace('kind = "mujoco"\n', 'kind = "mujoco"\n' + extra_plant) + extra


ARM_REFUSED = [
    ("robot = puma561 (not a robot)", ARM_TEXT.replace("two_link", "puma561"), "plant.robot"),
    ("arm with the single joint's plant.J", _arm("J = 0.01\n"), "plant.J"),
    ("arm with the single joint's plant.friction = lugre", _arm('friction = "lugre"\n'), "friction"),
    ("arm amplitudes of 3 joints for 2", _arm(extra="amplitudes = [0.5, 0.5, 0.5]\n"), "amplitudes"),
    ("arm amplitudes = [1e7, 0.5] (beyond 1e6 rad)", _arm(extra="amplitudes = [1e7, 0.5]\n"), "amplitudes"),
    ("arm start_pose = nowhere", _arm(extra='start_pose = "nowhere"\n'), "nowhere"),  # the value and the choices
    ("arm controller.bandwidth = [-5]", _arm(extra="[controller]\nbandwidth = [-5.0]\n"), "bandwidth"),
    ("arm controller.bandwidth of 3 joints", _arm(extra="[controller]\nbandwidth = [5.0, 5.0, 5.0]\n"), "bandwidth"),
    ("arm controller.damping_ratio = [0]", _arm(extra="[controller]\ndamping_ratio = [0.0]\n"), "damping_ratio"),
    ("arm controller.mass_scale = [0]", _arm(extra="[controller]\nmass_scale = [0.0]\n"), "mass_scale"),
    ("arm controller.mass_scale = [-1]", _arm(extra="[controller]\nmass_scale = [-1.0]\n"), "mass_scale"),
    ("arm controller.payload = -1 kg", _arm(extra="[controller]\npayload = -1.0\n"), "payload"),
    ("arm controller.payload = 1e25 kg", _arm(extra="[controller]\npayload = 1e25\n"), "payload"),
    ("arm kp = -1", _arm(extra="[controller]\nkp = -1.0\n"), "kp"),
    ("arm kp = 1e12 (the design rule's stability)", _arm(extra="[controller]\nkp = 1e12\n"), "kp"),
    ("arm noise.per_joint of 3 joints", _arm(extra="[noise]\nper_joint = [1e-6, 1e-6, 1e-6]\n"), "per_joint"),
    ("arm noise.per_joint = [-1, 0]", _arm(extra="[noise]\nper_joint = [-1.0, 0.0]\n"), "per_joint"),
    ("arm mjcf that does not exist", _arm('mjcf = "none.xml"\n'), "none.xml"),
    ("arm mjcf that is not XML", _arm('mjcf = "junk.xml"\n'), "junk.xml"),
    ("arm MJCF with a body mass of 1e9 kg", _arm('mjcf = "heavy.xml"\n'), "heavy.xml"),
    ("arm MuJoCo timestep 1e-9 s (1e7 steps a sample)", _arm(extra="[plant.mujoco]\ntimestep = 1e-9\n"), "timestep"),
    ("arm duration = 0", _arm().replace("duration = 1.0", "duration = 0.0"), "duration"),
    ("arm T = 0", _arm(extra="[controller]\nT = 0.0\n"), "T"),
    ("arm sensor encoder counts_per_rev = [0]", _arm(extra='[sensor]\nkind = "encoder"\ncounts_per_rev = [0.0]\n'),
     "counts_per_rev"),
]
LUGRE_DRIFT_REFUSED = [
    ("LuGre sigma0 = 0", _LUGRE.replace("lugre\"\n", "lugre\"\nsigma0 = 0.0\n"), "sigma0"),
    ("LuGre sigma0 = -1", _LUGRE.replace("lugre\"\n", "lugre\"\nsigma0 = -1.0\n"), "sigma0"),
    ("LuGre sigma1 = -1", _LUGRE.replace("lugre\"\n", "lugre\"\nsigma1 = -1.0\n"), "sigma1"),
    ("LuGre sigma2 = nan", _LUGRE.replace("lugre\"\n", "lugre\"\nsigma2 = nan\n"), "sigma2"),
    ("LuGre vs = 0", _LUGRE.replace("lugre\"\n", "lugre\"\nvs = 0.0\n"), "vs"),
    ("LuGre fs = 1e12 N m", _LUGRE.replace("lugre\"\n", "lugre\"\nfs = 1e12\n"), "fs"),
    ("LuGre fs below fc", _LUGRE.replace("lugre\"\n", "lugre\"\nfs = 0.1\nfc = 0.2\n"), "fs"),
    ("LuGre with a thermal drift (coulomb and stribeck only)", _LUGRE + '[plant.drift]\nkind = "thermal"\n', "drift"),
    ("drift kind = sometimes", JOINT + '[plant.drift]\nkind = "sometimes"\n', "kind"),
    ("schedule fc = [0.2, -0.1]", _DRIFT + "fc = [0.2, -0.1]\n", "fc"),
    ("schedule fv = [-1]", _DRIFT + "fv = [-1.0]\n", "fv"),
    ("schedule fc_end = -0.1", _DRIFT + "fc_end = -0.1\n", "fc_end"),
    ("schedule fv_end = 1e12", _DRIFT + "fv_end = 1e12\n", "fv_end"),
    ("schedule fc_end = inf", _DRIFT + "fc_end = inf\n", "fc_end"),
    ("schedule trials = 0", _DRIFT + "fc_end = 0.1\ntrials = 0\n", "trials"),
    ("schedule trials = -5", _DRIFT + "fc_end = 0.1\ntrials = -5\n", "trials"),
    ("schedule with both fc and fc_end", _DRIFT + "fc = [0.2, 0.1]\nfc_end = 0.1\n", "fc"),
    ("thermal keys in a schedule (C)", _DRIFT + "fc_end = 0.1\nC = 2.0\n", "C"),
    ("schedule keys in a thermal drift (fc_end)", _THERMAL + "fc_end = 0.1\n", "fc_end"),
    ("thermal C = 0", _THERMAL + "C = 0.0\n", "C"),
    ("thermal C = -1", _THERMAL + "C = -1.0\n", "C"),
    ("thermal R = 0", _THERMAL + "R = 0.0\n", "R"),
    ("thermal rest = -1 s", _THERMAL + "rest = -1.0\n", "rest"),
    ("thermal alpha_c = nan", _THERMAL + "alpha_c = nan\n", "alpha_c"),
    ("thermal alpha_v = 1e25", _THERMAL + "alpha_v = 1e25\n", "alpha_v"),
    ("thermal ambient 2e4 deg C (above 1e4)", _THERMAL + "theta_amb = 2e4\n", "theta_amb"),
    ("thermal ambient -273.16 deg C", _THERMAL + "theta_amb = -273.16\n", "theta_amb"),
    ("schedule f_c of 1e12 N m on a MuJoCo plant", _DRIFT.replace('kind = "analytic"', 'kind = "mujoco"')
     + "fc = [0.2, 1e12]\n", "fc"),
]


def arm_files(folder: Path) -> None:
    import re as _re

    from mjilc.plants.arm import asset_path as arm_asset

    (folder / "junk.xml").write_text("this is not <mujoco")
    src = arm_asset("two_link").read_text()
    heavy = _re.sub(r'(<inertial[^>]*\bmass=")[^"]*"', r'\g<1>1e9"', src, count=1)  # link 1's mass (geoms: massless)
    assert heavy != src, "the two-link asset has no <inertial mass=...>"
    (folder / "heavy.xml").write_text(heavy)


def arm_lugre_cases(root: Path, klass: str):
    new = case_folder(root, klass)
    refused_cases = ARM_REFUSED if klass == "arm" else LUGRE_DRIFT_REFUSED
    for name, text, needle in refused_cases:
        f = new()
        if klass == "arm":
            arm_files(f)
        ok, what = refused(f, text, needle)
        yield f"refused: {name}", ok, what
    if klass != "arm":
        # no bound on the bristle stiffness: the integrator's failure must end the run "failed", in one line
        f = new()
        (f / "e.toml").write_text(_LUGRE.replace('lugre"\n', 'lugre"\nsigma0 = 1e25\n'))
        got = program(["run", "e.toml", "--out", "out", "--quiet"], f)
        ok, what = disk_truth(f / "out", status="failed") if (f / "out").exists() else (False, "no --out")
        yield ("LuGre sigma0 = 1e25: the integrator fails, the run ends failed", one_line(got, 1) and ok
               and "LuGre integration failed" in got["line"], f"{said(got)}; {what}")
    runs = ([("the two-link arm, 2 trials", _arm(), None),
             ("the two-link arm on the exact reference plant", _arm().replace('kind = "mujoco"', 'kind = "analytic"'), None),
             ("the PUMA 560, 2 trials of 0.5 s", ARM_TEXT.replace("two_link", "puma560").replace("duration = 1.0", "duration = 0.5"), None)]
            if klass == "arm" else
            [("LuGre, 3 trials", _LUGRE, None), ("a drift schedule, 3 trials", _DRIFT + "fc_end = 0.1\n", None),
             ("a thermal drift, 3 trials", _THERMAL, None),
             ("LuGre on MuJoCo, 2 trials", _LUGRE.replace('kind = "analytic"', 'kind = "mujoco"')
              .replace("iterations = 3", "iterations = 2"), None)])
    for name, text, _ in runs:
        f = new()
        text = text.replace("figures = false", "figures = true")
        (f / "e.toml").write_text(text)
        got = program(["run", "e.toml", "--out", "out", "--quiet"], f)
        ok, what = disk_truth(f / "out", status="completed", stale=set())
        yield f"runs: {name}", got["exit"] == 0 and ok, f"exit {got['exit']}; {what}"
    # its endings: a signal mid-learning and while writing
    base = (_arm().replace("iterations = 2", "iterations = 200") if klass == "arm"
            else _LUGRE.replace("iterations = 3", "iterations = 400"))
    writing = (_arm().replace("figures = false", "figures = true").replace("rerun = false", "rerun = true")
               if klass == "arm" else
               (_THERMAL + "rest = 10.0\n").replace("figures = false", "figures = true")
               .replace("rerun = false", "rerun = true"))
    for moment, text in (("mid-learning", base), ("while writing", writing)):
        for sig in (signal.SIGINT, signal.SIGTERM):
            f = new()
            got, out = _interrupt_run(f, text, sig, moment)
            ok, what = disk_truth(out, status="interrupted")
            yield f"{sig.name} {moment}", one_line(got, 130) and ok, f"{said(got)}; {what}"

CLASSES = ("user code", "physics", "bounds", "outputs", "endings", "cli and dask", "arm", "lugre and drift")


def first_pass_cases(root: Path, klass: str):
    """The user code, physics and bounds classes as (name, ends as promised, what was seen)."""
    if klass == "physics":
        for name, code in PHYSICS:
            got = run_physics(code)
            # "failed" with the approach named, except the trial-1 runaway, which the divergence test stops first
            want = "diverged" if "trial 1" in name else "failed"
            ok = got["exit"] == 0 and not got["traceback"] and got["status"] == want and "'conventional'" in (
                got["message"] if want == "failed" else "'conventional'")
            yield name, ok, f"status {got['status']}; {got['message'][:160]}"
    elif klass == "bounds":
        folder = root / "bounds"
        folder.mkdir(parents=True, exist_ok=True)
        bounds_files(folder)
        for name, text, named in BOUNDS:
            got = run_bounds(folder, text)
            ok = (got["exit"] == 2 and got["lines"] == 1 and not got["traceback"] and not got["written"]
                  and named in got["line"])
            yield name, ok, f"exit {got['exit']}, {got['lines']} line(s); {got['line'][:160]}"
    else:
        for i, (_, name, cls, mode, at, imp, expected) in enumerate(CASES):
            folder = root / f"case{i:02d}"
            folder.mkdir(parents=True, exist_ok=True)
            got = run_case(folder, cls, mode, at, imp)
            yield name, holds(expected, got), (f"exit {got['exit']}, status {got['status']}, iterations_done "
                                               f"{got['done']}, CSV rows {got['rows']}; {got['stderr'][:160]}")


def cases_of(root: Path, klass: str):
    if klass in ("user code", "physics", "bounds"):
        return first_pass_cases(root, klass)
    if klass == "outputs":
        return outputs_cases(root)
    if klass == "endings":
        return endings_cases(root)
    if klass == "cli and dask":
        return cli_cases(root)
    return arm_lugre_cases(root, "arm" if klass == "arm" else "lugre")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", default=None, help="keep the cases' folders here")
    parser.add_argument("--only", choices=CLASSES, action="append", default=None, help="this class only (repeatable)")
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # a SIGTERM of the probe still kills its cases' groups
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="probe_faults_"))
    root.mkdir(parents=True, exist_ok=True)
    root = root.resolve()
    table = []
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    for klass in args.only or CLASSES:
        t0, n, good, load0 = time.monotonic(), 0, 0, os.getloadavg()[0]
        for name, ok, what in cases_of(root / klass.replace(" ", "_"), klass):
            n, good = n + 1, good + bool(ok)
            print(f"{'ok  ' if ok else 'FAIL'} [{klass}] {name}: {what}", flush=True)
        table.append((klass, n, good, time.monotonic() - t0, max(load0, os.getloadavg()[0])))
    print(f"\nstarted {started}, ended {time.strftime('%H:%M UTC', time.gmtime())}, {len(os.sched_getaffinity(0))} cores")
    print("| class | cases | end as promised | do not | seconds | load (1 min, at most) |")
    print("|---|---|---|---|---|---|")
    for klass, n, good, seconds, load in table:
        print(f"| {klass} | {n} | {good} | {n - good} | {seconds:.0f} | {load:.1f} |")
    total, total_good = sum(r[1] for r in table), sum(r[2] for r in table)
    print(f"| all | {total} | {total_good} | {total - total_good} | {sum(r[3] for r in table):.0f} | |")
    return 0 if total == total_good else 1


if __name__ == "__main__":
    sys.exit(main())
