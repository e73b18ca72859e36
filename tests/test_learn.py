"""The iteration driver: closed forms on the linear loop, twin experiments, and the paper's claims."""

import numpy as np
import pytest

from mjilc import AnalyticJoint, ConfigError, JointParams, MujocoJoint
from mjilc import friction as fr
from mjilc import reference as refs
from mjilc import Approach, learn
from mjilc.control.loop import run_episode
from mjilc.errors import PluginError

REF = refs.paper()
P0 = JointParams(fc=0.0)


# --- closed forms on the friction-free loop ------------------------------------------------------------------

def test_norm_optimal_exact_inverse_in_one_iteration():
    res = learn(Approach("norm-optimal", r2=0.0), plant=AnalyticJoint(P0), reference=REF, iterations=2,
                noise_variance=0.0)
    e0, e1 = (np.linalg.norm(ep.e) for ep in res.episodes)
    assert e1 <= 1e-9 * e0  # G is the exact lifted loop, so one step inverts it (e0[0] = 0 is reachable)


def test_norm_optimal_with_r2_decreases_monotonically():
    res = learn(Approach("norm-optimal", r2=0.5), plant=AnalyticJoint(P0), reference=REF, iterations=8,
                noise_variance=0.0)
    norms = [np.linalg.norm(ep.e) for ep in res.episodes]
    assert all(b < a for a, b in zip(norms, norms[1:]))


# --- twin experiments: recover the plant's friction from its own data ---------------------------------------

def test_coulomb_estimate_noise_free():
    res = learn(Approach("parametric"), plant=AnalyticJoint(), reference=REF, iterations=2, noise_variance=0.0)
    assert res.estimates[0][0] == pytest.approx(0.2, rel=0.02)


def test_coulomb_estimate_with_noise_over_seeds():
    est = [learn(Approach("parametric"), plant=AnalyticJoint(), reference=REF, iterations=1, seed=s).estimates[0][0]
           for s in range(6)]
    assert np.mean(est) == pytest.approx(0.2, rel=0.15)


def test_bspline_recovers_friction_curve_away_from_zero():
    basis = fr.BSplineBasis(fr.symmetric_breakpoints(2.0))
    res = learn(Approach("parametric", basis=basis, estimations=2), plant=AnalyticJoint(), reference=REF,
                iterations=3, noise_variance=0.0)
    model = res.friction_model
    v = np.r_[np.linspace(-1.5, -0.3, 30), np.linspace(0.3, 1.5, 30)]
    true = 0.2 * np.sign(v) + 0.01 * v
    # the operational "measurement" u_fb + u_fric also carries the loop's residual tracking torque (~J x'' error
    # and PD response), and a cubic spline rings next to the step: 0.03 N m = 15 % of f_c (measured ~0.01)
    assert np.max(np.abs(model.torque(v) - true)) <= 0.03


def test_w2_slows_theta_as_eq_26():
    lam = 800.0
    res = learn(Approach("parametric", estimations=3, W2=lam), plant=AnalyticJoint(), reference=REF, iterations=3)
    theta = 0.0
    for k in range(3):
        ep = res.episodes[k]
        phi = np.sign(fr.estimate_velocity(ep.y, 0.01))
        E = ep.u_fb + ep.u_fric - phi * theta
        theta = theta + phi @ E / (lam + phi @ phi)  # eq. 26 (Phi'Phi = N_s when no velocity is exactly zero)
        assert res.estimates[k][0] == pytest.approx(theta, rel=1e-12)


# --- the paper's claims, analytic plant, 3 seeds, 30 iterations ---------------------------------------------

@pytest.fixture(scope="module")
def paper_runs():
    approaches = {"I": Approach("conventional"), "II-1": Approach("parametric", estimations=1),
                  "II-2": Approach("parametric", estimations=2), "III-1": Approach("combined", estimations=1)}
    return {name: np.mean([learn(a, plant=AnalyticJoint(), reference=REF, iterations=30, seed=s).error_norms
                           for s in range(3)], axis=0) for name, a in approaches.items()}


def test_claims(paper_runs):
    r = paper_runs
    assert r["II-1"][1] <= 0.6 * r["II-1"][0]  # II cuts the error by >= 40 % in its first iteration
    assert r["I"][:11].min() <= 0.6 * r["I"][0]  # I by >= 40 % within 10 iterations
    assert r["III-1"][-10:].mean() < r["I"][-10:].mean()  # III ends below I
    assert r["II-2"][-10:].mean() <= 1.05 * r["II-1"][-10:].mean()  # two estimations no worse than one
    # II is flat after its estimation: no trend beyond the noise (+-8 % between iterations, measured)
    assert abs(r["II-1"][-10:].mean() - r["II-1"][1:11].mean()) <= 0.05 * r["II-1"][1:].mean()


def test_parametric_is_exactly_flat_without_noise():
    res = learn(Approach("parametric", estimations=1), plant=AnalyticJoint(), reference=REF, iterations=4,
                noise_variance=0.0)
    assert res.error_norms[1] < 0.5 * res.error_norms[0]
    assert res.error_norms[1] == res.error_norms[2] == res.error_norms[3]  # same inputs, same trial


# --- the driver's own contract ------------------------------------------------------------------------------

def test_noise_depends_only_on_seed_and_iteration():
    a = learn("conventional", plant=AnalyticJoint(), reference=REF, iterations=3, seed=4)
    b = learn("parametric", plant=AnalyticJoint(), reference=REF, iterations=5, seed=4)
    for k in range(3):
        np.testing.assert_allclose(a.episodes[k].y - a.episodes[k].x, b.episodes[k].y - b.episodes[k].x, atol=1e-15)
    longer = learn("conventional", plant=AnalyticJoint(), reference=REF, iterations=5, seed=4)
    np.testing.assert_array_equal(longer.error_norms[:3], a.error_norms)


@pytest.mark.parametrize("make", [AnalyticJoint, MujocoJoint])
def test_same_seed_identical_results(make):
    a = learn("combined", plant=make(), reference=REF, iterations=3, seed=1)
    b = learn("combined", plant=make(), reference=REF, iterations=3, seed=1)
    np.testing.assert_array_equal(a.error_norms, b.error_norms)
    np.testing.assert_array_equal(a.u_ilc, b.u_ilc)


def test_iteration_zero_is_shared_and_frozen_after_estimation():
    res = learn(Approach("combined", estimations=2), plant=AnalyticJoint(), reference=REF, iterations=5)
    assert len(res.estimates) == 2 and res.thetas[0] is None and res.thetas[3] is res.estimates[1]
    assert np.all(res.episodes[2].u_ilc == 0) and np.any(res.episodes[3].u_ilc != 0)  # ILC starts after
    np.testing.assert_array_equal(res.episodes[4].u_fric, res.episodes[3].u_fric)
    ref0 = run_episode(AnalyticJoint(), REF, seed=(0, 0))
    assert res.error_norms[0] == ref0.error_norm


def test_divergent_design_stops_with_status():
    res = learn(Approach("conventional", gamma=3.0, cutoff=None), plant=AnalyticJoint(), reference=REF,
                iterations=40, noise_variance=0.0)
    assert res.status == "diverged" and res.iterations_done < 40 and "exceeds 10 x iteration 0" in res.message
    assert len(res.error_norms) == res.iterations_done


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"kind": "magic"}, "approach kind must be one of"),
        ({"kind": "parametric", "estimations": 0}, "estimations must be an integer >= 1, got 0"),
        ({"kind": "combined", "W2": -1.0}, "W2 must be >= 0, got -1.0"),
        ({"kind": "conventional", "injection": "velocity"}, "injection must be one of"),
        ({"kind": "norm-optimal", "r2": float("nan")}, "r2 must be finite"),
    ],
)
def test_approach_rejects(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        Approach(**kwargs)


def test_learn_rejects():
    with pytest.raises(ConfigError, match="iterations must be an integer >= 1, got 0"):
        learn("conventional", plant=AnalyticJoint(), reference=REF, iterations=0)
    with pytest.raises(ConfigError, match="delta = 400 must be < N = 400"):
        learn(Approach("conventional", delta=400), plant=AnalyticJoint(), reference=REF, iterations=1)


# --- an approach's ILC is built once per loop ---------------------------------------------------------------------

def test_an_approachs_ilc_is_built_once_for_config_guard_and_every_learner(monkeypatch):
    from mjilc import config
    from mjilc.experiments.runner import check_convergence, learners_for
    from mjilc.learning.ilc import ConventionalILC, NormOptimalILC

    built = []
    post_init = ConventionalILC.__post_init__
    monkeypatch.setattr(ConventionalILC, "__post_init__", lambda self: (built.append(self), post_init(self))[1])
    states = []
    from_ss = NormOptimalILC.from_state_space.__func__
    monkeypatch.setattr(NormOptimalILC, "from_state_space",
                        classmethod(lambda cls, *a, **k: states.append(1) or from_ss(cls, *a, **k)))
    exp = config.build({"experiment": {"name": "t", "iterations": 2}, "plant": {"kind": "analytic"},
                        "approach": [{"kind": "conventional"}, {"kind": "norm-optimal"}]})
    assert len(built) == 1  # the config's up-front check built it (cut-off below Nyquist at T, delta < N)
    check_convergence(exp)  # the divergence guard's conventional ILC
    learners = learners_for(exp, "analytic") + learners_for(exp, "mujoco")
    assert len(built) == 1 and all(lr.ilc is built[0] for lr in learners[::2])
    assert exp.approaches[0].conventional(exp.controller.T) is built[0]
    assert len(states) == 1 and learners[1].ilc is learners[3].ilc  # norm-optimal: both plants share one model
    # another loop (a different T) is another update
    assert exp.approaches[0].conventional(0.02) is not built[0] and len(built) == 2


def test_an_approach_checks_its_ilc_options_before_any_loop_is_known():
    with pytest.raises(ConfigError, match=r"cutoff = -1.0 rad/s must be > 0"):
        Approach("conventional", cutoff=-1.0)
    with pytest.raises(ConfigError, match="delta must be an integer >= 0"):
        Approach("combined", delta=-1)
    # the cut-off against Nyquist needs T: checked when the learner builds it, before any trial runs
    with pytest.raises(ConfigError, match="below the Nyquist frequency pi/T = 314.159"):
        learn(Approach("conventional", cutoff=400.0), plant=AnalyticJoint(), reference=REF, iterations=1)


def test_a_users_ilc_class_is_built_for_each_learner():
    from mjilc.learning.approach import ILCSpec, LearningContext

    class Counting:
        def __init__(self):
            self.calls = 0

        def update(self, u, e):
            self.calls += 1
            return u

    spec = ILCSpec("mine", {}, lambda ctx, opts: Counting())
    ctx = LearningContext(T=0.01, N=10, n_joints=1, model=JointParams(), controller=None, injection="reference")
    assert spec.build(ctx) is not spec.build(ctx)  # it may keep state: never shared between learners


# --- rounds with groups: the sweep's round loop --------------------------------------------------------------------

class _Push:
    """An ILC update that pushes the input by a constant: the error grows (divergence), or raises at a trial."""

    def __init__(self, push=0.0, fail_at=None):
        self.push, self.fail_at, self.calls = push, fail_at, 0

    def update(self, u, e):
        self.calls += 1
        if self.fail_at is not None and self.calls > self.fail_at:
            raise RuntimeError("the update failed")
        return np.asarray(u) + self.push


def _learners(ilcs, seed=0):
    from mjilc.learning.driver import Learner

    return [Learner(Approach(name=f"a{i}", ilc=ilc), plant=AnalyticJoint(), reference=REF, seed=seed,
                    divergence_factor=1.5) for i, ilc in enumerate(ilcs)]


@pytest.mark.parametrize("batch", [False, True])
def test_rounds_groups_stop_on_their_own_and_match_separate_runs(batch):
    from mjilc.learning.driver import rounds

    # group 0 diverges at trial 1 (a 0.5 rad push), group 1 runs its 4 trials, group 2 only 2 (its own count)
    make = lambda: [_Push(0.5), _Push(0.0)], lambda: [_Push(0.0), _Push(0.001)], lambda: [_Push(0.002)]  # noqa: E731
    together = [L for f in make for L in _learners(f())]
    labels = [0, 0, 1, 1, 2]
    counts = [4, 4, 4, 4, 2]
    done = list(rounds(together, counts, groups=labels, batch=batch))
    assert done == [0, 1, 2, 3]
    assert [L.k for L in together] == [2, 2, 4, 4, 2] and together[0].status == "diverged"
    for f, g, n in zip(make, range(3), (4, 4, 2)):  # each group alone, by the plain rounds: the same bits
        alone = _learners(f())
        list(rounds(alone, n, batch=batch))
        mine = [L for L, lab in zip(together, labels) if lab == g]
        assert [L.norms for L in alone] == [L.norms for L in mine]


@pytest.mark.parametrize("batch", [False, True])
def test_rounds_on_error_stops_only_the_failing_group(batch):
    from mjilc.learning.driver import rounds

    learners = _learners([_Push(0.0, fail_at=1), _Push(0.0), _Push(0.0)])
    errors = []
    list(rounds(learners, 3, groups=["x", "x", "y"], on_error=lambda g, exc: errors.append((g, str(exc))),
                batch=batch))
    assert errors == [("x", "_Push.update raised RuntimeError: the update failed")]  # once; mjilc.plugin names it
    assert [L.k for L in learners][2] == 3 and learners[0].k == 2  # y went on; x stopped in round 1
    with pytest.raises(PluginError, match="the update failed"):  # without on_error it propagates (docs/faults.md)
        list(rounds(_learners([_Push(0.0, fail_at=1)]), 3, batch=batch))


def test_rounds_refuses_mismatched_groups_and_counts():
    from mjilc.learning.driver import rounds

    with pytest.raises(ConfigError, match="one label per learner"):
        list(rounds(_learners([_Push()]), 2, groups=[0, 1]))
    with pytest.raises(ConfigError, match="one count or one per learner"):
        list(rounds(_learners([_Push()]), [2, 2]))
