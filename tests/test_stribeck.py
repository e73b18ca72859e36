"""Plant friction beyond the paper : Stribeck (eq. 6) and asymmetric Coulomb on both plants.

Strongest reference first: closed forms (the Coulomb special case against AnalyticJoint, asymmetric Coulomb
against AnalyticJoint with an offset torque), then an independent integration (scipy's solve_ivp) and
tolerance tightening for the Stribeck reference, then properties, then MuJoCo against the reference with
MuJoCo's first-order tolerances. Every bound is derived or measured in docs/tolerances.md.
"""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from mjilc import AnalyticJoint, ConfigError, JointParams, MujocoJoint, run_episode
from mjilc.experiments.crosscheck import (
    OffsetCoulombJoint,
    closed_loop_gap,
    default_asymmetric,
    default_stribeck,
    plant_gap,
    stick_slip_torques,
)
from mjilc.plants import IntegratedJoint, analytic_plant
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, Stribeck, plant_friction
from mjilc.control.reference import paper

P = JointParams()
T = 0.01
DT = 1e-4
STRIBECK = Stribeck(fc=0.2, fs=0.3, vs=0.1, fv=0.01)
ASYM = AsymmetricCoulomb(fc_pos=0.25, fc_neg=0.15, fv=0.01)


def states(plant, torques, x0=0.0, v0=0.0):
    plant.reset(x0, v0)
    return np.array([plant.step(u, T) for u in np.asarray(torques, dtype=float).tolist()])


# --- the friction descriptions ---------------------------------------------------------------------------------

def test_torque_curves_and_breakaway_levels():
    v = np.array([-2.0, -1e-9, 0.0, 1e-9, 0.05, 2.0])
    assert np.array_equal(Coulomb(0.2, 0.01).torque(v), 0.2 * np.sign(v) + 0.01 * v)
    s = STRIBECK.torque(v)
    assert s[2] == 0.0  # sign(0) = 0
    assert s[3] == pytest.approx(0.3 + 1e-11, rel=1e-14) and s[1] == pytest.approx(-0.3 - 1e-11, rel=1e-14)  # f_s
    assert s[4] == pytest.approx(0.2 + 0.1 * math.exp(-0.25) + 0.01 * 0.05, rel=1e-15)
    assert s[5] == pytest.approx(0.2 + 0.02, rel=1e-15)  # e^{-400}: the Coulomb level at speed
    a = ASYM.torque(v)
    assert list(a[[0, 2, 5]]) == pytest.approx([-0.15 - 0.02, 0.0, 0.25 + 0.02], rel=1e-15)
    assert isinstance(STRIBECK.torque(0.5), float) and STRIBECK.torque(v.reshape(2, 3)).shape == (2, 3)
    assert (STRIBECK.breakaway(1), STRIBECK.breakaway(-1)) == (0.3, 0.3)
    assert (ASYM.breakaway(1), ASYM.breakaway(-1)) == (0.25, 0.15)
    assert (ASYM.symmetric, ASYM.offset) == pytest.approx((0.2, 0.05))


@pytest.mark.parametrize("fr", [Coulomb(0.2, 0.01), STRIBECK, ASYM, Stribeck(0.0, 0.0, 1.0, 0.0)])
def test_branch_continues_the_curve_through_rest(fr):
    for s in (1, -1):
        tau = fr.branch(s)
        # branch(s)(0) is s * breakaway(s): what the integrator starts from (rounding of fc + (fs - fc) only)
        assert tau(0.0) == pytest.approx(s * fr.breakaway(s), abs=1e-16)
        for v in (1e-3, 0.1, 3.0):
            assert tau(s * v) == pytest.approx(fr.torque(s * v), rel=1e-15, abs=1e-300)


@pytest.mark.parametrize("fr", [Coulomb(0.2, 0.01), STRIBECK, ASYM])
def test_describe_is_json(fr):
    d = fr.describe()
    assert json.loads(json.dumps(d)) == d and d["kind"] == fr.kind
    assert plant_friction(d.pop("kind"), **d) == fr


@pytest.mark.parametrize("build, message", [
    (lambda: Stribeck(fs=0.1), "fs must be >= fc = 0.2 N m, got 0.1 N m"),
    (lambda: Stribeck(vs=0.0), "vs must be > 0, got 0.0 rad/s"),
    (lambda: Stribeck(vs=-0.1), "vs must be > 0, got -0.1 rad/s"),
    (lambda: Stribeck(fc=-0.2), "fc must be >= 0, got -0.2 N m"),
    (lambda: Stribeck(fs=math.nan), "fs must be finite, got nan N m"),
    (lambda: Stribeck(vs=math.inf), "vs must be finite, got inf rad/s"),
    (lambda: Stribeck(fv=-0.01), "fv must be >= 0, got -0.01 N m s/rad"),
    (lambda: Coulomb(fc="0.2"), "fc must be a real number, got '0.2' N m"),
    (lambda: AsymmetricCoulomb(fc_neg=-0.15), "fc_neg must be >= 0, got -0.15 N m"),
    (lambda: AsymmetricCoulomb(fc_pos=math.inf), "fc_pos must be finite, got inf N m"),
    (lambda: plant_friction("dahl", fc=0.2), "plant friction must be one of coulomb, stribeck, asymmetric, lugre; got 'dahl'"),
    (lambda: plant_friction("stribeck", fc=0.2, fv=0.01), "stribeck friction needs fs, vs"),
    (lambda: plant_friction("coulomb", fc=0.2, fv=0.01, fs=0.3), "coulomb friction has no field 'fs'"),
    (lambda: STRIBECK.breakaway(0), "direction must be +1 (positive motion) or -1 (negative motion), got 0"),
    (lambda: IntegratedJoint(P, friction=JointParams()), "friction must be a PlantFriction"),
    (lambda: MujocoJoint(P, friction="stribeck"), "friction must be a PlantFriction"),
])
def test_validation_messages(build, message):
    with pytest.raises(ConfigError, match=f"^{re_escape(message)}") as err:
        build()
    assert "\n" not in str(err.value)


def re_escape(text):
    import re

    return re.escape(text)


# --- the reference integration: closed forms ------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("fr", [None, Coulomb(0.2, 0.01), Stribeck(0.2, 0.2, 0.1, 0.01), Stribeck(0.2, 0.2, 5.0, 0.01)])
def test_coulomb_special_case_equals_analytic_open_loop(fr, seed):
    ours = states(IntegratedJoint(P, fr), stick_slip_torques(seed))
    exact = states(AnalyticJoint(P), stick_slip_torques(seed))
    assert (ours[:, 1] == 0).any() and (ours[:, 1] != 0).any(), "the sequence must both stick and slip"
    # 1e-8 rad: DOP853's per-step tolerance summed over an episode (docs/tolerances.md R1); measured 6e-15
    assert np.max(np.abs(ours[:, 0] - exact[:, 0])) <= 1e-8
    assert np.array_equal(ours[:, 1] == 0, exact[:, 1] == 0)  # the same samples end at rest


@pytest.mark.parametrize("fr", [None, Stribeck(0.2, 0.2, 0.1, 0.01)])
def test_coulomb_special_case_equals_analytic_closed_loop(fr):
    exact = run_episode(AnalyticJoint(P), paper(), seed=3)
    ours = run_episode(IntegratedJoint(P, fr), paper(), seed=3)
    assert np.max(np.abs(ours.x - exact.x)) <= 1e-8  # docs/tolerances.md R1 (measured 3e-16)


def test_asymmetric_equals_offset_closed_form():
    # asymmetric Coulomb = symmetric Coulomb (fc+ + fc-)/2 driven by u - (fc+ - fc-)/2: an exact closed form
    for seed in (0, 1):
        ours = states(IntegratedJoint(P, ASYM), stick_slip_torques(seed))
        exact = states(OffsetCoulombJoint(P.J, ASYM), stick_slip_torques(seed))
        assert np.max(np.abs(ours[:, 0] - exact[:, 0])) <= 1e-8  # docs/tolerances.md R1 (measured ~1e-14)
    e1 = run_episode(IntegratedJoint(P, ASYM), paper(), seed=0)
    e2 = run_episode(OffsetCoulombJoint(P.J, ASYM), paper(), seed=0)
    assert np.max(np.abs(e1.x - e2.x)) <= 1e-8  # docs/tolerances.md R1 (measured 3e-16)


# --- the reference integration: Stribeck, independent solution and convergence --------------------------------

def solve_ivp_solution(torques, fr: Stribeck, J=P.J, rtol=1e-13):
    """Eq. 6 in eq. 28 integrated by scipy's DOP853 with terminal events at v = 0, written from the formula
    (not from `branch`): independent of IntegratedJoint's stepper and stop location."""
    fc, fs, vs, fv = fr.fc, fr.fs, fr.vs, fr.fv
    x, v = 0.0, 0.0
    out = []
    for u in torques:
        t = 0.0
        while t < T:
            if v == 0.0:
                if abs(u) <= fs:
                    break
                s = math.copysign(1.0, u)
            else:
                s = math.copysign(1.0, v)

            def rhs(_t, z, s=s, u=u):
                return [z[1], (u - s * (fc + (fs - fc) * math.exp(-(z[1] / vs) ** 2)) - fv * z[1]) / J]

            def stop(_t, z):
                return z[1]

            stop.terminal, stop.direction = True, -s
            events = stop if v != 0.0 else None  # no stop while starting from rest (v moves away from 0)
            sol = solve_ivp(rhs, (t, T), [x, v], method="DOP853", rtol=rtol, atol=1e-15, events=events)
            if sol.status == 1:
                t = sol.t_events[0][0]
                x, v = sol.y_events[0][0][0], 0.0
            else:
                x, v, t = sol.y[0, -1], sol.y[1, -1], T
        out.append((x, v))
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1])
def test_stribeck_agrees_with_independent_solve_ivp(seed):
    torques = stick_slip_torques(seed, segments=12)
    ours = states(IntegratedJoint(P, STRIBECK), torques)
    ref = solve_ivp_solution(torques, STRIBECK)
    assert (ours[:, 1] == 0).any() and (np.abs(ours[:, 1]) > 0.5).any(), "must stick and slip fast"
    # R1 for two integrations (docs/tolerances.md); measured 1.3e-12 and 1.8e-12 for seeds 0 and 1
    assert np.max(np.abs(ours[:, 0] - ref[:, 0])) <= 1e-8


def test_stribeck_reference_converges_under_tightening_tolerances():
    runs = {rtol: run_episode(IntegratedJoint(P, STRIBECK, rtol=rtol, atol=rtol / 10), paper(), seed=0).x
            for rtol in (1e-10, 1e-12, 1e-13)}
    # docs/tolerances.md R2: measured 6.3e-12 between 1e-10 and 1e-12, 5.5e-13 between 1e-12 and 1e-13 (bounds
    # 1e-8 and 1e-10, margins 1,600 and 180): the error shrinks with the tolerance
    d_loose = np.max(np.abs(runs[1e-10] - runs[1e-12]))
    d_tight = np.max(np.abs(runs[1e-13] - runs[1e-12]))
    assert d_tight <= 1e-10 and d_loose <= 1e-8
    assert d_tight < d_loose


def test_reference_episode_counts_its_stops():
    j = IntegratedJoint(P, STRIBECK)
    run_episode(j, paper(), seed=0)
    # one solver call per moving stretch, ending at a stop or at the sample's end (its speed: `mjilc bench`)
    assert 0 < j.stats["stops"] < j.stats["solves"] < j.stats["evaluations"]


# --- stick, slip and breakaway ----------------------------------------------------------------------------------

@pytest.mark.parametrize("sign", [1, -1])
def test_breakaway_only_above_fs(sign):
    j = IntegratedJoint(P, STRIBECK)
    j.reset(0.3, 0.0)
    for _ in range(100):
        assert j.step(sign * 0.99 * STRIBECK.fs, T) == (0.3, 0.0)  # above f_c yet stuck: exactly at rest
    x, v = j.step(sign * 1.01 * STRIBECK.fs, 0.2)
    assert sign * (x - 0.3) > 0.01 and sign * v > 0.5  # broke away, and friction fell towards f_c


def test_stribeck_is_bistable_between_fc_and_fs():
    # u = 0.25 N m lies between f_c and f_s: fast motion is sustained (friction ~f_c + f_v v < u), slow motion
    # decays into sticking (friction ~f_s > u). Coulomb friction of level f_c would accelerate both.
    u = 0.25
    fast = IntegratedJoint(P, STRIBECK)
    fast.reset(0.0, 1.0)
    slow = IntegratedJoint(P, STRIBECK)
    slow.reset(0.0, 0.05)
    for _ in range(50):
        _, v_fast = fast.step(u, T)
        x_slow, v_slow = slow.step(u, T)
    assert v_fast > 1.0 and v_slow == 0.0
    assert 0 < x_slow < 1e-3  # the slow one stopped after a short way (3.1e-4 rad measured)


def test_asymmetric_breakaway_levels():
    j = IntegratedJoint(P, ASYM)
    for u in (0.99 * ASYM.fc_pos, -0.99 * ASYM.fc_neg, 0.2, 0.0):
        j.reset(0.1, 0.0)
        assert j.step(u, 1.0) == (0.1, 0.0)  # inside [-fc-, fc+]: stuck (0.2 N m exceeds fc- yet holds)
    for u, s in ((1.01 * ASYM.fc_pos, 1), (-1.01 * ASYM.fc_neg, -1), (-0.2, -1)):
        j.reset(0.1, 0.0)
        x, v = j.step(u, 1.0)
        assert s * (x - 0.1) > 0 and s * v > 0
    # in motion: J v' = u - fc+ - fv v moving positive; u = fc+ exactly holds a positive speed up to f_v
    j.reset(0.0, 1.0)
    _, v = j.step(ASYM.fc_pos + ASYM.fv * 1.0, 0.5)
    assert v == pytest.approx(1.0, abs=1e-12)


friction_models = st.one_of(
    st.builds(lambda fc, extra, vs, fv: Stribeck(fc, fc + extra, vs, fv),
              st.floats(0, 0.5), st.floats(0, 0.3), st.floats(0.01, 1.0), st.floats(0, 0.1)),
    st.builds(AsymmetricCoulomb, st.floats(0, 0.5), st.floats(0, 0.5), st.floats(0, 0.1)),
)


@settings(max_examples=30, deadline=None)
@given(friction_models, st.floats(-1, 1), st.lists(st.floats(0.001, 0.2), min_size=1, max_size=5))
def test_stuck_stays_stuck_inside_the_band(fr, frac, durations):
    u = frac * (fr.breakaway(1) if frac >= 0 else fr.breakaway(-1))
    j = IntegratedJoint(P, fr)
    j.reset(0.2, 0.0)
    for h in durations:
        assert j.step(u, h) == (0.2, 0.0)


@settings(max_examples=30, deadline=None)
@given(friction_models, st.floats(-3, 3), st.lists(st.floats(0.001, 0.3), min_size=1, max_size=8))
def test_kinetic_energy_never_increases_without_torque(fr, v0, durations):
    j = IntegratedJoint(P, fr)
    j.reset(0.0, v0)
    energy = 0.5 * P.J * v0 * v0
    for h in durations:
        _, v = j.step(0.0, h)
        new = 0.5 * P.J * v * v
        assert new <= energy * (1 + 1e-10) + 1e-300
        energy = new


def test_params_and_friction_attributes():
    j = IntegratedJoint(JointParams(J=0.02, fc=0.9, fv=0.5), STRIBECK)
    assert j.friction is STRIBECK and j.params == JointParams(J=0.02, fc=0.2, fv=0.01)  # friction replaces fc, fv
    assert IntegratedJoint(P, ASYM).params == JointParams(J=P.J, fc=0.2, fv=0.01)  # the symmetric part
    assert AnalyticJoint(P).friction == Coulomb(0.2, 0.01) and IntegratedJoint(P).friction == Coulomb(0.2, 0.01)
    assert isinstance(analytic_plant(P), AnalyticJoint) and isinstance(analytic_plant(P, Coulomb(0.3, 0.0)), AnalyticJoint)
    assert analytic_plant(P, Coulomb(0.3, 0.0)).params.fc == 0.3
    assert isinstance(analytic_plant(P, STRIBECK), IntegratedJoint)


def test_bad_step_arguments():
    j = IntegratedJoint(P, STRIBECK)
    with pytest.raises(ConfigError, match="torque must be finite"):
        j.step(math.nan, T)
    with pytest.raises(ConfigError, match="duration must be finite and > 0"):
        j.step(0.1, 0.0)
    with pytest.raises(ConfigError, match="rtol must be in"):
        IntegratedJoint(P, STRIBECK, rtol=0.1)


# --- MuJoCo ------------------------------------------------------------------------------------------------------

def test_mujoco_default_path_unchanged():
    # friction=None and an explicit Coulomb of the same values run the same C loop: identical to the bit
    a = states(MujocoJoint(P, DT), stick_slip_torques(0)[:100])
    b = states(MujocoJoint(P, DT, friction=Coulomb(0.2, 0.01)), stick_slip_torques(0)[:100])
    assert np.array_equal(a, b)
    assert MujocoJoint(P).describe()["friction"] == {"kind": "coulomb", "fc": 0.2, "fv": 0.01}


def test_mujoco_per_substep_path_matches_c_loop_bit_for_bit():
    # Stribeck with fs = fc sets frictionloss to exactly f_c before each mj_step(m, d, 1): the Python loop
    # must reproduce mj_step(m, d, nstep) exactly
    a = states(MujocoJoint(P, DT), stick_slip_torques(1)[:100])
    b = states(MujocoJoint(P, DT, friction=Stribeck(0.2, 0.2, 0.1, 0.01)), stick_slip_torques(1)[:100])
    assert np.array_equal(a, b)


def test_mujoco_stribeck_breakaway_and_friction_torque():
    j = MujocoJoint(P, DT, friction=STRIBECK)
    x, _ = states(j, np.full(100, 0.99 * STRIBECK.fs))[-1]
    # stuck above f_c: MuJoCo's stiff friction constraint gives way ~3e-7 rad once, then holds (no creep)
    assert abs(x) <= 1e-5
    assert j.friction_torque == pytest.approx(-0.99 * STRIBECK.fs, abs=1e-6)  # balances the torque
    x, v = states(j, np.full(20, 1.01 * STRIBECK.fs))[-1]
    assert x > 0.01 and v > 0.5
    j.reset(0.0, 2.0)
    j.step(0.0, T)
    assert j.friction_torque == pytest.approx(-STRIBECK.fc, abs=1e-6)  # at speed: the Coulomb level


def test_mujoco_asymmetric_levels_and_friction_torque():
    j = MujocoJoint(P, DT, friction=ASYM)
    assert j.model.dof_frictionloss[0] == pytest.approx(0.2)  # the symmetric part; the offset is qfrc_applied
    for u in (0.99 * ASYM.fc_pos, 0.2, -0.99 * ASYM.fc_neg):
        x, _ = states(j, np.full(50, u))[-1]
        assert abs(x) <= 1e-5  # stuck inside [-fc-, fc+] (as for Coulomb, a ~2e-7 rad give)
    x, v = states(j, np.full(50, -0.2))[-1]
    assert x < -0.01 and v < 0
    assert j.friction_torque == pytest.approx(ASYM.fc_neg, abs=1e-6)  # moving negative: +fc-
    j.reset(0.0, 1.0)
    j.step(0.0, T)
    assert j.friction_torque == pytest.approx(-ASYM.fc_pos, abs=1e-6)


@pytest.mark.parametrize("fr", [STRIBECK, ASYM], ids=["stribeck", "asymmetric"])
def test_mujoco_against_reference_open_loop(fr):
    gap, sa, _ = plant_gap(IntegratedJoint(P, fr), MujocoJoint(P, DT, friction=fr), stick_slip_torques(0), T)
    # ~40 events, each resolved within ~dt at the joint's speed (Stribeck: the friction level also lags one
    # substep); measured 1.4 dt vmax (Stribeck), 0.5 dt vmax (asymmetric); 5 dt vmax (docs/tolerances.md M3)
    assert gap <= 5 * DT * np.max(np.abs(sa[:, 1]))


@pytest.mark.parametrize("fr", [STRIBECK, ASYM], ids=["stribeck", "asymmetric"])
def test_mujoco_against_reference_closed_loop(fr):
    g1 = closed_loop_gap(P, DT, 2.5e-5, 0, friction=fr)
    # as for Coulomb: measured 0.77 dt with the paper's noise for both; bound 1 dt (docs/tolerances.md M1)
    assert g1 <= 1e-4
    g2 = closed_loop_gap(P, DT / 2, 2.5e-5, 0, friction=fr)
    # first order in the timestep (measured p = 0.998 for seed 0; other seeds 0.64-1.0 for Stribeck, where a
    # near-threshold stick decision under noise can dominate the max gap)
    assert 0.8 <= math.log2(g1 / g2) <= 1.2


def test_mujoco_stribeck_closed_loop_seeds_and_no_noise():
    for seed in (1, 2):
        assert closed_loop_gap(P, DT, 2.5e-5, seed, friction=STRIBECK) <= 1e-4  # measured 0.69-0.70 dt
    g1 = closed_loop_gap(P, DT, 0.0, friction=STRIBECK)
    g2 = closed_loop_gap(P, DT / 2, 0.0, friction=STRIBECK)
    assert g1 <= 0.5 * DT  # measured 0.16 dt without noise (Coulomb: 0.13 dt)
    assert 0.9 <= math.log2(g1 / g2) <= 1.1  # measured 0.998


def test_crosscheck_defaults_are_the_test_models():
    for ours, theirs in ((default_stribeck(P), STRIBECK), (default_asymmetric(P), ASYM)):
        a, b = ours.describe(), theirs.describe()
        assert a.pop("kind") == b.pop("kind")
        assert a == pytest.approx(b, rel=1e-15)  # 1.5 x 0.2 is 0.3 + 1 ulp
