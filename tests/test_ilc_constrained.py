"""Constrained norm-optimal ILC (mjilc.learning.constrained): against the unconstrained update, the KKT conditions of
the condensed problem built independently from the closed loop, the bounds on the predicted input, bad bounds.

Tolerances (docs/constrained.md): PIQP stops when its primal and dual residuals (infinity norms) are at most
eps (1 + scale) and its duality gap at most eps (1 + |objective|), eps = SOLVER_TOLERANCE = 1e-10."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.experiments.bench_constrained import ClippedPlant
from mjilc.learning.ilc import NormOptimalILC
from mjilc.learning.constrained import SOLVER_TOLERANCE, ConstrainedILC, InputBounds, feedforward_need
from mjilc.analysis.lifted import lifted_tu
from mjilc.control.loop import run_episode
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.analytic import AnalyticJoint
from mjilc.control.reference import paper

EPS = SOLVER_TOLERANCE
P = JointParams()


def _trial(N: int, a: np.ndarray | None = None, *, u_max: float | None = None, plant_params: JointParams = P,
           noise: float = 0.0):
    ref = paper(duration=N * 0.01)
    plant = AnalyticJoint(plant_params)
    if u_max is not None:
        plant = ClippedPlant(plant, u_max)
    return ref, run_episode(plant, ref, ilc_input=a, noise_variance=noise, seed=3)


@pytest.mark.parametrize("injection", ["reference", "torque"])
@pytest.mark.parametrize("r1", [0.0, 0.5])
def test_inactive_bounds_give_the_norm_optimal_update(injection, r1):
    N = 400
    ref, ep0 = _trial(N, noise=2.5e-5)
    no = NormOptimalILC.from_loop(N, params=P, injection=injection, Q=1.0, R1=r1, R2=10.0)
    a1 = no.update(np.zeros(N), ep0.e)  # a non-zero a_k for the comparison below
    _, ep1 = _trial(N, a1 if injection == "reference" else None, noise=2.5e-5)
    expected = no.update(a1, ep1.e)
    for bounds in ({}, {"u_max": 50.0, "du_max": 1e5, "a_max": 10.0}):
        c = ConstrainedILC(N=N, model=P, injection=injection, q=1.0, r1=r1, r2=10.0, reference=ref, **bounds)
        got = c.update(a1, ep1.e, u_total=ep1.u)
        d = c.qp_data(a1, ep1.e, ep1.u)
        # The unconstrained minimiser a* solves M a* = rhs with M = q G'G + (r1 + r2) I >= (r1 + r2) I, so an
        # input off by delta leaves a stationarity residual of at least (r1 + r2) |delta|; the solver stops at a
        # residual of eps (1 + scale) per entry (scale: the largest data entry), i.e. <= sqrt(n) eps (1 + scale)
        # in the 2-norm, n variables; inactive bounds add multipliers <= gap / slack (slack > 40 N m, 9 rad:
        # negligible). The Riccati update itself is exact to ~1e-12 relative (tests/test_ilc_structured.py).
        scale = max(1.0, float(np.max(np.abs(d.c))), float(np.max(np.abs(d.b_eq))))
        tol = math.sqrt(d.P.shape[0]) * EPS * (1 + scale) / (r1 + 10.0) + 1e-12 * float(np.max(np.abs(expected)))
        assert np.max(np.abs(got - expected)) <= tol, (bounds, np.max(np.abs(got - expected)), tol)
        assert c.last["status"] == "PIQP_SOLVED"


def _condensed(N: int, injection: str = "reference"):
    """G (a -> x) from mjilc.analysis.lifted and H (a -> total input u) measured on the closed loop itself: the friction-free
    exact plant run with a unit ILC impulse at each sample j, minus the run without; columns of H."""
    ref = paper(duration=N * 0.01)
    lin = JointParams(fc=0.0)
    base = run_episode(AnalyticJoint(lin), ref, noise_variance=0.0, injection=injection).u
    H = np.empty((N, N))
    for j in range(N):
        imp = np.zeros(N)
        imp[j] = 1.0
        H[:, j] = run_episode(AnalyticJoint(lin), ref, ilc_input=imp, noise_variance=0.0, injection=injection).u - base
    return lifted_tu(N, params=P, injection=injection), H


# (bounds, weights r1, r2): each case makes its bound active on the first trial of the clipped plant (u_max 0.3)
CASES = {
    "u": ({"u_max": 0.27}, 0.0, 0.01),
    "u-and-rate": ({"u_max": 0.3, "du_max": 3.0}, 0.1, 10.0),
    "a": ({"a_max": 2e-4}, 0.1, 10.0),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_active_bounds_satisfy_the_kkt_conditions(case):
    N = 120
    bounds, r1, r2 = CASES[case]
    G, H = _condensed(N)
    # H from the loop is exact to rounding: its entries are differences of torques ~0.3 N m computed to ~1e-16
    # relative, i.e. ~1e-15 absolute; times |v| <= 1e-2 rad that is far below the tolerances below
    ref, ep = _trial(N, u_max=0.3)
    c = ConstrainedILC(N=N, model=P, q=1.0, r1=r1, r2=r2, reference=ref, **bounds)
    a_k = np.zeros(N)
    a = c.update(a_k, ep.e, u_total=ep.u)
    m = c.multipliers()
    d = c.qp_data(a_k, ep.e, ep.u)
    v = a - a_k
    b = InputBounds(**bounds)
    # the prediction's base: the measured request clipped to the box (what the drive gave where it clipped)
    base = ep.u if b.u is None else np.clip(ep.u, b.u_min, b.u_max)
    u_pred = base + H @ v
    # the class's own prediction is the same model run forward: equal to rounding
    assert np.max(np.abs(c.predicted_total_input - u_pred)) <= 1e-12
    grad = -c.q * G.T @ (ep.e - G @ v) + c.r1 * a + c.r2 * v
    lam = np.zeros(N)  # multiplier of the total-input rows, upper minus lower
    mu = np.zeros(N - 1)  # of the rate rows
    if d.G is not None:
        z = m["z_u"] - m["z_l"]
        lam[:] = z[d.u_rows] if d.u_rows.stop > d.u_rows.start else 0.0
        if d.du_rows.stop > d.du_rows.start:
            mu = z[d.du_rows]
    nu = (m["z_bu"] - m["z_bl"])[d.a_index]
    D = np.diff(np.eye(N), axis=0)  # (u[n] - u[n-1]) rows, n = 1 ... N-1
    # stationarity of the condensed problem: the dynamics multipliers are eliminated with dz, the inequality
    # multipliers are the QP's (the same constraint functions of a). Tolerance: the solver's dual residual
    # eps (1 + scale) per entry, scale the largest term of the sum
    terms = [grad, H.T @ lam, H.T @ D.T @ mu, nu]
    scale = max(float(np.max(np.abs(t))) for t in terms)
    residual = float(np.max(np.abs(sum(terms))))
    tol_s = 10 * EPS * (1 + scale)
    assert residual <= tol_s, (residual, scale)
    # primal feasibility (the prediction at every sample), to the solver's primal tolerance eps (1 + |u|)
    tol_p = 10 * EPS * (1 + float(np.max(np.abs(u_pred))))
    if b.u is not None:
        assert np.all(u_pred <= b.u_max + tol_p) and np.all(u_pred >= b.u_min - tol_p)
    if b.du is not None:
        rate = np.diff(u_pred) / c.T
        assert np.all(rate <= b.du_max + tol_p / c.T) and np.all(rate >= b.du_min - tol_p / c.T)
    if b.a is not None:
        assert np.all(a <= b.a_max + 10 * EPS) and np.all(a >= b.a_min - 10 * EPS)
    # dual feasibility: PIQP's multipliers are signed >= 0 per side
    for k in ("z_l", "z_u", "z_bl", "z_bu"):
        assert np.all(m[k] >= 0), k
    # complementarity: multiplier x slack summed is the duality gap, <= eps (1 + |objective|) at termination
    slacks = []
    if b.u is not None:
        slacks += [m["z_u"][d.u_rows] @ (b.u_max - u_pred), m["z_l"][d.u_rows] @ (u_pred - b.u_min)]
    if b.du is not None:
        du = np.diff(u_pred)
        slacks += [m["z_u"][d.du_rows] @ (b.du_max * c.T - du), m["z_l"][d.du_rows] @ (du - b.du_min * c.T)]
    if b.a is not None:
        slacks += [m["z_bu"][d.a_index] @ (b.a_max - a), m["z_bl"][d.a_index] @ (a - b.a_min)]
    objective = 0.5 * c.q * float((ep.e - G @ v) @ (ep.e - G @ v)) + 0.5 * c.r1 * a @ a + 0.5 * c.r2 * v @ v
    assert sum(abs(s) for s in slacks) <= 10 * EPS * (1 + objective) + 10 * EPS * scale, slacks
    # the bound is really active (the test would pass vacuously otherwise): its multipliers' term in the
    # stationarity sum is at least 1000 times the tolerance, so leaving it out would fail the check above
    constraint_terms = {"u": terms[1], "du": terms[2], "a": terms[3]}
    for key in ("u", "du", "a"):
        if getattr(b, key) is not None:
            assert np.max(np.abs(constraint_terms[key])) >= 1e3 * tol_s, key


def test_predicted_total_input_stays_within_the_bound_at_every_sample():
    N, u_max, du_max = 400, 0.3, 5.0
    ref = paper()
    c = ConstrainedILC(N=N, model=P, q=1.0, r2=10.0, u_max=u_max, du_max=du_max, reference=ref)
    plant = ClippedPlant(AnalyticJoint(P), u_max)
    a = np.zeros(N)
    at_limit = at_rate = 0
    for _ in range(5):
        # noise of 1e-4 rad rms: the PD turns the paper's 5e-3 rad into ~0.33 N m rms of torque, more than the
        # margin to u_max, which the drive then clips at nearly every sample whatever the ILC does
        ep = run_episode(plant, ref, ilc_input=a, noise_variance=1e-8, seed=1)
        a = c.update(a, ep.e, u_total=ep.u)
        u = c.predicted_total_input
        tol = 10 * EPS * (1 + u_max)  # the solver's primal tolerance, eps (1 + |u|) per row
        assert np.max(u) <= u_max + tol and np.min(u) >= -u_max - tol
        assert np.max(np.abs(np.diff(u))) / c.T <= du_max + tol / c.T
        at_limit = max(at_limit, int(np.sum(np.abs(u) >= u_max - 1e-6)))
        at_rate = max(at_rate, int(np.sum(np.abs(np.diff(u)) / c.T >= du_max - 1e-4)))
    assert at_limit >= 1 and at_rate >= 1  # both bounds are active on this problem (measured: ~20 and ~39 samples)


def test_base_cutoff_low_passes_the_measured_input():
    from mjilc.learning.ilc import ConventionalILC

    ref, ep = _trial(400, noise=2.5e-5)
    c = ConstrainedILC(N=400, model=P, u_max=0.3, reference=ref, base_cutoff=15.0)
    low = ConventionalILC(T=0.01, cutoff=15.0, order=2).q_filter(ep.u)
    assert np.array_equal(c.measured(ep.u), low)
    assert np.array_equal(c.base(ep.u), np.clip(low, -0.3, 0.3))
    raw = ConstrainedILC(N=400, model=P, u_max=0.3, reference=ref)
    assert np.array_equal(raw.measured(ep.u), ep.u)
    assert np.max(np.abs(ep.u)) > 0.3 and np.array_equal(raw.base(ep.u), np.clip(ep.u, -0.3, 0.3))
    with pytest.raises(ConfigError, match="cutoff"):
        ConstrainedILC(N=400, model=P, reference=ref, base_cutoff=1e4)


def test_the_qp_structure_is_banded_and_fixed():
    c = ConstrainedILC(N=50, model=P, u_max=0.3, du_max=20.0, a_max=0.1, reference=paper(duration=0.5))
    ref, ep = _trial(50)
    d1 = c.qp_data(np.zeros(50), ep.e, ep.u)
    d2 = c.qp_data(0.01 * np.ones(50), 2 * ep.e, ep.u + 0.1)
    for M in (d1.P, d1.A_eq, d1.G):
        rows, cols = M.nonzero()
        # x is ordered in time (a[n] at 4n, dz[n] at 4n - 3 ... 4n - 1): every row couples samples n-1 ... n+1
        assert np.max(np.abs(cols[:, None] - cols[None, :]) * (rows[:, None] == rows[None, :])) <= 8
    assert d1.P is d2.P and d1.A_eq is d2.A_eq and d1.G is d2.G  # set up once, only the vectors change


def test_feedforward_need_is_the_inverse_model_torque():
    ref = paper()
    need = feedforward_need(ref, P, ControllerParams())
    n = 100  # t = 1 s: r' = (pi/2) sin(pi) ~ 0, moving down just after; check an interior sample by hand
    i = 50  # t = 0.5 s: r' = pi/2 sin(pi/2) = pi/2 > 0
    J, T = P.J, 0.01
    r = ref.r
    expected = J * (r[i] - 2 * r[i - 1] + r[i - 2]) / T**2 + P.fc + P.fv * ref.velocity[i]
    assert need[i] == pytest.approx(expected, rel=1e-14)
    assert need.shape == (400,) and n < 400


@pytest.mark.parametrize("kwargs, fragment", [
    ({"u_min": 0.5, "u_max": 0.3}, "u_min = 0.5 N m is not below u_max = 0.3"),
    ({"a_min": 1.0, "a_max": -1.0}, "a_min = 1.0"),
    ({"u_max": float("nan")}, "u_max must be finite, got nan"),
    ({"u_max": float("inf")}, "u_max must be finite, got inf"),
    ({"du_max": float("-inf")}, "du_max must be finite"),
    ({"a_max": "big"}, "a_max must be a real number"),
    ({"u_max": -0.3}, "u_max = -0.3 N m alone is the symmetric bound"),
    ({"u_min": -0.3}, "u_min = -0.3 N m needs u_max too"),
    ({"du_min": 1.0, "du_max": 5.0}, "exclude a constant input"),
    ({"u_max": 0.2}, "u_max = 0.2 N m excludes the 0.2494"),
    ({"u_min": -0.2, "u_max": 1.0}, "u_min = -0.2 N m excludes the -0.2494"),
    ({"r1": 0.0, "r2": 0.0}, "r1 + r2 must be > 0"),
    ({"q": -1.0}, "q must be >= 0"),
    ({"n_joints": 2}, "n_joints = 2"),
    ({"controller": ControllerParams(ki=1.0)}, "controller.ki = 1.0"),
    ({"injection": "velocity"}, "injection must be one of"),
])
def test_bad_options_are_one_line_naming_the_value(kwargs, fragment):
    opts = {"N": 400, "model": P, "reference": paper(), **kwargs}
    with pytest.raises(ConfigError) as info:
        ConstrainedILC(**opts)
    msg = str(info.value)
    assert fragment in msg and "\n" not in msg, msg


def test_a_torque_bound_needs_the_reference_and_the_update_the_total_input():
    with pytest.raises(ConfigError, match="needs reference="):
        ConstrainedILC(N=400, model=P, u_max=0.3)
    c = ConstrainedILC(N=400, model=P, u_max=0.3, reference=paper())
    assert c.needs_total_input and ConstrainedILC(N=400, model=P, du_max=5.0).needs_total_input
    assert not ConstrainedILC(N=400, model=P, a_max=0.1).needs_total_input
    with pytest.raises(ConfigError, match="u_total=episode.u"):
        c.update(np.zeros(400), np.zeros(400))
    with pytest.raises(ConfigError, match=r"e_k must have shape \(400,\)"):
        c.update(np.zeros(400), np.zeros(399), u_total=np.zeros(400))
    with pytest.raises(ConfigError, match="u_total has a non-finite value at index 3"):
        c.update(np.zeros(400), np.zeros(400), u_total=np.r_[np.zeros(3), np.nan, np.zeros(396)])


def test_infeasible_bounds_are_reported():
    # a in [0.01, 0.02] rad from a_k = 0 moves the total input by ~g0 0.01 = 0.53 N m at the first sample (the PD's
    # direct path), beyond u_max = 0.3 from a base that is inside it
    ref, ep = _trial(400)
    c = ConstrainedILC(N=400, model=P, u_max=0.3, a_min=0.01, a_max=0.02, reference=ref)
    with pytest.raises(ConfigError, match="infeasible"):
        c.update(np.zeros(400), ep.e, u_total=ep.u)


def test_base_violation_reports_a_trial_the_drive_clipped():
    ref, ep = _trial(400)  # the first trial asks for up to ~0.35 N m
    c = ConstrainedILC(N=400, model=P, u_max=0.3, reference=ref)
    c.update(np.zeros(400), ep.e, u_total=ep.u)
    assert c.last["base_violation"] == pytest.approx(np.max(np.abs(ep.u)) - 0.3, rel=1e-12)
    wide = ConstrainedILC(N=400, model=P, u_max=1.0, reference=ref)
    wide.update(np.zeros(400), ep.e, u_total=ep.u)
    assert wide.last["base_violation"] == 0.0


def test_constrained_ilc_with_a_bound_on_a_plugs_into_the_learner():
    # without a total-input bound update(a_k, e_k) needs nothing more: the learner drives it as any ILCUpdate
    from mjilc import Approach, learn

    ref = paper()
    ilc = ConstrainedILC(N=ref.N, model=P, r2=10.0, a_max=5e-3)
    res = learn(Approach(name="constrained", ilc=ilc), plant=AnalyticJoint(), reference=ref, iterations=4,
                noise_variance=0.0)
    assert res.error_norms[-1] < res.error_norms[0]
    assert all(np.max(np.abs(ep.u_ilc)) <= 5e-3 + 10 * EPS for ep in res.episodes)
