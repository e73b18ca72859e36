"""The constrained, gradient and model-free learners per axis (mjilc.learning.per_axis.PerAxisILC, per_axis_learner):
one axis of a decoupled arm is the single-joint learner, the PID axis's QP predicts the total input of an
independently simulated PID loop and keeps it within the bound, model-free per axis is gradient per axis with the
true T on a decoupled linear plant, and the arm example runs from the CLI.

Tolerances. The single-joint learners build the PD loop with three states (`loop_model`), the axes the PID loop
with four (`axis_loop_model`, ki = 0: one inert state); both are the same transfer function, so their filters
differ by the rounding of `scipy.signal.ss2tf` (relative ~1e-15 per coefficient), grown over N = 400 samples of a
loop whose slowest pole is 0.73: 1e-10 relative bounds it with margin (measured 1e-13). The QPs stop at PIQP's
eps = SOLVER_TOLERANCE = 1e-10 on residuals scaled by (1 + the largest term); two QPs of the same problem then
differ by at most ~eps x the scale of a (0.05 rad), so 1e-7 rad is a bound with margin (measured ~1e-11)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from mjilc.learning.per_axis import PerAxisILC, PerAxisModelFree, per_axis_guard
from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.learning.constrained import SOLVER_TOLERANCE, ConstrainedILC
from mjilc.learning.gradient import GradientILC, ModelFreeILC
from mjilc.analysis.lifted import axis_loop_model, plant_zoh, total_input_row
from mjilc.control.loop import run_episode
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.analytic import AnalyticJoint
from mjilc.control.reference import paper

N = 400
T = 0.01
C = ControllerParams()
JOINTS = (JointParams(), JointParams(J=0.02, fc=0.1, fv=0.03))  # two different axes, decoupled


def _axis(p: JointParams, injection: str = "reference", ki: float = 0.0):
    return axis_loop_model(p.J, p.fv, C.kp, C.kd, ki, T, injection)


def _trials():
    """Each joint's first trial (the paper reference, no noise, the exact plant with its Coulomb friction) as
    columns: e (N, 2), u (N, 2)."""
    ref = paper(duration=N * T)
    eps = [run_episode(AnalyticJoint(p), ref, noise_variance=0.0) for p in JOINTS]
    return ref, np.column_stack([ep.e for ep in eps]), np.column_stack([ep.u for ep in eps])


def rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_gradient_per_axis_is_the_single_joint_learner_on_each_column(injection):
    _, e, _ = _trials()
    per = PerAxisILC([GradientILC(T, N, 1, _axis(p, injection), injection=injection) for p in JOINTS], law="gradient")
    single = [GradientILC(T, N, 1, p, controller=C, injection=injection) for p in JOINTS]
    a = 0.01 * np.column_stack([np.sin(np.arange(N) / 30.0), np.cos(np.arange(N) / 50.0)])
    out = per.update(a, e)
    assert out.shape == (N, 2)
    for j, g in enumerate(single):
        assert abs(per.learners[j].beta - g.beta) <= 1e-10 * g.beta  # sigma_max of the same operator
        assert rel(out[:, j], g.update(a[:, j], e[:, j])) <= 1e-10  # reason: module docstring
    assert per.guard.decision == "converges" and per.guard.figures["per_axis"]
    assert len(per.guard.figures["axes"]) == 2 and "joint 2:" in per.guard.message


def test_constrained_per_axis_is_the_single_joint_qp_with_an_active_bound():
    ref, e, u = _trials()
    u_max, du_max = 0.26, 5.0  # N m (the first trial asks 0.35 and 0.29), N m/s: the rate bound is active
    need = [None, None]
    single = [ConstrainedILC(T, N, 1, p, controller=C, r2=1.0, u_max=u_max, du_max=du_max, reference=ref)
              for p in JOINTS]
    for j, s in enumerate(single):
        need[j] = s.need
    per = PerAxisILC([ConstrainedILC(T, N, 1, _axis(p), r2=1.0, u_max=u_max, du_max=du_max, need=need[j],
                                     input_row=total_input_row(C.kp, C.kd, 0.0, T, "reference", 4))
                      for j, p in enumerate(JOINTS)], law="constrained")
    assert per.needs_total_input
    out = per.update(np.zeros((N, 2)), e, u_total=u)
    for j, s in enumerate(single):
        a = s.update(np.zeros(N), e[:, j], u_total=u[:, j])
        assert np.max(np.abs(out[:, j] - a)) <= 1e-7  # reason: module docstring
    # the rate bound is active on both joints (the prediction reaches it) and both bounds kept, to the solver's
    # tolerance eps (1 + scale) per row, the rows in rad (divided by |D_a| = 52.7 N m/rad)
    pred = per.predicted_total_input
    tol = 10 * SOLVER_TOLERANCE * (1 + np.max(np.abs(u))) * 52.7
    rate = np.abs(np.diff(pred, axis=0)) / T
    assert np.all(np.max(rate, axis=0) >= du_max - 1e-4)
    assert np.all(rate <= du_max + tol / T) and np.all(np.abs(pred) <= u_max + tol)


def _pid_total_input(p: JointParams, ki: float, v: np.ndarray) -> np.ndarray:
    """The change of the total input of the PID loop (one axis, friction-free) for an ILC input change v at the
    reference, simulated sample by sample from the PID's own recursion (an independent computation of the QP's
    total-input rows)."""
    Ap, Bp = plant_zoh(p, T)
    s = np.zeros(2)
    e_prev = I = 0.0
    out = np.empty(v.size)
    for n in range(v.size):
        e_c = v[n] - s[0]
        I_new = I + ki * T * e_c
        u = C.kp * e_c + C.kd / T * (e_c - e_prev) + I_new  # u_fb = kp e + kd/T (e - e_prev) + I[n]
        out[n] = u
        s = Ap @ s + Bp * u
        e_prev, I = e_c, I_new
    return out


def test_the_pid_axis_qp_predicts_the_simulated_pid_and_keeps_the_bound():
    ki = 5.0  # N m/(rad s): a PID axis (four states); its loop is stable at these gains (checked below)
    p = JOINTS[0]
    m = _axis(p, ki=ki)
    assert np.max(np.abs(np.linalg.eigvals(m.A))) < 1
    ref, e, u = _trials()
    base = np.clip(u[:, 0], -0.3, 0.3)
    c = ConstrainedILC(T, N, 1, m, r2=1.0, u_max=0.3, du_max=5.0, need=np.zeros(N),
                       input_row=total_input_row(C.kp, C.kd, ki, T, "reference", 4))
    a = c.update(np.zeros(N), e[:, 0], u_total=u[:, 0])
    du = _pid_total_input(p, ki, a)
    # the class's prediction is the PID's simulated total input on the base: equal to rounding of a 400-step
    # recursion with gains ~50 N m/rad on a ~0.05 rad input (1e-12 relative of ~1 N m)
    assert np.max(np.abs(c.predicted_total_input - (base + du))) <= 1e-9
    tol = 10 * SOLVER_TOLERANCE * (1 + np.max(np.abs(u))) * c.D_a  # eps (1 + scale) on rows in rad (/ D_a)
    rate = np.abs(np.diff(base + du)) / T
    assert np.max(np.abs(base + du)) <= 0.3 + tol and np.max(rate) <= 5.0 + tol / T
    assert np.max(rate) >= 5.0 - 1e-4  # the rate bound is active


def test_model_free_per_axis_is_gradient_per_axis_with_the_true_T():
    """On a decoupled linear plant e = e0 - T_j a per column (each axis its own loop model, no noise) the three
    experiments' update is exactly gradient ILC with the true T (docs/constrained.md, section 3): 1e-10 relative
    over 4 iterations (rounding of the filters only)."""
    models = [_axis(p) for p in JOINTS]
    _, e0, _ = _trials()

    def run(a):  # the plant: every column through its own loop
        return e0 - np.column_stack([m.apply(a[:, j]) for j, m in enumerate(models)])

    mf = PerAxisModelFree([ModelFreeILC(T, N, 1, m, alpha=0.7) for m in models], law="model-free")
    gr = PerAxisILC([GradientILC(T, N, 1, m) for m in models], law="gradient")
    a_g = np.zeros((N, 2))
    for k in range(4):
        a_m = mf.input
        assert rel(a_m, a_g) <= 1e-10 if k else np.all(a_m == 0)
        x1, x2 = mf.inputs_for_round(0)
        mf.take(0, [run(x1), run(x2)])
        (x3,) = mf.inputs_for_round(1)
        mf.take(1, [run(x3)])
        a_g = gr.update(a_g, run(a_g))
    assert mf.iteration == 4
    with pytest.raises(TypeError):
        mf.update(a_g, e0)


def test_bad_per_axis_input_is_one_line():
    models = [_axis(p) for p in JOINTS]
    per = PerAxisILC([GradientILC(T, N, 1, m) for m in models], law="gradient")
    with pytest.raises(ConfigError, match=r"u_k must have shape \(400, 2\)"):
        per.update(np.zeros(N), np.zeros((N, 2)))
    bad = np.zeros((N, 2))
    bad[3, 1] = np.nan
    with pytest.raises(ConfigError, match="e_k"):
        per.update(np.zeros((N, 2)), bad)
    with pytest.raises(ConfigError, match="beta"):
        GradientILC(T, N, 1, models[0], beta=100.0)
    with pytest.raises(ConfigError, match="input_row"):
        ConstrainedILC(T, N, 1, models[0], r2=1.0)
    with pytest.raises(ConfigError, match="need="):
        ConstrainedILC(T, N, 1, models[0], r2=1.0, u_max=1.0,
                       input_row=total_input_row(C.kp, C.kd, 0.0, T, "reference", 4))


def test_the_guard_of_axes_is_the_worst_axis():
    models = [_axis(p) for p in JOINTS]
    gs = [GradientILC(T, N, 1, m, beta=b / GradientILC(T, N, 1, m).sigma_max ** 2) for m, b in zip(models, (1.0, 1.5))]
    g = per_axis_guard([x.guard for x in gs], "gradient")
    assert g.decision == "converges" and g.figures["worst_joint"] == 2
    assert abs(g.value - 1.5) <= 1e-9  # beta sigma^2 of joint 2, set to 1.5 above


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "puma560_constrained.toml"


def test_the_arm_example_runs_per_axis_from_the_cli(tmp_path, capsys):
    """examples/puma560_constrained.toml at 2 iterations on MuJoCo: every per-axis learner runs, its guard's
    report per axis is in summary.json, and the gradient learners lower the error in one step (on the paper arm
    measured 0.2604 -> 0.138/0.139 rad; norm-optimal and constrained with r2 = 10 more slowly, 0.236)."""
    path = tmp_path / "arm.toml"
    path.write_text(EXAMPLE.read_text().replace("iterations = 10", "iterations = 2"))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-rerun", "--threads", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    guard = summary["convergence_guard"]
    for name in ("norm-optimal", "constrained", "gradient", "model-free"):
        assert guard[name]["decision"] == "converges", guard[name]
        assert guard[name]["figures"]["per_axis"] and len(guard[name]["figures"]["axes"]) == 6
    for name in ("norm-optimal", "constrained", "gradient", "model-free"):  # behind the drive's +-60 N m per joint
        r = summary["results"]["mujoco"][name]
        assert len(r["samples_at_limit"]) == len(r["largest_request"]) == 2 and len(r["largest_request_per_joint_last"]) == 6
        assert r["largest_request"][0] >= 55.3  # joint 2's need on the nominal arm
        assert (r["samples_at_limit"][-1] > 0) == (r["largest_request"][-1] >= 60.0 - 1e-9)
    rows = list(csv.DictReader((out / "error_norms.csv").open()))
    norms = {name: [float(row[name]) for row in rows] for name in rows[0] if name != "iteration"}
    for name in ("norm-optimal", "constrained", "gradient", "model-free"):
        assert len(norms[name]) == 2 and norms[name][1] < 0.95 * norms[name][0], (name, norms[name])
    assert norms["gradient"][1] < 0.6 * norms["gradient"][0]


def test_an_arm_bound_below_the_need_is_one_line(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    text = EXAMPLE.read_text()
    plant_line = "u_max = 60.0    # N m, every joint: the drive"
    assert plant_line in text
    path.write_text(text.replace(plant_line, plant_line.replace("60.0", "70.0")).replace("u_max = 60.0 ", "u_max = 20.0 "))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mjilc: error: "), err
    # joint 1 needs 34.1 N m on the nominal arm at t = 0.13 s (inverse dynamics + friction at r')
    assert "approach[1].u_max = 20.0 N m excludes the 34.132 N m" in err and "(joint 1 of the per-axis" in err, err
    assert not out.exists()
    # the drive's own limit, per joint against the same need: joint 2 needs 55.3 N m
    path.write_text(text.replace(plant_line, plant_line.replace("60.0", "50.0")))
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "plant.u_max = 50.0 N m excludes the 55.3" in err and "joint 2 needs" in err, err
    assert not out.exists()
