"""The n-joint core (mjilc.core): protocols, the PID, composed approaches, user ILC updates and plants.

References, strongest first: exact equalities (a user's ILC that is conventional ILC without Q must give the
built-in's numbers to the bit; a wrapped AnalyticJoint its episode; a PID with K_I = 0 the PD; two decoupled
joints two single joints), then the PID's integral as a cumulative sum, then bad-input messages.
"""

from __future__ import annotations

import csv
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

import mjilc
from mjilc import (PD, PID, AnalyticJoint, Approach, ConfigError, ControllerParams, ConventionalILC,
                   FrictionLearner, InertiaFeedForward, JointParams, learn, run_episode)
from mjilc import friction as fr
from mjilc import reference as refs
from mjilc.cli import main
from mjilc.core import Controller, FeedForward, ILCUpdate, Plant

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
REF = refs.paper()
sys.path.insert(0, str(EXAMPLES))
from my_ilc import PlainILC  # noqa: E402  (examples/my_ilc.py, the README's custom update)


class WrappedJoint:
    """A user's plant: AnalyticJoint behind the Plant protocol, nothing else."""

    n_joints = 1

    def __init__(self, params=JointParams()):
        self.params = params
        self._inner = AnalyticJoint(params)

    def reset(self, q=0.0, qd=0.0):
        self._inner.reset(q, qd)

    def step(self, torque, duration):
        return self._inner.step(torque, duration)

    def state(self):
        return self._inner.state()

    def set_state(self, s):
        self._inner.set_state(s)


class TwoJoints:
    """Two independent AnalyticJoints as one 2-joint plant (arrays of shape (2,))."""

    n_joints = 2

    def __init__(self, a: JointParams, b: JointParams):
        self.params = (a, b)
        self.joints = (AnalyticJoint(a), AnalyticJoint(b))

    def reset(self, q, qd):
        for j, (qj, vj) in zip(self.joints, zip(q, qd)):
            j.reset(float(qj), float(vj))

    def step(self, torque, duration):
        out = [j.step(float(t), duration) for j, t in zip(self.joints, torque)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def state(self):
        s = [j.state() for j in self.joints]
        return np.array([s[0][0], s[1][0], s[0][1], s[1][1]])

    def set_state(self, s):
        self.joints[0].set_state([s[0], s[2]])
        self.joints[1].set_state([s[1], s[3]])


def _norms(path: Path) -> dict[str, list[float]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0] if k != "iteration"}


# --- protocols -------------------------------------------------------------------------------------------------

def test_built_in_parts_satisfy_the_protocols():
    assert isinstance(AnalyticJoint(), Plant) and isinstance(mjilc.MujocoJoint(), Plant)
    assert isinstance(WrappedJoint(), Plant) and isinstance(TwoJoints(JointParams(), JointParams()), Plant)
    assert isinstance(PD(), Controller) and isinstance(PID(ki=1.0), Controller)
    assert isinstance(InertiaFeedForward(), FeedForward)
    assert isinstance(ConventionalILC(), ILCUpdate) and isinstance(PlainILC(), ILCUpdate)
    assert isinstance(FrictionLearner(), mjilc.core.FrictionLearnerProtocol)


def test_state_round_trip():
    p = AnalyticJoint()
    p.reset(0.3, -0.2)
    p.step(0.5, 0.01)
    s = p.state()
    q = AnalyticJoint()
    q.set_state(s)
    assert np.array_equal(q.state(), s) and q.step(0.1, 0.01) == p.step(0.1, 0.01)


# --- exact equalities ------------------------------------------------------------------------------------------

def test_wrapped_plant_gives_the_same_episode():
    # a user's plant offers no fast stepper (Plant.lockstep), so it runs through its own step: the serial stepper
    # gives it the bare plant's episode to the bit; the bare plant's own (scalar batch) stepper orders the control
    # law's operations as the lock-step batch does, (r_c - v) - x for r_c - (x + v): to rounding (docs/architecture.md)
    a = mjilc.control.loop.serial_episode(AnalyticJoint(), REF, seed=3)
    b = run_episode(WrappedJoint(), REF, seed=3)
    for name in mjilc.control.loop.ARRAY_FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    fast = run_episode(AnalyticJoint(), REF, seed=3)
    np.testing.assert_allclose(fast.x, b.x, rtol=0, atol=1e-14)  # x ~ 1 rad; measured 3.3e-16 (docs/batch.md)


def test_pid_with_zero_ki_is_the_pd_to_the_bit():
    pd = run_episode(AnalyticJoint(), REF, seed=1)
    pid = run_episode(AnalyticJoint(), REF, controller=PID(12.7, 0.4, 0.0, 0.01), seed=1)
    assert np.array_equal(pd.x, pid.x) and np.array_equal(pd.u_fb, pid.u_fb) and not np.any(pid.u_I)
    # and the PD's friction measurement is the PD output plus the friction feed-forward, as before the core
    u_fric = 0.2 * np.sign(REF.velocity)
    ep = run_episode(AnalyticJoint(), REF, friction_feedforward=u_fric, seed=1)
    assert np.array_equal(ep.u_p, ep.u_fb + ep.u_fric)


def test_pid_integral_is_recorded_and_left_out_of_u_p():
    ki = 30.0
    ep = run_episode(AnalyticJoint(), REF, controller=ControllerParams(ki=ki), seed=2)
    e_c = REF.r - ep.y  # reference injection without ILC input: e_c = r - y
    # backward-Euler integral: u_I[n] = sum_{m <= n} K_I T e_c[m]; rounding of a 400-term cumulative sum ~1e-14
    np.testing.assert_allclose(ep.u_I, np.cumsum(ki * 0.01 * e_c), rtol=0, atol=1e-12)
    assert np.array_equal(ep.u_p, ep.u_fb - ep.u_I + ep.u_fric) and np.max(np.abs(ep.u_I)) > 1e-3
    # the friction learner sees u_p, not the whole controller output
    fl = FrictionLearner()
    theta = fl.estimate(ep, np.zeros(1))
    v_hat = fr.estimate_velocity(ep.y, 0.01, window=fl.velocity_window)
    assert np.array_equal(theta, fr.estimate(fl.basis.regressors(v_hat), ep.u_p, np.zeros(1)))
    biased = fr.estimate(fl.basis.regressors(v_hat), ep.u_fb + ep.u_fric, np.zeros(1))
    assert not np.allclose(theta, biased)


def test_pid_preload_and_per_joint_gains():
    pid = PID(kp=[1.0, 2.0], kd=0.0, ki=[10.0, 0.0], T=0.1)
    pid.reset(2, integral=[0.5, -0.5])
    fb, ui = pid.step(np.array([1.0, 1.0]))
    np.testing.assert_allclose(ui, [0.5 + 10.0 * 0.1 * 1.0, -0.5])  # exact in binary up to one rounding
    np.testing.assert_allclose(fb, [1.0 + 1.5, 2.0 - 0.5])
    with pytest.raises(ConfigError, match="kp has 2 values for 3 joints"):
        pid.reset(3)
    with pytest.raises(ConfigError, match="a PD has no integral part"):
        PD().reset(1, integral=[1.0])


def test_two_decoupled_joints_are_two_single_joints():
    a, b = JointParams(), JointParams(J=0.02, fc=0.1, fv=0.02)
    ref2 = refs.Reference(REF.T, np.column_stack([REF.r, 0.5 * REF.r]),
                          np.column_stack([REF.velocity, 0.5 * REF.velocity]))
    rng = np.random.default_rng(7)
    noise = 0.005 * rng.standard_normal((REF.N, 2))
    u_ilc = 0.01 * rng.standard_normal((REF.N, 2))
    ep = run_episode(TwoJoints(a, b), ref2, controller=PD(), feedforward=InertiaFeedForward([a.J, b.J]),
                     ilc_input=u_ilc, noise=noise)
    assert ep.n_joints == 2 and ep.x.shape == (REF.N, 2) and ep.as_2d("x") is ep.x
    single = []
    for j, p in enumerate((a, b)):
        rj = refs.Reference(REF.T, ref2.r[:, j], ref2.velocity[:, j])
        single.append(mjilc.control.loop.serial_episode(AnalyticJoint(p), rj, ilc_input=u_ilc[:, j], noise=noise[:, j]))
        # the same operations on the same numbers (both through the plants' own step): equal to the bit
        assert np.array_equal(ep.x[:, j], single[j].x) and np.array_equal(ep.u_fb[:, j], single[j].u_fb)
    assert ep.error_norm == pytest.approx(np.hypot(single[0].error_norm, single[1].error_norm), rel=1e-14)
    # norm along an axis sums in another order than the 1-D norm: equal to a few ulps
    np.testing.assert_allclose(ep.error_norms_per_joint, [single[0].error_norm, single[1].error_norm], rtol=1e-15)
    # ConventionalILC on (N, n) is the per-joint update
    ilc = ConventionalILC()
    both = ilc.update(ep.u_ilc, ep.e)
    for j in range(2):
        assert np.array_equal(both[:, j], ilc.update(ep.u_ilc[:, j], ep.e[:, j]))
    # and learning on two joints runs end to end, with one theta per joint
    res = learn(Approach("combined"), plant=TwoJoints(a, b), reference=ref2, iterations=3, controller=PD(),
                feedforward=InertiaFeedForward([a.J, b.J]), noise_variance=0.0)
    assert res.error_norms_per_joint.shape == (3, 2) and len(res.estimates[0]) == 2
    assert res.error_norms[2] < res.error_norms[0]


def test_custom_ilc_equals_conventional_without_q_from_python():
    builtin = learn(Approach("conventional", cutoff=None), plant=AnalyticJoint(), reference=REF, iterations=6)
    mine = learn(Approach(name="mine", ilc=PlainILC(gamma=0.5, delta=2)), plant=AnalyticJoint(), reference=REF,
                 iterations=6)
    assert np.array_equal(builtin.error_norms, mine.error_norms)
    assert mine.approach.name == "mine" and mine.status == "completed"


def _toml(folder: Path, kind: str, iterations: int = 6) -> Path:
    text = f"""
[experiment]
name = "custom"
iterations = {iterations}
[plant]
kind = "analytic"
[outputs]
figures = false
rerun = false
[[approach]]
name = "builtin"
kind = "conventional"
cutoff = "none"
[[approach]]
name = "mine"
kind = "{kind}"
[approach.options]
gamma = 0.5
delta = 2
"""
    path = folder / "custom.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("form", ["file", "module"])
def test_custom_ilc_from_toml_both_import_forms(tmp_path, form, monkeypatch):
    shutil.copy(EXAMPLES / "my_ilc.py", tmp_path / "user_ilc.py")
    if form == "module":
        monkeypatch.syspath_prepend(str(tmp_path))
    kind = "user_ilc.py:PlainILC" if form == "file" else "user_ilc:PlainILC"
    path = _toml(tmp_path, kind)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--allow-divergent"]) == 0
    norms = _norms(out / "error_norms.csv")
    assert norms["mine"] == norms["builtin"] and len(norms["mine"]) == 6


def test_custom_ilc_in_a_two_worker_sweep(tmp_path, monkeypatch):
    shutil.copy(EXAMPLES / "my_ilc.py", tmp_path / "user_ilc.py")
    path = _toml(tmp_path, "user_ilc.py:PlainILC", iterations=3)
    path.write_text(path.read_text() + '\n[sweep]\nseeds = [0, 1]\n[sweep.grid]\n"noise.variance" = [0.0, 2.5e-5]\n')
    from mjilc.experiments.sweep import run_sweep

    summary = run_sweep(path, tmp_path / "sweep", workers=2, progress=False)
    assert summary["status"] == "completed"
    with open(tmp_path / "sweep" / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    by = {}
    for r in rows:
        by.setdefault((r["grid_index"], r["seed"], r["iteration"]), {})[r["approach"]] = float(r["error_norm"])
    assert len(by) == 2 * 2 * 3 and all(v["mine"] == v["builtin"] for v in by.values())


# --- bad input: one line, exit 2 -------------------------------------------------------------------------------

BAD_APPROACHES = [
    ('kind = "no_such_module_xyz:Thing"', "cannot import module 'no_such_module_xyz'"),
    ('kind = "missing.py:Thing"', "no such file"),
    ('kind = "user_ilc.py:Nope"', "has no attribute 'Nope'"),
    ('kind = "user_ilc.py:NoUpdate"', "has no update(u_k, e_k) method"),
    ('kind = "user_ilc.py:PlainILC"\n[approach.options]\ngama = 0.5', "was rejected"),
    ('kind = "user_ilc.py:PlainILC"\n[approach.options]\ndelta = "two"', "rejected its options"),
    ('kind = "conventional"\nr2 = 1.0', "approach[0].r2 is not used by a 'conventional' approach"),
    ('kind = "parametric"\ngamma = 0.4', "approach[0].gamma is not used by a 'parametric' approach"),
    ('kind = "combined"\nbreakpoints = [0.0, 1.0]', "approach[0].breakpoints is not used by a 'combined' approach "
                                                    "with basis 'coulomb'"),
    ('kind = "conventional"\n[approach.options]\ngamma = 1', "approach[0].options is not used"),
    ('kind = "conventionl"', "did you mean 'conventional'"),
    ('kind = "parametric"\nbasis = "bspline"\nn_breakpoints = 100000001', "n_breakpoints asks for 100000001"),
]


@pytest.mark.parametrize("table, message", BAD_APPROACHES)
def test_bad_approach_tables_end_in_one_line(tmp_path, capsys, table, message):
    (tmp_path / "user_ilc.py").write_text((EXAMPLES / "my_ilc.py").read_text() +
                                          "\n\nclass NoUpdate:\n    def __init__(self, **kw):\n        pass\n")
    path = tmp_path / "bad.toml"
    path.write_text(f"[plant]\nkind = \"analytic\"\n[[approach]]\n{table}\n")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_bad_python_approaches():
    with pytest.raises(ConfigError, match="option 'r2' is not used by a 'conventional' approach"):
        Approach("conventional", r2=1.0)
    with pytest.raises(ConfigError, match="ilc must have an update"):
        Approach(name="x", ilc=object())
    with pytest.raises(ConfigError, match="needs a kind"):
        Approach(name="x")
    with pytest.raises(AttributeError, match="immutable"):
        Approach("conventional").name = "y"
