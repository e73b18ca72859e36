"""AnalyticJoint: the exact solution of eq. 28-29. Closed forms first, then an independent integration, then
properties."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from mjilc import AnalyticJoint, ConfigError, JointParams
from mjilc.experiments.crosscheck import spin_down, stick_slip_torques

P = JointParams()


def advance(plant, torques, T=0.01):
    return np.array([plant.step(u, T) for u in torques])


# --- closed forms -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fv", [0.01, 0.0])
def test_spin_down_distance_and_stop_time(fv):
    p = JointParams(fv=fv)
    ts, xs = spin_down(p, 1.0)
    j = AnalyticJoint(p)
    j.reset(0.0, 1.0)
    x, v = j.step(0.0, ts * (1 - 1e-9))  # just before the stop it still moves
    assert v > 0
    j.reset(0.0, 1.0)
    x, v = j.step(0.0, ts + 0.5)
    # exact: stopped at the closed-form angle (rounding only: a few ulp of 0.02 rad)
    assert v == 0.0 and abs(x - xs) <= 1e-15


def test_constant_torque_slip_matches_closed_form():
    u, t = 0.5, 0.7
    J, fc, fv = P.J, P.fc, P.fv
    tau, vinf = J / fv, (u - fc) / fv
    j = AnalyticJoint(P)
    j.reset(0.1, 0.3)
    x, v = j.step(u, t)
    assert v == pytest.approx(vinf + (0.3 - vinf) * math.exp(-t / tau), rel=1e-14)
    assert x == pytest.approx(0.1 + vinf * t + (0.3 - vinf) * tau * (1 - math.exp(-t / tau)), rel=1e-13)


@pytest.mark.parametrize("u", [0.0, 0.1, -0.2, 0.2, -0.19999])
def test_stick_for_torque_within_coulomb(u):
    j = AnalyticJoint(P)
    j.reset(0.3, 0.0)
    x, v = j.step(u, 5.0)
    assert (x, v) == (0.3, 0.0)


def test_reversal_under_strong_opposing_torque():
    # moving +0.5 rad/s with u = -0.5: decelerates by (u - fc - fv v), stops at t*, then reverses with
    # J v' = u + fc - fv v.
    J, fc, fv, u, v0 = P.J, P.fc, P.fv, -0.5, 0.5
    tau = J / fv
    vinf1 = (u - fc) / fv
    t1 = tau * math.log((v0 - vinf1) / -vinf1)
    x1 = vinf1 * t1 + (v0 - vinf1) * tau * (1 - math.exp(-t1 / tau))
    vinf2 = (u + fc) / fv
    h = 0.05
    x2 = x1 + vinf2 * h + (0 - vinf2) * tau * (1 - math.exp(-h / tau))
    v2 = vinf2 * (1 - math.exp(-h / tau))
    j = AnalyticJoint(P)
    j.reset(0.0, v0)
    x, v = j.step(u, t1 + h)
    assert v < 0 and v == pytest.approx(v2, rel=1e-11)
    assert x == pytest.approx(x2, abs=1e-14)


def test_breakaway_only_above_coulomb():
    j = AnalyticJoint(P)
    j.reset()
    assert j.step(P.fc, 1.0) == (0.0, 0.0)
    x, v = j.step(P.fc * (1 + 1e-6), 1.0)
    assert x > 0 and v > 0


# --- independent exact solution -----------------------------------------------------------------------------

def reference_solution(torques, T, p, x0=0.0, v0=0.0):
    """Numerical integration of eq. 28-29 with event location (DOP853 at rtol 1e-13): independent of the
    closed form in AnalyticJoint. Within each held torque: integrate in the current direction until v = 0,
    then stick (|u| <= f_c) or restart in the other direction."""
    x, v = x0, v0
    out = []
    for u in torques:
        t, end = 0.0, T
        while t < end:
            if v == 0.0:
                if abs(u) <= p.fc:
                    break
                s = math.copysign(1.0, u)
            else:
                s = math.copysign(1.0, v)

            def rhs(_t, z, s=s):
                return [z[1], (u - s * p.fc - p.fv * z[1]) / p.J]

            def stop(_t, z, s=s):
                return z[1] if v != 0.0 else s  # no stop event while starting from rest

            stop.terminal, stop.direction = True, (-s if v != 0.0 else 0)
            sol = solve_ivp(rhs, (t, end), [x, v], method="DOP853", rtol=1e-13, atol=1e-15, events=stop)
            x, v = sol.y[0, -1], sol.y[1, -1]
            if sol.status == 1:  # the event: exactly at rest
                t = sol.t_events[0][0]
                x, v = sol.y_events[0][0][0], 0.0
            else:
                t = end
        out.append((x, v))
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_agrees_with_independent_exact_solution_on_stick_slip_sequence(seed):
    torques = stick_slip_torques(seed, segments=15, hold=20)
    j = AnalyticJoint(P)
    mine = advance(j, torques)
    ref = reference_solution(torques, 0.01, P)
    moving = np.abs(mine[:, 1]) > 0
    assert moving.any() and (~moving).any(), "the sequence must both stick and slip"
    # 1e-9 rad: DOP853's per-step tolerance summed over the sequence (docs/tolerances.md R4); measured 5e-15
    assert np.max(np.abs(mine[:, 0] - ref[:, 0])) <= 1e-9


# --- properties ---------------------------------------------------------------------------------------------

state = st.tuples(st.floats(-2, 2), st.floats(-3, 3))
params = st.builds(JointParams, J=st.floats(1e-3, 0.1), fc=st.floats(0, 0.5), fv=st.floats(0, 0.1))


@given(params, state, st.lists(st.floats(0.001, 0.5), min_size=1, max_size=20))
def test_kinetic_energy_never_increases_without_torque(p, s, durations):
    j = AnalyticJoint(p)
    j.reset(*s)
    energy = 0.5 * p.J * s[1] ** 2
    for h in durations:
        _, v = j.step(0.0, h)
        new = 0.5 * p.J * v * v
        assert new <= energy * (1 + 1e-12) + 1e-300
        energy = new


@given(params, st.floats(-2, 2), st.lists(st.floats(-1, 1), min_size=1, max_size=10), st.floats(0.001, 1))
def test_rest_stays_at_rest_within_coulomb(p, x0, fractions, h):
    j = AnalyticJoint(p)
    j.reset(x0, 0.0)
    for f in fractions:
        assert j.step(f * p.fc, h) == (x0, 0.0)


@given(params, state, st.floats(-1, 1), st.floats(0.001, 0.5), st.floats(0.01, 0.99))
def test_splitting_an_interval_changes_nothing(p, s, u, h, frac):
    """Position and velocity are continuous across events, and the solution is a flow: one step of h equals
    steps of frac h and (1 - frac) h, to rounding."""
    a, b = AnalyticJoint(p), AnalyticJoint(p)
    a.reset(*s)
    b.reset(*s)
    xa, va = a.step(u, h)
    b.step(u, frac * h)
    xb, vb = b.step(u, (1 - frac) * h)
    scale = 1 + abs(s[0]) + abs(s[1]) + abs(u) / p.J * h
    assert abs(xa - xb) <= 1e-11 * scale
    assert abs(va - vb) <= 1e-9 * scale + 1e-9 * abs(u) / p.J


def test_bad_input_rejected():
    j = AnalyticJoint(P)
    with pytest.raises(ConfigError, match="torque must be finite"):
        j.step(math.nan, 0.01)
    with pytest.raises(ConfigError, match="duration must be finite and > 0"):
        j.step(0.0, 0.0)
    with pytest.raises(ConfigError, match="finite state"):
        j.reset(math.inf, 0.0)
    with pytest.raises(ConfigError, match="JointParams"):
        AnalyticJoint({"J": 1})
