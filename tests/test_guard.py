"""The divergence guard (`mjilc.analysis.guard`): matrix-free operators against the dense lifted matrices, the deflation
of the never-updated samples, the decisions, and the CLI's refusal, warning and summary."""

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from mjilc import ConfigError
from mjilc.cli import main
from mjilc.analysis.guard import (ARNOLDI_STEPS, LANCZOS_STEPS, IterationMap, conventional_map, decide, guard_conventional,
                         sigma_max)
from mjilc.learning.ilc import ConventionalILC
from mjilc.analysis.lifted import lifted_tu, loop_model
from mjilc.control.feedback import ControllerParams

ROOT = Path(__file__).resolve().parents[1]
N = 400
SMALL = '[experiment]\niterations = 2\n[plant]\nkind = "analytic"\n[outputs]\nfigures = false\nrerun = false\n'


def dense_M(ilc, N, injection="reference"):
    """Q(I - L T_u) from the independent dense matrices (q_matrix, l_matrix, the Toeplitz of the Markov parameters)."""
    return ilc.q_matrix(N) @ (np.eye(N) - ilc.l_matrix(N) @ lifted_tu(N, injection=injection))


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_filters_equal_the_lifted_matrix(injection):
    m = loop_model(injection=injection)
    Tu = lifted_tu(N, injection=injection)
    v = np.random.default_rng(0).standard_normal((N, 3))
    scale = np.abs(Tu).sum(axis=1).max()  # ||T_u||_inf: rounding of a filter is relative to it
    # the recursive filter and the Toeplitz product differ by rounding only (measured ~4e-15 of the scale)
    assert np.max(np.abs(m.apply(v) - Tu @ v)) <= 1e-12 * scale
    assert np.max(np.abs(m.apply_transpose(v) - Tu.T @ v)) <= 1e-12 * scale


@pytest.mark.parametrize("cutoff, delta", [(15.0, 2), (None, 2), (None, 0), (15.0, 7)])
def test_dense_of_the_map_is_the_deflated_lifted_matrix(cutoff, delta):
    ilc = ConventionalILC(cutoff=cutoff, delta=delta)
    op = conventional_map(ilc, loop_model(), N)
    keep = ~op.frozen
    M = dense_M(ilc, N)
    # rounding only (measured <= 3e-15)
    np.testing.assert_allclose(op.dense(), M[np.ix_(keep, keep)], rtol=0, atol=1e-12)
    x = np.random.default_rng(1).standard_normal(op.learnable)
    np.testing.assert_allclose(op.apply_t(x), M[np.ix_(keep, keep)].T @ x, rtol=0, atol=1e-12)
    assert op.learnable == N - (delta if cutoff is None else 0)


def test_structural_samples_are_never_updated():
    """Q = 1: the rows of M at the last delta samples are identity rows, and the update leaves those inputs alone,
    whatever the error; so M = [[M_aa, M_ab], [0, I]] and its spectrum is that of M_aa plus delta ones."""
    delta = 2
    ilc = ConventionalILC(cutoff=None, delta=delta)
    M = dense_M(ilc, N)
    np.testing.assert_array_equal(M[N - delta:], np.eye(N)[N - delta:])
    rng = np.random.default_rng(2)
    u, e = rng.standard_normal(N), rng.standard_normal(N)
    np.testing.assert_array_equal(ilc.update(u, e)[N - delta:], u[N - delta:])
    op = conventional_map(ilc, loop_model(), N)
    assert op.structural_samples() == [N - 2, N - 1] and "stay at their initial values" in op.frozen_reason
    # with Q != 1 the filter spreads every update over all samples: nothing is structural
    assert conventional_map(ConventionalILC(delta=delta), loop_model(), N).structural_samples() == []


@pytest.mark.parametrize("cutoff, gamma", [(15.0, 0.5), (15.0, 3.0), (None, 0.5)])
def test_matrix_free_sigma_equals_dense(cutoff, gamma):
    ilc = ConventionalILC(cutoff=cutoff, gamma=gamma)
    op = conventional_map(ilc, loop_model(), N)
    M = dense_M(ilc, N)[np.ix_(~op.frozen, ~op.frozen)]
    s, converged = sigma_max(op)
    if converged:
        # 1e-9 is the required agreement; Lanczos stops at a Ritz residual bound of 1e-12 relative on sigma^2, which
        # bounds sigma's error far below it (measured 6e-16)
        assert s == pytest.approx(np.linalg.norm(M, 2), rel=1e-9, abs=0)
    else:
        # Q = 1: sigma_max sits in a cluster at ~1 (|1 - L T_u| -> 1 towards Nyquist); a Ritz value is then a
        # lower bound (measured 6e-6 below)
        assert s <= np.linalg.norm(M, 2) * (1 + 1e-12) and s >= 0.999
    assert cutoff is None or converged  # the paper's Q: converged


def test_paper_q1_design_converges_with_its_structural_samples():
    """Q = 1, gamma = 0.5, delta = 2: rho of the whole M is 1 (the two frozen inputs), of the learnable part 0.995."""
    r = guard_conventional(ConventionalILC(cutoff=None), loop_model(), N)
    assert r.decision == "converges" and r.criterion == "spectral_radius"
    assert r.structural_samples == [398, 399] and r.learnable_inputs == 398
    # rho(M_aa) ~ 0.995, but M_aa is far from normal: a 1e-12 perturbation moves it by ~1e-3 (measured 0.9953 ->
    # 0.9960); both stay below 1, which is what the decision requires
    assert 0.99 < r.figures["spectral_radius"] < 1 and 0.99 < r.figures["spectral_radius_perturbed"] < 1
    assert r.figures["sigma_max"] > 1  # not monotone: only the asymptotic criterion settles it
    assert "398, 399" in r.message


def test_diverging_design_is_found_dense_and_matrix_free():
    """gamma = 3, delta = 2, the paper's Q: rho ~ 1.95, found densely and by Arnoldi (dense_max = 0)."""
    ilc = ConventionalILC(gamma=3.0)
    rho = np.max(np.abs(np.linalg.eigvals(dense_M(ilc, N))))
    dense = guard_conventional(ilc, loop_model(), N)
    free = decide(conventional_map(ilc, loop_model(), N), dense_max=0)
    assert dense.decision == free.decision == "diverges"
    assert free.criterion == "growing_mode" and dense.criterion == "spectral_radius"
    # a well-separated dominant pair: Arnoldi's Ritz value agrees with LAPACK's (measured ~1e-9 relative; its
    # residual is checked <= 1e-8 relative inside the guard)
    assert free.value == pytest.approx(rho, rel=1e-6) and dense.value == pytest.approx(rho, rel=1e-9)
    assert 1.9 < rho < 2.0


def test_unresolved_design_is_inconclusive_not_refused():
    """Q = 1 without the dense branch: sigma_max ~ 1, eq. 4 ~ 1.0002 at Nyquist, no growing mode -> inconclusive."""
    r = decide(conventional_map(ConventionalILC(cutoff=None), loop_model(), N), dense_max=0)
    assert r.decision == "inconclusive"
    assert r.figures["frequency_criterion_max"] > 1 and r.figures["sigma_max"] > 0.999


def test_cost_is_a_bounded_number_of_filter_passes_at_N4000():
    """The guard at N = 4000 (T = 1 ms) never forms a matrix: at most LANCZOS_STEPS products with M'M and
    ARNOLDI_STEPS with M, each O(N) (its time is in `mjilc bench`)."""
    n = 4000
    m = loop_model(controller=ControllerParams(T=4.0 / n))
    calls = {"tu": 0}

    def counted(v):
        calls["tu"] += 1
        return m.apply(v)

    for cutoff in (15.0, None):
        calls["tu"] = 0
        base = conventional_map(ConventionalILC(T=4.0 / n, cutoff=cutoff, delta=20), m, n)
        op = IterationMap(base.shape, counted, m.apply_transpose, base.apply_q, base.apply_l, base.apply_l_t,
                          base.frozen, base.frozen_reason, base.frequency_criterion)
        r = decide(op)
        assert "spectral_radius" not in r.figures  # no dense eigenvalues above DENSE_MAX
        assert calls["tu"] <= LANCZOS_STEPS + ARNOLDI_STEPS + 2
        if cutoff is not None:
            assert r.decision == "converges" and r.criterion == "sigma_max" and r.value < 0.51


def test_joint_dimension():
    """Vectors (N, 2): two independent joints (block-diagonal M) with their own Q and L. sigma_max is the larger of
    the two joints' and the frozen inputs are named [sample, joint]."""
    n = 200
    m = loop_model()
    ilcs = (ConventionalILC(), ConventionalILC(cutoff=None, gamma=0.3, delta=3))

    def per_joint(method):
        return lambda x: np.stack([getattr(ilc, method)(x[:, j]) for j, ilc in enumerate(ilcs)], axis=1)

    frozen = np.zeros((n, 2), dtype=bool)
    frozen[n - 3:, 1] = True
    op = IterationMap((n, 2), m.apply, m.apply_transpose, per_joint("q_filter"), per_joint("l_apply"),
                      lambda x: per_joint("l_apply")(x[::-1])[::-1], frozen)
    # the dense reference, interleaved as the C-order flattening of (N, 2) puts it: input (t, j) at 2 t + j
    full = np.zeros((2 * n, 2 * n))
    for j, ilc in enumerate(ilcs):
        full[j::2, j::2] = dense_M(ilc, n)
    keep = ~frozen.reshape(-1)
    expected = full[np.ix_(keep, keep)]
    np.testing.assert_allclose(op.dense(), expected, rtol=0, atol=1e-12)  # rounding only, as for one joint
    s, _ = sigma_max(op)
    sigma = np.linalg.norm(expected, 2)
    # joint 2 (Q = 1) sets sigma_max, in a cluster at ~1: Lanczos gives a lower bound there (measured 1.4e-6 below)
    assert sigma - 1e-4 <= s <= sigma * (1 + 1e-12)
    assert op.structural_samples() == [[n - 3, 1], [n - 2, 1], [n - 1, 1]]
    assert op.learnable == 2 * n - 3


def test_bad_input():
    with pytest.raises(ConfigError, match=r"frozen must have shape \(400,\)"):
        IterationMap((N,), *(lambda v: v,) * 5, frozen=np.zeros(5, dtype=bool))
    with pytest.raises(ConfigError, match="delta = 400 must be < N = 400"):
        conventional_map(ConventionalILC(delta=400), loop_model(), N)


def test_no_import_cycle():
    """ilc and analysis both take the loop model from lifted, and neither imports the other."""
    def imported(path):
        tree = ast.parse((ROOT / "mjilc" / path).read_text())
        return {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}

    assert "analysis.lifted" in imported("learning/ilc.py") and "lifted" in imported("analysis/criteria.py")
    assert not any("criteria" in m for m in imported("learning/ilc.py"))
    assert not any("ilc" in m or "learning" in m for m in imported("analysis/criteria.py"))
    from mjilc import analysis, ilc
    from mjilc.analysis import lifted

    assert analysis.loop_model is lifted.loop_model and analysis.lifted_tu is lifted.lifted_tu
    assert ilc.markov_parameters is lifted.markov_parameters and ilc.lifted_matrix is lifted.lifted_matrix


def test_q1_design_runs_without_allow_divergent(tmp_path, capsys):
    path = tmp_path / "q1.toml"
    path.write_text(SMALL + '[noise]\nvariance = 0.0\n[[approach]]\nname = "I"\nkind = "conventional"\n'
                            'cutoff = "none"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "x"), "--quiet"]) == 0
    g = json.loads((tmp_path / "x" / "summary.json").read_text())["convergence_guard"]["I"]
    assert g["decision"] == "converges" and g["structural_samples"] == [398, 399] and g["structural_count"] == 2
    assert "never updated" in g["structural_reason"] and g["criterion"] == "spectral_radius"
    s = json.loads((tmp_path / "x" / "summary.json").read_text())
    assert s["wall_time_s"]["convergence_guard"] > 0


def test_diverging_design_is_refused(tmp_path, capsys):
    path = tmp_path / "g3.toml"
    path.write_text(SMALL + '[[approach]]\nkind = "conventional"\ngamma = 3.0\n')
    assert main(["run", str(path), "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "predicts divergence" in err and "spectral_radius = 1.95" in err and "--allow-divergent" in err
    assert not (tmp_path / "x").exists()


def test_analyze_reports_the_guard_with_q1(tmp_path, capsys):
    """`mjilc analyze --cutoff none`: the fixed point (eq. 5) is solved on the learnable inputs (the whole system
    is singular: its structural rows are zero), and the guard and the conditioning are reported."""
    assert main(["analyze", "--cutoff", "none", "--out", str(tmp_path / "a")]) == 0
    r = json.loads((tmp_path / "a" / "convergence.json").read_text())
    out = capsys.readouterr().out
    assert r["guard"]["decision"] == "converges" and r["structural_samples"] == [398, 399]
    assert r["spectral_radius"] == pytest.approx(1.0, abs=1e-9)  # the two structural unit eigenvalues
    assert r["spectral_radius_deflated"] < 1 and np.isfinite(r["predicted_final_error_norm"])
    # friction-free, noise-free measurement equals the lifted prediction (rounding, as in test_cli)
    assert r["measured_rate_friction_free"] == pytest.approx(r["predicted_rate"], rel=1e-9)
    assert "structural samples [398, 399]" in out and "ill-conditioned" in out and "guard: converges" in out
