"""Gradient ILC and model-free ILC (mjilc.learning.gradient): σ̄ by Lanczos against the dense 2-norm, gradient iterates
against the closed form of the lifted recursion on the exact plant, model-free against gradient ILC with the
true T_u, the round protocol and bad options."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.learning.gradient import GradientILC, ModelFreeILC, lifted_sigma_max, run_model_free
from mjilc.analysis.lifted import lifted_tu, loop_model
from mjilc.control.loop import run_episode
from mjilc.model.joint import JointParams
from mjilc.plants.analytic import AnalyticJoint
from mjilc.control.reference import paper

LINEAR = JointParams(fc=0.0)  # f_c = 0: the exact plant is the linear loop the lifted model describes


@pytest.mark.parametrize("injection", ["reference", "torque"])
@pytest.mark.parametrize("N", [40, 400])
def test_lanczos_sigma_max_is_the_dense_two_norm(injection, N):
    m = loop_model(LINEAR, injection=injection)
    sigma, converged = lifted_sigma_max(m, N)
    dense = np.linalg.norm(lifted_tu(N, params=LINEAR, injection=injection), 2)
    # the guard's Lanczos stops at a relative Ritz residual <= 1e-12 on sigma^2, i.e. <= 5e-13 on sigma; the
    # dense SVD is exact to ~N eps
    assert converged and abs(sigma - dense) <= 1e-12 * dense


@pytest.mark.parametrize("beta_scale", [None, 0.5, 1.9])
def test_gradient_iterates_equal_the_closed_form_of_the_lifted_recursion(beta_scale):
    N, K = 200, 8
    ref = paper(duration=N * 0.01)
    T = lifted_tu(N, params=LINEAR)
    sigma = np.linalg.norm(T, 2)
    beta = None if beta_scale is None else beta_scale / sigma**2
    ilc = GradientILC(N=N, model=LINEAR, beta=beta)
    b = ilc.beta
    # closed form on the lifted loop y = T_r r + T a: e_k = (I - b T T')^k e_0 = U diag((1 - b s^2)^k) U' e_0
    # and a_k = b T' (e_0 + ... + e_{k-1}); from the SVD T = U S V'
    e0 = run_episode(AnalyticJoint(LINEAR), ref, noise_variance=0.0).e
    U, s, _ = np.linalg.svd(T)
    c0 = U.T @ e0
    a = np.zeros(N)
    total = np.zeros(N)
    for k in range(K):
        ep = run_episode(AnalyticJoint(LINEAR), ref, ilc_input=a, noise_variance=0.0)
        e_closed = U @ ((1 - b * s**2) ** k * c0)
        # the exact plant against the lifted model: each closed-form ZOH step is exact to ~1e-16 relative and the
        # loop is stable, so ~N steps keep the error ~1e-13 of |e| (measured 1e-13); the SVD closed form adds
        # ~k N eps ~ 4e-13. 1e-10 relative leaves a wide margin and still catches a wrong sign or a missing T'
        # (either moves e by O(1) relative after one step)
        assert np.linalg.norm(ep.e - e_closed) <= 1e-10 * np.linalg.norm(e0), k
        total += e_closed
        a = ilc.update(a, ep.e)
        a_closed = b * T.T @ total
        assert np.linalg.norm(a - a_closed) <= 1e-10 * np.linalg.norm(a_closed), k
    # and it learns: monotone decrease on the exact linear plant (0 < b sigma^2 < 2)
    assert np.linalg.norm(ep.e) < np.linalg.norm(e0)


def test_gradient_update_is_the_transposed_product_for_two_dimensional_columns():
    N = 60
    ilc = GradientILC(N=N, model=LINEAR, injection="torque")
    rng = np.random.default_rng(0)
    a, e = rng.standard_normal((N, 1)), rng.standard_normal((N, 1))
    T = lifted_tu(N, params=LINEAR, injection="torque")
    out = ilc.update(a, e)
    assert out.shape == (N, 1)
    # O(N) backward filter against the dense product: both exact to ~N eps |T||e|
    assert np.max(np.abs(out - (a + ilc.beta * T.T @ e))) <= 1e-12 * (1 + ilc.beta * np.abs(T).sum(0).max())


def test_the_guard_refuses_beta_sigma_squared_at_least_two():
    sigma = np.linalg.norm(lifted_tu(400, params=LINEAR), 2)
    ok = GradientILC(N=400, model=LINEAR, beta=1.99 / sigma**2)
    assert ok.guard.decision == "converges" and ok.guard.value == pytest.approx(1.99, rel=1e-11)
    assert ok.guard.as_dict(timing=False)["figures"]["sigma_max"] == pytest.approx(sigma, rel=1e-12)
    for beta in (2.0 / sigma**2 * (1 + 1e-9), 5.0):
        with pytest.raises(ConfigError) as info:
            GradientILC(N=400, model=LINEAR, beta=beta)
        msg = str(info.value)
        assert "beta sigma^2 = " in msg and ">= 2" in msg and "choose beta < 2/sigma^2" in msg and "\n" not in msg
    for kwargs, fragment in (({"beta": 0.0}, "beta must be > 0"), ({"beta": float("nan")}, "beta must be finite"),
                             ({"n_joints": 3}, "n_joints = 3"), ({"N": 1}, "N must be an integer >= 2"),
                             ({"injection": "speed"}, "injection must be one of")):
        with pytest.raises(ConfigError, match=fragment):
            GradientILC(model=LINEAR, **kwargs)


@pytest.mark.parametrize("alpha", [1.0, 50.0])
def test_model_free_equals_gradient_ilc_with_the_true_T_u(alpha):
    N, K = 400, 6
    ref = paper()
    gradient = GradientILC(N=N, model=LINEAR)
    mf = ModelFreeILC(N=N, model=LINEAR, alpha=alpha)
    assert mf.beta == gradient.beta  # the same default step from the same model
    run = run_model_free(mf, [AnalyticJoint(LINEAR), AnalyticJoint(LINEAR)], ref, iterations=K, noise_variance=0.0)
    assert run.trials == 3 * K and run.inputs.shape == (K + 1, N) and run.errors.shape == (K, N)
    a = np.zeros(N)
    for k in range(K):
        ep = run_episode(AnalyticJoint(LINEAR), ref, ilc_input=a, noise_variance=0.0)
        assert np.linalg.norm(run.errors[k] - ep.e) <= 1e-10 * np.linalg.norm(ep.e)
        a = gradient.update(a, ep.e)
        # y_3 - y_2 = alpha T J e_1 is a difference of outputs ~1 rad computed to ~1e-16 each: relative to
        # alpha |T e| ~ alpha 1e-3 that is ~1e-13 for alpha = 1 (measured 1e-13), far inside 1e-10
        assert np.linalg.norm(run.inputs[k + 1] - a) <= 1e-10 * np.linalg.norm(a), k
    assert run.error_norms[-1] < 0.5 * run.error_norms[0]


def test_model_free_round_protocol():
    mf = ModelFreeILC(N=50, model=LINEAR, alpha=2.0, a0=np.linspace(0, 1, 50))
    a0, const = mf.inputs_for_round(0)
    assert np.array_equal(a0, np.linspace(0, 1, 50)) and np.all(const == pytest.approx(0.5))
    with pytest.raises(ConfigError, match="out of order"):
        mf.inputs_for_round(1)
    with pytest.raises(ConfigError, match="round 0 has 2 experiment"):
        mf.take(0, [np.zeros(50)])
    e1 = np.arange(50.0)
    assert mf.take(0, [e1, np.ones(50)]) is None
    (probe,) = mf.inputs_for_round(1)
    assert np.array_equal(probe, 0.5 + 2.0 * e1[::-1])
    with pytest.raises(ConfigError, match="e_3 has a non-finite value at index 0"):
        mf.take(1, [np.r_[np.nan, np.zeros(49)]])
    a1 = mf.take(1, [np.zeros(50)])
    assert np.allclose(a1, np.linspace(0, 1, 50) + mf.beta / 2.0 * np.ones(50), rtol=0, atol=1e-15)
    assert mf.iteration == 1 and np.array_equal(mf.error, e1)


def test_model_free_options():
    with pytest.raises(ConfigError, match="needs beta"):
        ModelFreeILC(N=50, model=None)
    assert ModelFreeILC(N=50, model=None, beta=0.3).guard is None
    for kwargs, fragment in (({"alpha": 0.0}, "alpha must be > 0"), ({"beta": 10.0}, ">= 2"),
                             ({"a0": np.zeros(49)}, r"a0 must have shape \(50,\)")):
        with pytest.raises(ConfigError, match=fragment):
            ModelFreeILC(N=50, model=LINEAR, **kwargs)
    mf = ModelFreeILC(N=50, model=LINEAR)
    with pytest.raises(ConfigError, match="two distinct plant objects"):
        p = AnalyticJoint(LINEAR)
        run_model_free(mf, [p, p], paper(duration=0.5), iterations=1)


def test_gradient_ilc_plugs_into_the_learner_as_an_ilc_update():
    # the mjilc.core.ILCUpdate contract: Approach(ilc=...) takes it as it is, learn() drives it
    from mjilc import Approach, learn

    ref = paper()
    approach = Approach(name="gradient", ilc=GradientILC(N=ref.N, model=JointParams()))
    res = learn(approach, plant=AnalyticJoint(), reference=ref, iterations=6, noise_variance=0.0)
    assert res.error_norms[-1] < 0.2 * res.error_norms[0]  # 0.319 -> ~0.03 rad in 5 updates (docs/constrained.md)


def test_model_free_alone_runs_in_lock_step_batches_as_it_runs_serially():
    # with every learner model-free there is no lock-step round of the others (its two rounds are its own): the
    # batched drive ran `run_episodes([])` and failed; now it gives the serial drive's numbers, bit for bit
    from mjilc.experiments.runner import learners_for
    from mjilc.io.config import build
    from mjilc.learning.driver import drive

    exp = build({"experiment": {"iterations": 3}, "plant": {"kind": "analytic"}, "reference": {"duration": 1.0},
                 "noise": {"variance": 0.0}, "approach": [{"name": "mf", "kind": "model-free"}]})

    def learners():
        return learners_for(exp, "analytic")

    serial, batched = learners(), learners()
    drive(serial, 3, batch=False)
    drive(batched, 3, batch=True)
    assert serial[0].norms == batched[0].norms and len(serial[0].norms) == 3
    assert serial[0].norms[-1] < serial[0].norms[0]  # it learned: the runs are not both empty


def test_a_reference_arm_deep_copies_into_an_independent_twin():
    # the twin plant of a model-free learner is a deep copy; the reference arm's Pinocchio model keeps the
    # pinocchio module, which cannot be copied, so `PinocchioArm.__deepcopy__` builds a new one from its table.
    # The twin from the same state under the same torques follows the same path, bit for bit, and stepping it
    # leaves the original where it was
    import copy

    pytest.importorskip("pinocchio")
    from mjilc.plants.reference import ReferenceArm

    arm = ReferenceArm("two_link")
    arm.reset([0.3, -0.2], [0.1, 0.0])
    twin = copy.deepcopy(arm)
    assert twin.rigid is not arm.rigid and twin.rigid.model is not arm.rigid.model
    start = arm.state().copy()
    tau = np.array([1.5, -0.5])
    q_twin = []
    for _ in range(20):
        twin.step(tau, 0.01)
        q_twin.append(twin.q.copy())
    assert np.array_equal(arm.state(), start)  # stepping the twin moved nothing of the original
    q_arm = []
    for _ in range(20):
        arm.step(tau, 0.01)
        q_arm.append(arm.q.copy())
    assert np.array_equal(np.array(q_twin), np.array(q_arm))
    assert not np.array_equal(q_arm[-1], start[:2])  # it moved: the comparison is of a path, not of rest
