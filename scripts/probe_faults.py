"""Try issue 30's fault cases, per class, and print how each ends (docs/faults.md, "Cases tried").

    python scripts/probe_faults.py [--keep DIR]

Every case runs the real `mjilc` program in a subprocess (`python -m mjilc.cli`) on the exact plant (seconds
each) and reports its exit status, summary.json's status and iterations_done (if written), whether the CSV
has that many rows, and stderr's last line. A case passes when it ends as issue 30 promises: exit 2 and
nothing written before the first trial; exit 1, status "failed", iterations kept after it; never a
traceback. Prints one line per case and the counts per class; exits 1 if any case breaks its promise.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import textwrap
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", default=None, help="keep the cases' folders here")
    parser.add_argument("--only", choices=("user code", "physics", "bounds"), default=None, help="one class only")
    args = parser.parse_args()
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="probe_faults_"))
    counts: dict[str, list[int]] = {}
    for name, code in PHYSICS if args.only in (None, "physics") else []:
        got = run_physics(code)
        # "failed" with the approach named, except the trial-1 runaway, which the divergence test stops first
        want = "diverged" if "trial 1" in name else "failed"
        ok = got["exit"] == 0 and not got["traceback"] and got["status"] == want and "'conventional'" in (
            got["message"] if want == "failed" else "'conventional'")
        c = counts.setdefault("physics", [0, 0])
        c[0] += 1
        c[1] += ok
        print(f"{'ok  ' if ok else 'FAIL'} [physics] {name}: status {got['status']}; {got['message'][:160]}")
    if args.only in (None, "bounds"):
        folder = root / "bounds"
        folder.mkdir(parents=True, exist_ok=True)
        bounds_files(folder)
        for name, text, named in BOUNDS:
            got = run_bounds(folder, text)
            ok = (got["exit"] == 2 and got["lines"] == 1 and not got["traceback"] and not got["written"]
                  and named in got["line"])
            c = counts.setdefault("bounds", [0, 0])
            c[0] += 1
            c[1] += ok
            print(f"{'ok  ' if ok else 'FAIL'} [bounds] {name}: exit {got['exit']}, {got['lines']} line(s); "
                  f"{got['line'][:160]}")
    for i, (klass, name, cls, mode, at, imp, expected) in enumerate(CASES if args.only in (None, "user code") else []):
        folder = root / f"case{i:02d}"
        folder.mkdir(parents=True, exist_ok=True)
        got = run_case(folder, cls, mode, at, imp)
        ok = holds(expected, got)
        c = counts.setdefault(klass, [0, 0])
        c[0] += 1
        c[1] += ok
        print(f"{'ok  ' if ok else 'FAIL'} [{klass}] {name}: exit {got['exit']}, status {got['status']}, "
              f"iterations_done {got['done']}, CSV rows {got['rows']}; {got['stderr'][:160]}")
    for klass, (n, good) in counts.items():
        print(f"{klass}: {n} cases tried, {good} end as promised, {n - good} do not")
    return 0 if all(good == n for n, good in counts.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
