"""The conventional ILC's divergence guard on an arm, per axis (`mjilc.experiments.runner.check_convergence` through
`mjilc.learning.approach.loops_of`, docs/arm-learning.md): each axis's report against its iteration matrix built
independently (Pinocchio's mass matrix, scipy's ZOH, the PID stepped by hand, the Butterworth Q and the shift L
formed densely), the one report of the axes, the single joint's report unchanged, the one choice the learners and
the guard share, and the PUMA 560 from the CLI (its summary's guard entries; a divergent design refused)."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import butter, cont2discrete, sosfilt

from mjilc import ConfigError
from mjilc.analysis.guard import guard_conventional, guard_norm_optimal
from mjilc.analysis.lifted import delayed_loop_model, loop_model
from mjilc.cli import main
from mjilc.experiments.runner import check_convergence
from mjilc.io.config import build, load
from mjilc.learning.approach import JointLoop, LearningContext, PerAxisLoops, loops_of
from mjilc.learning.ilc import ConventionalILC, NormOptimalILC

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
#: (cutoff, order, gamma, delta) -> the decision and criterion every axis of the PUMA 560 gets at N = 100 (measured):
#: the example's design by sigma_max; Q = 1 by the dense spectral radius (sigma_max >= 1: not monotone); gamma = 3
#: diverges (rho ~ 1.90 on every axis)
DESIGNS = [((15.0, 2, 0.5, 2), "converges", "sigma_max"), (("none", 2, 0.5, 2), "converges", "spectral_radius"),
           ((15.0, 2, 3.0, 2), "diverges", "spectral_radius"), (("none", 2, 0.5, 1), "converges", "spectral_radius")]


def short_puma(designs) -> dict:
    """examples/puma560.toml with a 1 s reference (N = 100, one period) and one conventional approach per design."""
    raw = tomllib.loads((EXAMPLES / "puma560.toml").read_text())
    raw["reference"].update(period=1.0, duration=1.0)
    raw["approach"] = [{"name": f"c{i}", "kind": "conventional", "cutoff": c, "order": o, "gamma": g, "delta": d}
                       for i, ((c, o, g, d), *_) in enumerate(designs)]
    return raw


def axis_lifted(exp, j: int) -> np.ndarray:
    """T_u of joint j alone, built directly: m_j = M(q0)_jj by Pinocchio's CRBA of the nominal model (armature
    included), d_j the table's G² B, the plant m x'' = u - d x' by scipy's ZOH (`cont2discrete`), and the PID of
    the loop stepped by hand (u_I += ki T e_c, u_fb = kp e_c + kd (e_c - e_c[-1])/T + u_I, e_c = a - x, x sampled
    before u acts), all N unit inputs a = e_k at once: column k of T_u is the response to a unit ILC input at k."""
    from mjilc.plants.pinocchio import PinocchioArm

    N, T, c = exp.reference.N, exp.controller.T, exp.controller
    m = np.diag(PinocchioArm(exp.model.name, params=exp.model).mass_matrix(exp.reference.r[0]))[j]
    d = exp.model.damping[j]
    Ad, Bd, *_ = cont2discrete((np.array([[0.0, 1.0], [0.0, -d / m]]), np.array([[0.0], [1.0 / m]]), np.eye(2),
                                np.zeros((2, 1))), T, method="zoh")
    s, prev, integral, X, a = np.zeros((2, N)), np.zeros(N), np.zeros(N), np.zeros((N, N)), np.eye(N)
    for n in range(N):
        X[n] = s[0]
        e = a[n] - s[0]
        integral = integral + c.ki[j] * T * e
        u = c.kp[j] * e + c.kd[j] / T * (e - prev) + integral
        prev = e
        s = Ad @ s + Bd @ u[None, :]
    return X


def dense_iteration(exp, j: int, cutoff, order: int, gamma: float, delta: int) -> np.ndarray:
    """M_aa = Q(I - L T_u) of joint j on its learnable inputs: Q the Butterworth filter run forward then backward
    from zero states (scipy's `butter`, `sosfilt`), L = gamma on the delta-th superdiagonal, and with Q = 1 the
    last delta inputs (never updated) left out."""
    N, T = exp.reference.N, exp.controller.T
    if cutoff == "none":
        Q = np.eye(N)
    else:
        sos = butter(order, cutoff / (np.pi / T), output="sos")
        Q = sosfilt(sos, sosfilt(sos, np.eye(N), axis=0)[::-1], axis=0)[::-1]
    M = Q @ (np.eye(N) - gamma * np.eye(N, k=delta) @ axis_lifted(exp, j))
    k = N - delta if cutoff == "none" else N
    return M[:k, :k]


@pytest.fixture(scope="module")
def puma():
    exp = build(short_puma(DESIGNS), base=EXAMPLES)
    return exp, dict(check_convergence(exp))


@pytest.mark.parametrize("i", range(len(DESIGNS)))
def test_each_axis_is_judged_on_its_own_loop_against_its_dense_iteration_matrix(puma, i):
    """Every axis's report: its decision and criterion, sigma_max(M_aa) equal to numpy's 2-norm of the
    independent M_aa to 1e-11 absolute (Lanczos stops at a Ritz residual of 1e-12 of sigma^2, and the two ways of
    forming M differ by rounding: measured <= 7e-13), and where it is the criterion the spectral radius equal to
    numpy's eigenvalues to 1e-8 (M is far from normal: its eigenvalues move by ~1e-10 under rounding-level
    perturbations, measured <= 1.2e-10 apart; 1e-8 still leaves every case here >= 0.01 from 1)."""
    exp, reports = puma
    (cutoff, order, gamma, delta), decision, criterion = DESIGNS[i]
    report = reports[f"c{i}"]
    axes = report.figures["axes"]
    assert report.figures["per_axis"] and report.figures["law"] == "conventional" and len(axes) == exp.n_joints
    for j, ax in enumerate(axes):
        M = dense_iteration(exp, j, cutoff, order, gamma, delta)
        assert (ax["decision"], ax["criterion"]) == (decision, criterion), (j, ax["message"])
        assert abs(ax["figures"]["sigma_max"] - np.linalg.norm(M, 2)) <= 1e-11, j
        if criterion == "spectral_radius":
            assert abs(ax["value"] - np.abs(np.linalg.eigvals(M)).max()) <= 1e-8, j
        assert ax["learnable_inputs"] == M.shape[0] and ax["inputs"] == exp.reference.N
        assert ax["structural_samples"] == (list(range(M.shape[0], exp.reference.N)) if cutoff == "none" else [])


@pytest.mark.parametrize("i", range(len(DESIGNS)))
def test_the_axes_reports_are_one_report_of_the_worst_axis(puma, i):
    """One report: "converges" only if every axis does, "diverges" if one does; the value and criterion the worst
    axis's (the largest), named in `worst_joint`; the message names every joint."""
    exp, reports = puma
    report = reports[f"c{i}"]
    values = [ax["value"] for ax in report.figures["axes"]]
    worst = int(np.argmax(values))
    assert report.decision == DESIGNS[i][1] and report.value == values[worst]
    assert report.figures["worst_joint"] == worst + 1 and report.criterion == report.figures["axes"][worst]["criterion"]
    assert report.message.startswith(f"{report.decision}: conventional per axis, joint 1: ")
    assert all(f"joint {j + 1}: " in report.message for j in range(exp.n_joints))


def test_a_design_shared_by_approaches_is_judged_once():
    """The example's I, III-1 and III-2 share one design: one report for all three."""
    reports = dict(check_convergence(load(EXAMPLES / "puma560.toml")))
    assert reports["I"] is reports["III-1"] is reports["III-2"]
    assert reports["I"].decision == "converges" and reports["I"].figures["per_axis"]


@pytest.mark.parametrize("example", ["paper.toml", "delay.toml", "torque-injection.toml"])
def test_the_single_joints_report_is_the_lifted_joints_as_before(example):
    """The single joint keeps its one report: `guard_conventional` on the joint's PD loop (the delayed loop with
    an actuator delay), equal entry for entry (the wall time aside), and the norm-optimal guard on the loop that
    runs; nothing per axis."""
    exp = load(EXAMPLES / example)
    reports = dict(check_convergence(exp))
    seen = 0
    for a in exp.approaches:
        if a.ilc_kind == "conventional":
            model = delayed_loop_model(exp.joint, exp.controller, a.injection, exp.delay) if exp.delay else \
                loop_model(exp.joint, exp.controller, a.injection)
            want = guard_conventional(ConventionalILC(T=exp.controller.T, cutoff=a.cutoff, order=a.order,
                                                      gamma=a.gamma, delta=a.delta), model, exp.reference.N)
        elif a.ilc_kind == "norm-optimal":
            ilc = NormOptimalILC.from_loop(exp.reference.N, params=exp.joint, controller=exp.controller,
                                           injection=a.injection, Q=a.q, R1=a.r1, R2=a.r2)
            want = guard_norm_optimal(ilc, delayed_loop_model(exp.joint, exp.controller, a.injection, exp.delay))
        else:
            continue
        seen += 1
        got = reports[a.name]
        assert got.as_dict(timing=False) == want.as_dict(timing=False), a.name
        assert "per_axis" not in got.figures
    assert seen >= 1


def test_the_learners_and_the_guard_read_one_choice():
    """`loops_of` is the one choice: the joint's context is its PD loop (one model, the `loop_model` the guard
    used), an arm's is per axis, and the per-axis learner the factory builds is on exactly the guard's models (bit
    for bit, so norm-optimal's guard takes its closed form on the learner's own model); an arm's axes have no
    delayed loop model, so a delay is refused in one line."""
    joint = load(EXAMPLES / "paper.toml")
    ctx = LearningContext(T=joint.controller.T, N=joint.reference.N, n_joints=1, model=joint.joint,
                          controller=joint.controller, injection="reference", start=joint.reference.r[0])
    loops = loops_of(ctx)
    assert isinstance(loops, JointLoop)
    (m,) = loops.models()
    want = loop_model(joint.joint, joint.controller, "reference")
    assert all(np.array_equal(x, y) for x, y in zip((m.A, m.B, m.C), (want.A, want.B, want.C)))

    arm = load(EXAMPLES / "puma560.toml")
    ctx = LearningContext(T=arm.controller.T, N=arm.reference.N, n_joints=arm.n_joints, model=arm.model,
                          controller=arm.controller, injection="reference", start=arm.reference.r[0],
                          reference=arm.reference)
    loops = loops_of(ctx)
    assert isinstance(loops, PerAxisLoops)
    ilc = next(a for a in arm.approaches if a.ilc_kind == "norm-optimal").build_ilc(ctx)
    models = loops.models()
    assert len(models) == len(loops.axes(ilc)) == arm.n_joints
    for mine, its in zip(models, ilc.models):
        assert all(np.array_equal(x, y) for x, y in zip((mine.A, mine.B, mine.C), (its.A, its.B, its.C)))
    with pytest.raises(ConfigError, match="actuator delay of 1 samples has no per-axis loop model"):
        loops.models(1)


def test_the_puma_runs_from_the_cli_with_its_conventional_guard(tmp_path):
    """`mjilc run` of the PUMA 560 example (1 s, 2 iterations): summary.json's convergence_guard has every
    approach with an ILC, the conventional ones (I, III-1, III-2) per axis, each axis "converges" by sigma_max
    < 1, the values those `check_convergence` gives (the summary is the guard's report)."""
    text = (EXAMPLES / "puma560.toml").read_text().replace("iterations = 50", "iterations = 2")
    text = text.replace("period = 2.0", "period = 1.0").replace("duration = 4.0", "duration = 1.0")
    path = tmp_path / "puma.toml"
    path.write_text(text + "\n[outputs]\nfigures = false\nrerun = false\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    guard = json.loads((tmp_path / "out" / "summary.json").read_text())["convergence_guard"]
    assert list(guard) == ["I", "III-1", "III-2", "norm-optimal", "two-step"]
    expected = dict(check_convergence(load(path)))
    for name in ("I", "III-1", "III-2"):
        g = guard[name]
        assert g["decision"] == "converges" and g["criterion"] == "sigma_max" and g["value"] < 1
        assert g["figures"]["per_axis"] and len(g["figures"]["axes"]) == 6
        assert all(ax["decision"] == "converges" for ax in g["figures"]["axes"])
        assert [ax["value"] for ax in g["figures"]["axes"]] == \
            [ax["value"] for ax in expected[name].figures["axes"]]


def test_a_divergent_conventional_design_on_the_arm_is_refused_before_it_runs(tmp_path, capsys):
    """gamma = 3 diverges on every axis of the PUMA 560 (rho ~ 1.90): `mjilc run` refuses it in one line naming
    the criterion and the way out, exit 2, nothing written; before the guard per axis it ran unguarded."""
    raw = (EXAMPLES / "puma560.toml").read_text().replace("gamma = 0.5", "gamma = 3.0")
    raw = raw.replace("period = 2.0", "period = 1.0").replace("duration = 4.0", "duration = 1.0")
    path = tmp_path / "g3.toml"
    path.write_text(raw)
    assert main(["run", str(path), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "approach 'I'" in err and "predicts divergence" in err
    assert "spectral_radius = 1.90" in err and "--allow-divergent" in err
    assert not (tmp_path / "x").exists()
