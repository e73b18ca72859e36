"""The divergence guard's report of norm-optimal ILC (`mjilc.guard.norm_optimal_map`, `guard_norm_optimal`): the
matrix-free iteration map against the dense M = I - W^{-1}(r1 I + q G'T_p), its closed form on the learner's own
model, a delayed loop that grows and forgetting that cures it, and an entry for every learning approach of the
examples that docs/constrained.md and docs/disturbances.md table."""

from pathlib import Path

import numpy as np
import pytest

from mjilc.io.config import load
from mjilc.experiments.runner import check_convergence
from mjilc.analysis.guard import guard_norm_optimal, norm_optimal_map
from mjilc.learning.ilc import NormOptimalILC
from mjilc.analysis.lifted import delayed_loop_model, lifted_matrix, loop_model
from mjilc.control.feedback import ControllerParams, JointParams

ROOT = Path(__file__).resolve().parents[1]


def dense_iteration(N, r1, r2, delay, q=1.0):
    """M = I - W^{-1}(r1 I + q G'T_p), W = q G'G + (r1 + r2) I, from the dense lifted matrices (independent of the
    Riccati passes the map applies)."""
    m = loop_model(JointParams(), ControllerParams(), "reference")
    p = delayed_loop_model(JointParams(), ControllerParams(), "reference", delay)
    G, Tp = lifted_matrix(m.A, m.B, m.C, N), lifted_matrix(p.A, p.B, p.C, N)
    W = q * G.T @ G + (r1 + r2) * np.eye(N)
    return np.eye(N) - np.linalg.solve(W, r1 * np.eye(N) + q * G.T @ Tp), p


@pytest.mark.parametrize("r1, r2, delay", [(0.0, 1.0, 0), (0.1, 1.0, 0), (0.0, 10.0, 1), (0.5, 0.0, 1)])
def test_the_matrix_free_map_is_the_dense_iteration_matrix(r1, r2, delay):
    """M u and M' w through the learner's Riccati update equal the dense M and M'. Tolerance 1e-12 absolute:
    entries are O(1), both sides are O(N) sums of rounding-level terms (measured <= 5e-14 at N = 120)."""
    N = 120
    M, p = dense_iteration(N, r1, r2, delay)
    op = norm_optimal_map(NormOptimalILC.from_loop(N, Q=1.0, R1=r1, R2=r2), p)
    cols = np.eye(N)
    assert np.abs(op.full(cols) - M).max() <= 1e-12
    transpose = cols - op.apply_tu_t(op.apply_l_t(cols))  # M' = I - L' (T_u = I)
    assert np.abs(transpose - M.T).max() <= 1e-12
    frozen = np.flatnonzero(op.frozen).tolist()
    assert frozen == ([N - 1] if r1 == 0 else [])
    if r1 == 0:  # the never-updated last input: its row of M is the identity row
        assert np.array_equal(M[N - 1], cols[N - 1]) or np.abs(M[N - 1] - cols[N - 1]).max() <= 1e-12


def test_on_its_own_model_the_spectral_radius_is_the_closed_form():
    """M = r2 W^{-1}: spectral radius r2/(r2 + q s_min^2) over G's learnable columns, below 1; equal to the dense
    eigenvalues of M to 1e-12 (symmetric: well conditioned)."""
    N = 200
    M, p = dense_iteration(N, 0.0, 10.0, 0)
    report = guard_norm_optimal(NormOptimalILC.from_loop(N, Q=1.0, R1=0.0, R2=10.0), p)
    rho = np.abs(np.linalg.eigvals(M[:-1, :-1])).max()
    assert report.decision == "converges" and report.criterion == "spectral_radius"
    assert abs(report.value - rho) <= 1e-12 and report.value < 1
    assert report.structural_samples == [N - 1] and report.figures["law"] == "norm-optimal"


def test_a_delay_the_model_lacks_grows_and_forgetting_cures_it():
    """On the one-sample delayed loop (the model without it) r1 = 0 grows, spectral radius 1.0006 at N = 400 > 1 +
    1e-4 (the guard's dense eigenvalues, with its perturbation probe); r1 = 0.1 contracts, 0.9907 < 1 - 1e-3.
    Both against the dense eigenvalues of the independent M to 1e-4: M is far from normal, its top eigenvalue moves
    by 4e-5 under the guard's own probe (a perturbation of norm 1e-12; measured 1.00058 against 1.00062), and
    the two ways of forming M differ by rounding (measured 1.5e-6 apart); 1e-4 still leaves 1.0006 above 1."""
    N = 400
    for r1, expect in ((0.0, "diverges"), (0.1, "converges")):
        M, p = dense_iteration(N, r1, 10.0, 1)
        report = guard_norm_optimal(NormOptimalILC.from_loop(N, Q=1.0, R1=r1, R2=10.0), p)
        Ma = M[:-1, :-1] if r1 == 0 else M
        rho = np.abs(np.linalg.eigvals(Ma)).max()
        assert report.decision == expect, report.message
        assert abs(report.value - rho) <= 1e-4
        assert (rho > 1 + 1e-4) if expect == "diverges" else (rho < 1 - 1e-3)


@pytest.mark.parametrize("example", ["constrained.toml", "cogging.toml", "delay.toml"])
def test_every_learning_approach_of_the_examples_passes_the_guard(example):
    """Every approach with an ILC (conventional, norm-optimal, constrained, gradient, model-free) has the guard's
    report and it is "converges"; the only approaches without one are those with no ILC (II-1: friction only)."""
    exp = load(ROOT / "examples" / example)
    reports = dict(check_convergence(exp))
    learning = {a.name for a in exp.approaches if a.ilc is not None}
    assert set(reports) == learning
    assert "norm-optimal" in reports
    for name, report in reports.items():
        assert report.decision == "converges", (name, report.message)
        assert report.value < 1 or report.criterion == "beta_sigma2", (name, report.value)
