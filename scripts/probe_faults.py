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
    parser.add_argument("--only", choices=("user code", "physics"), default=None, help="one class only")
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
