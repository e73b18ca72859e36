"""Friction that drifts (mjilc.plants.drift) and learners that track it (FrictionLearner's W2_scale).

Closed forms first: the heat of a constant-velocity segment and the thermal ODE's exponential; then an independent
sum of the friction work of a closed-loop trial; the schedule reproducing its values on both plants; the two
limits of the tracking estimator (W2 -> inf: the frozen estimate, W2 = 0: each trial's own); bad input."""

import math

import numpy as np
import pytest

from mjilc import ConfigError, friction as fr
from mjilc.learning.approach import Approach, FrictionLearner
from mjilc.cli import main
from mjilc.io.config import build
from mjilc.plants.drift import DriftingPlant, ScheduleDrift, ThermalDrift
from mjilc.learning.driver import Learner, drive
from mjilc.model.joint import JointParams
from mjilc.plants import Coulomb, LuGre, MujocoJoint, Stribeck, analytic_plant
from mjilc.control.reference import paper

J, FC, FV = 0.0094, 0.2, 0.01
BUILDS = {
    "analytic": lambda f: analytic_plant(JointParams(), f),
    "mujoco": lambda f: MujocoJoint(JointParams(), friction=f),
}


def _slide(plant_kind: str, law, v0=0.5, steps=200, h=0.01):
    """Hold u = f_c + f_v v0 on a joint moving at v0: it keeps v0 exactly (the net torque is zero)."""
    p = DriftingPlant(BUILDS[plant_kind], Coulomb(FC, FV), law)
    p.begin_trial(0)
    p.reset(0.0, v0)
    for _ in range(steps):
        x, v = p.step(FC + FV * v0, h)
    return p, v


@pytest.mark.parametrize("plant_kind", ["analytic", "mujoco"])
def test_heat_of_a_constant_velocity_segment_is_the_friction_work(plant_kind):
    p, v = _slide(plant_kind, ThermalDrift(R=math.inf), v0=0.5, steps=200, h=0.01)
    assert v == pytest.approx(0.5, abs=1e-12)  # the sliding joint keeps its speed (both plants, measured 0)
    heat = p.records()[0]["heat"]
    # (f_c + f_v v) v t = (0.2 + 0.005) 0.5 2 = 0.205 J; 200 summed steps: measured 2e-14 J (MuJoCo), 3e-16 exact
    assert heat == pytest.approx((FC + FV * 0.5) * 0.5 * 2.0, abs=1e-12)
    # no cooling (R = inf): Theta rises by heat / C; 200 additions at ulp(20) ~ 4e-15 each: measured 3e-13
    assert p.temperature - 20.0 == pytest.approx(heat / 1.0, abs=1e-11)


def test_thermal_ode_is_the_exponential_with_constant_power():
    law = ThermalDrift(C=0.7, R=50.0, theta_amb=15.0)
    p, _ = _slide("analytic", law, v0=0.5, steps=300, h=0.01)
    P = (FC + FV * 0.5) * 0.5  # [W], constant
    t = 3.0
    inf = 15.0 + 50.0 * P
    expected = inf + (15.0 - inf) * math.exp(-t / (50.0 * 0.7))
    # the per-step exponentials compose exactly; 300 steps of rounding at ~1e-15 each
    assert p.temperature == pytest.approx(expected, abs=1e-11)
    # and the rest between trials is the decay towards ambient, e^{-rest/(R C)}
    assert law.cool(expected, 10.0) == pytest.approx(15.0 + (expected - 15.0) * math.exp(-10.0 / 35.0), rel=1e-15)


def test_heat_of_a_closed_loop_trial_equals_an_independent_sum_of_friction_work():
    p = DriftingPlant(BUILDS["analytic"], Coulomb(FC, FV), ThermalDrift(R=math.inf))
    L = Learner("conventional", plant=p, reference=paper())
    drive([L], 1)
    ep = L.episodes[0]
    x, v = np.append(ep.x, p.position), np.append(ep.velocity, p.velocity)
    work = FC * np.abs(np.diff(x)).sum() + FV * 0.01 * np.sum(0.5 * (v[1:] ** 2 + v[:-1] ** 2))
    # f_c x distance + f_v int v^2: the sum counts |dx| per step (short by a reversal inside a step) and takes
    # the trapezoid rule for int v^2 (O(T^2)); measured 2.8e-4 relative on this trial
    assert p.records()[0]["heat"] == pytest.approx(work, rel=1e-3)
    assert p.records()[0]["heat"] > 4 * FC  # at least f_c times the 4 rad the reference travels


@pytest.mark.parametrize("plant_kind", ["analytic", "mujoco"])
def test_schedule_reproduces_its_values(plant_kind):
    fc, fv = (0.2, 0.15, 0.1), (0.01, 0.02)
    p = DriftingPlant(BUILDS[plant_kind], Coulomb(FC, FV), ScheduleDrift(fc=fc, fv=fv))
    L = Learner("parametric", plant=p, reference=paper(duration=1.0))
    drive([L], 5)
    recs = p.records()
    assert [r["fc"] for r in recs] == [0.2, 0.15, 0.1, 0.1, 0.1]  # the last value held
    assert [r["fv"] for r in recs] == [0.01, 0.02, 0.02, 0.02, 0.02]
    assert (p.params.fc, p.params.fv) == (0.1, 0.02)
    if plant_kind == "mujoco":  # the MuJoCo model really carries the level: frictionloss and damping
        assert p.inner.model.dof_frictionloss[0] == 0.1 and p.inner.model.dof_damping[0] == 0.02


def test_stribeck_keeps_its_shape_and_a_ramp_is_linear():
    p = DriftingPlant(BUILDS["analytic"], Stribeck(0.2, 0.3, 0.1, 0.01), ScheduleDrift.ramp(fc=(0.2, 0.1), trials=3))
    for k in range(4):
        p.begin_trial(k)
    assert [r["fc"] for r in p.records()] == [0.2, pytest.approx(0.15), 0.1, 0.1]
    assert p.friction.fs == pytest.approx(0.15) and p.friction.vs == 0.1  # f_s / f_c kept


class SerialJoint(type(analytic_plant())):
    """The plain plant stepped, like every wrapper, through its own `step` (it overrides it, so it offers no fast
    stepper: `Plant.lockstep()` is None)."""

    def step(self, torque, duration):
        return super().step(torque, duration)


def test_a_constant_schedule_is_the_plain_plant_bit_for_bit():
    # both run through their own step (the serial stepper): the same operations on the same numbers
    ref = paper(duration=2.0)
    plain = Learner("combined", plant=SerialJoint(), reference=ref)
    drifting = Learner("combined", plant=DriftingPlant(BUILDS["analytic"], Coulomb(), ScheduleDrift()), reference=ref)
    drive([plain, drifting], 4)
    assert plain.norms == drifting.norms


def _schedule_plant():
    return DriftingPlant(BUILDS["analytic"], Coulomb(), ScheduleDrift.ramp(fc=(0.2, 0.12), trials=6))


def test_tracking_with_W2_to_infinity_is_the_frozen_estimate():
    ref = paper(duration=2.0)
    frozen = Learner(Approach("parametric", estimations=1), plant=_schedule_plant(), reference=ref)
    tracking = Learner(Approach("parametric", estimations=100, W2_scale=1e12), plant=_schedule_plant(), reference=ref)
    drive([frozen, tracking], 6)
    th0 = frozen.estimates[0]
    assert len(tracking.estimates) == 6
    # each later estimate moves by O(trace G / W2) = O(1e-12) relative (eq. 19 with W2 = 1e12 trace(G)/p)
    for th in tracking.estimates:
        np.testing.assert_allclose(th, th0, rtol=1e-9)
    np.testing.assert_allclose(tracking.norms, frozen.norms, rtol=1e-8)  # the same u_fric up to that


def test_tracking_with_W2_zero_is_each_trials_own_estimate():
    ref = paper(duration=2.0)
    learner = FrictionLearner(estimations=100, W2_scale=0.0, basis=fr.CoulombViscousBasis())
    L = Learner(Approach(name="track", friction=learner), plant=_schedule_plant(), reference=ref)
    drive([L], 5)
    for ep, th in zip(L.episodes, L.estimates):
        Phi = fr.CoulombViscousBasis().regressors(fr.estimate_velocity(ep.y, ep.T, window=0.4))
        own, *_ = np.linalg.lstsq(Phi, ep.u_p, rcond=None)  # independent: plain least squares of this trial
        np.testing.assert_allclose(th, own, rtol=1e-9)  # Cholesky of the normal equations vs QR: ~cond(G) eps


def test_tracking_with_W2_zero_follows_the_schedule():
    learner = FrictionLearner(estimations=100, W2_scale=0.0)  # the Coulomb basis
    L = Learner(Approach(name="track", friction=learner), plant=_schedule_plant(), reference=paper(duration=2.0))
    drive([L], 6)
    # f_c of each trial's own estimate against the true level of that trial: measured within 0.0074 N m with the
    # paper's noise (0.2 -> 0.12 over 6 trials); the bound leaves 2x for another noise draw
    for rec, th in zip(L.plant.records(), L.estimates):
        assert abs(th[0] - rec["fc"]) < 0.015


def test_W2_scale_is_the_trace_of_the_normal_matrix_per_parameter():
    Phi = np.column_stack([np.ones(10), np.arange(10.0)])
    learner = FrictionLearner(W2_scale=2.0, V=3.0)
    assert learner.W2_of(Phi, first=True) == 0.0
    assert learner.W2_of(Phi, first=False) == pytest.approx(2.0 * 3.0 * (10 + 285) / 2)


@pytest.mark.parametrize("law, needle", [
    (lambda: ThermalDrift(alpha_c=-0.1), "drift.alpha_c = -0.1 1/K is outside the drift law's range"),
    (lambda: ThermalDrift(C=0.0), "drift.C = 0.0 J/K is outside the drift law's range"),
    (lambda: ThermalDrift(R=-1.0), "drift.R = -1.0 K/W is outside"),
    (lambda: ThermalDrift(rest=-1.0), "drift.rest = -1.0 s is outside"),
    (lambda: ScheduleDrift(fc=(0.2, -0.1)), "drift.fc[1] = -0.1 N m is outside the drift law's range"),
    (lambda: DriftingPlant(BUILDS["analytic"], LuGre(), ThermalDrift()), "needs coulomb or stribeck"),
    (lambda: FrictionLearner(W2=1.0, W2_scale=1.0), "not both"),
    (lambda: FrictionLearner(W2_scale=-1.0), "W2_scale must be >= 0"),
])
def test_bad_drift_parameters_are_one_line_errors(law, needle):
    with pytest.raises(ConfigError, match=None) as info:
        law()
    assert needle in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("drift, needle", [
    ('kind = "thermal"\nalpha_v = -1.0', "plant.drift.alpha_v = -1.0 1/K is outside the drift law's range"),
    ('kind = "schedule"\nC = 1.0', "plant.drift.C is not used by drift kind 'schedule'"),
    ('kind = "schedule"\nfc = [0.2]\nfc_end = 0.1', "both given"),
    ('kind = "warm"', "plant.drift.kind = \"warm\" must be one of none, schedule, thermal"),
])
def test_bad_drift_table_is_one_line_exit_2(tmp_path, capsys, drift, needle):
    f = tmp_path / "bad.toml"
    f.write_text(f'[plant]\nkind = "analytic"\n[plant.drift]\n{drift}\n')
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_drift_needs_coulomb_or_stribeck_plant_friction():
    with pytest.raises(ConfigError, match='plant.drift needs plant.friction = "coulomb" or "stribeck"'):
        build({"plant": {"friction": "lugre", "drift": {"kind": "thermal"}}})


def test_drift_table_builds_the_law():
    exp = build({"experiment": {"iterations": 11}, "plant": {"fc": 0.3, "drift": {"kind": "schedule", "fc_end": 0.2}}})
    assert exp.drift.fc == pytest.approx(tuple(np.linspace(0.3, 0.2, 11)))
    assert exp.drift.fv == ()
    exp = build({"plant": {"drift": {"kind": "thermal", "alpha_c": 0.01}}})
    assert exp.drift == ThermalDrift(alpha_c=0.01)
    assert build({}).drift is None


def test_reversal_windows_of_the_paper_reference():
    from types import SimpleNamespace

    from mjilc.experiments.living import reversal_crossings, reversal_mask, reversal_share

    ref = paper()
    # r' = (A pi/P) sin(2 pi t/P) changes sign at t = 1, 2, 3 s (P = 2 s, 4 s long); the sample there is ~1e-16
    np.testing.assert_allclose(reversal_crossings(ref), [1.0, 2.0, 3.0], atol=1e-12)
    mask = reversal_mask(ref, 0.1)
    assert mask.sum() == 3 * 21  # 10 samples either side of each crossing and the crossing's own (T = 0.01 s)
    ep = SimpleNamespace(r=ref.r, x=ref.r - 0.01)  # the same error everywhere: the share is the window's fraction
    assert reversal_share(ep, mask) == pytest.approx(mask.mean(), rel=1e-12)
    ep = SimpleNamespace(r=ref.r, x=ref.r - 0.01 * mask)  # all error inside the windows
    assert reversal_share(ep, mask) == 1.0


def test_stribeck_drift_on_mujoco_carries_the_level_into_the_model():
    p = DriftingPlant(BUILDS["mujoco"], Stribeck(0.2, 0.3, 0.1, 0.01), ScheduleDrift(fc=(0.2, 0.1)))
    L = Learner("conventional", plant=p, reference=paper(duration=1.0))
    drive([L], 2)
    assert p.inner.friction == Stribeck(0.1, 0.15, 0.1, 0.01)  # f_s / f_c kept
    assert p.inner.model.dof_damping[0] == 0.01


def test_run_writes_each_approachs_drift_per_trial(tmp_path):
    import csv
    import json

    f = tmp_path / "d.toml"
    f.write_text('[experiment]\niterations = 3\n[plant]\nkind = "analytic"\n[plant.drift]\nkind = "thermal"\n'
                 '[reference]\nduration = 1.0\n[[approach]]\nkind = "conventional"\n[[approach]]\nkind = "parametric"\n'
                 'estimations = 3\nW2_scale = 1.0\n[outputs]\nfigures = false\nrerun = false\n')
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    rows = list(csv.DictReader(open(tmp_path / "o" / "drift.csv")))
    assert [(r["approach"], r["trial"]) for r in rows] == [(a, str(k)) for a in ("conventional", "parametric-3")
                                                          for k in range(3)]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    per_trial = summary["plant_drift"]["per_trial"]["analytic"]
    assert summary["plant_drift"]["law"] == ThermalDrift().describe()
    for name, recs in per_trial.items():
        assert recs[0]["fc"] == 0.2 and recs[2]["fc"] < recs[1]["fc"] < 0.2  # warming: f_c falls every trial
        assert [float(r["temperature_end"]) for r in rows if r["approach"] == name] == \
            [r["temperature_end"] for r in recs]  # the CSV and the summary hold the same floats (repr)
    assert len(summary["results"]["analytic"]["parametric-3"]["fc_per_estimation"]) == 3


def test_drift_is_for_the_single_joint():
    with pytest.raises(ConfigError, match="plant.drift is for the single joint"):
        build({"plant": {"robot": "two_link", "drift": {"kind": "thermal"}}})
