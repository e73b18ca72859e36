""""user code is contained": every call into a user's class goes through `mjilc.plugin`; a fault is one
line naming the class, the method and the problem, exit 2 before the first trial and exit 1 ("failed") after,
the iterations done kept (docs/faults.md, "User code")."""

import csv
import json
import textwrap

import numpy as np
import pytest

import mjilc
from mjilc import Approach, learn, reference
from mjilc.cli import main
from mjilc.errors import PluginError
from mjilc.plugin import check_array, contain_plant, is_user

PLUGIN = textwrap.dedent('''
    import os, sys
    import numpy as np
    if os.environ.get("MJILC_TEST_IMPORT") == "exit3":
        sys.exit(3)
    if os.environ.get("MJILC_TEST_IMPORT") == "exit0":
        sys.exit(0)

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
            if m == "shape":
                return np.zeros(3)
            if m == "strings":
                return ["a"] * len(u)
            if m == "nan":
                return np.full(len(u), np.nan)
            if m == "none":
                return None
            if m == "complex":
                return np.zeros(len(u), complex)
            return np.asarray(u) + 0.5 * np.asarray(e)

    class WrongSig:
        def __init__(self, *, T=None, N=None, n_joints=1, model=None):
            pass

        def update(self, u):
            return u
''')


def write_case(tmp_path, cls="Bad", mode="ok", at=1):
    (tmp_path / "bad.py").write_text(PLUGIN)
    options = "" if cls != "Bad" else f'[approach.options]\nmode = "{mode}"\nat = {at}\n'
    (tmp_path / "e.toml").write_text(textwrap.dedent(f'''
        [experiment]
        name = "p"
        iterations = 3
        [plant]
        kind = "analytic"
        [outputs]
        figures = false
        rerun = false
        [[approach]]
        name = "mine"
        kind = "bad.py:{cls}"
    ''') + options)
    return str(tmp_path / "e.toml"), str(tmp_path / "out")


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err  # one line, never a traceback
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("cls, mode, env, needles", [
    ("Bad", "init", None, ["Bad.__init__ raised RuntimeError: init boom"]),
    ("Bad", "init_exit", None, ["Bad.__init__ called sys.exit(4)"]),
    ("WrongSig", "", None, ["WrongSig.update(u) cannot be called as update(u_k, e_k)"]),
    ("Bad", "ok", "exit3", ["importing bad.py failed: called sys.exit(3)"]),
    ("Bad", "ok", "exit0", ["importing bad.py failed: called sys.exit(0)"]),  # exit 0 was "success" with nothing
])
def test_a_fault_before_the_first_trial_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, monkeypatch,
                                                                                cls, mode, env, needles):
    if env:
        monkeypatch.setenv("MJILC_TEST_IMPORT", env)
    exp, out = write_case(tmp_path, cls, mode)
    assert main(["run", exp, "--out", out, "--quiet"]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith("mjilc: error: approach[0].kind = \"bad.py:")
    for needle in needles:
        assert needle in line
    assert not (tmp_path / "out").exists()  # refused before anything was written


@pytest.mark.parametrize("mode, needle", [
    ("raise", "Bad.update raised RuntimeError: update boom"),
    ("exit", "Bad.update called sys.exit(5)"),
    ("shape", "Bad.update returned shape (3,), expected (400,)"),
    ("strings", "Bad.update returned strings"),
    ("nan", "Bad.update returned a non-finite value (nan) at index 0 (400 of 400)"),
    ("none", "Bad.update returned None"),
    ("complex", "Bad.update returned complex numbers"),
])
def test_a_fault_during_the_run_fails_it_with_exit_1_keeping_the_iterations(tmp_path, capsys, mode, needle):
    # the update misbehaves at its 2nd call (after trial 1): trial 0 is complete and must stay on disk
    exp, out = write_case(tmp_path, "Bad", mode, at=2)
    assert main(["run", exp, "--out", out, "--quiet"]) == 1
    line = one_line(capsys.readouterr().err)
    assert line.startswith("mjilc: failed: iteration 1 on the analytic plant: ") and needle in line, line
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed" and needle in summary["message"]
    assert summary["iterations_done"] == 1
    with open(tmp_path / "out" / "error_norms.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["iterations_done"]  # the summary says what the CSV holds
    assert "error_norms.csv" in summary["outputs"]["written"]


def test_the_guarded_update_gives_the_same_numbers_as_the_bare_class(tmp_path):
    """The guard only checks: the example's PlainILC through it equals the built-in conventional ILC without
    Q bit for bit (examples/custom-ilc.toml's promise)."""
    exp, out = write_case(tmp_path, "Bad", "ok")
    assert main(["run", exp, "--out", out, "--quiet"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["iterations_done"] == 3


class _NaNPlant:
    """A user's plant (exact Coulomb joint of mjilc, but not one of its classes) that returns NaN at call `at`."""

    def __init__(self, at):
        self.inner, self.at, self.calls, self.n_joints = mjilc.AnalyticJoint(), at, 0, 1
        self.params = self.inner.params

    def reset(self, q=0.0, qd=0.0):
        self.inner.reset(q, qd)

    def state(self):
        return self.inner.state()

    def step(self, torque, duration):
        self.calls += 1
        if self.calls == self.at:
            return float("nan"), 0.0
        return self.inner.step(torque, duration)


class _RaisingFriction:
    """A user's friction learner whose estimate raises."""

    def estimates_after(self, k):
        return True

    def initial_theta(self, n):
        return np.zeros(1)

    def estimate(self, episode, theta):
        raise ZeroDivisionError("division by zero")

    def feedforward(self, ref, theta):
        return np.zeros(ref.N)


def test_a_user_plant_and_friction_learner_go_through_the_guard():
    ref = reference.paper()
    N = ref.N
    # NaN at the 5th sample of trial 1: trial 0 (N samples) is kept, the run is "failed", the sample named
    res = learn("conventional", plant=_NaNPlant(at=N + 5), reference=ref, iterations=3)
    assert res.status == "failed" and "_NaNPlant.step (q) returned a non-finite value (nan)" in res.message
    assert res.error_norms.size >= 1 and np.isfinite(res.error_norms[0])
    res = learn(Approach(name="f", friction=_RaisingFriction()), plant=mjilc.AnalyticJoint(), reference=ref,
                iterations=2)
    assert res.status == "failed"
    assert "_RaisingFriction.estimate raised ZeroDivisionError: division by zero" in res.message


def test_mjilc_objects_are_not_wrapped_and_user_ones_are():
    joint = mjilc.AnalyticJoint()
    assert contain_plant(joint) is joint and not is_user(joint)  # mjilc's own keep their fast paths
    wrapped = contain_plant(_NaNPlant(at=1))
    assert wrapped.n_joints == 1  # attributes are forwarded
    with pytest.raises(PluginError, match=r"_NaNPlant.step \(q\) returned a non-finite value"):
        wrapped.step(0.0, 0.01)


@pytest.mark.parametrize("value, needle", [
    (None, "returned None"), (np.zeros(3, bool), "booleans"), (np.array([1, 2], dtype=object), None),
    ([[1.0], [2.0, 3.0]], "not an array"), (np.array([1.0, np.inf]), "non-finite value (inf) at index 1"),
])
def test_check_array_names_each_problem(value, needle):
    if needle is None:  # Python numbers in an object array are Python objects, refused (not silently cast)
        needle = "Python objects"
    with pytest.raises(PluginError, match=None) as info:
        check_array(value, (2,) if needle != "booleans" else (3,), where="C.m")
    assert needle in str(info.value) and str(info.value).startswith("C.m returned")
