"""The servo's engines (mjilc.servo.bam, mjilc.servo.plants): BAM's own replay table reproduced, the vectorised
engine against the plant stepped one sample at a time, and closed forms on all three engines (the pendulum's
energy with the torque off and no friction; a stalled servo's holding torque)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from mjilc.errors import ConfigError
from mjilc.servo.bam import LogBatch, coefficient_matrix, mae, rollout
from mjilc.servo.logs import data_dir, load_logs, read_log
from mjilc.servo.model import ERROR_GAIN, GRAVITY, MAX_CURRENT, MODELS, Bench, read_params
from mjilc.servo.plants import BamServo, MujocoServo, ReferenceServo, make_plant, simulate_log

DATA = data_dir()
ANCHOR = Path(__file__).parent / "data" / "bam_replay_mae.csv"
NAMES = sorted(p.name for p in (DATA / "processed").glob("*.json"))
DT = 0.005


def bam(model: str):
    return read_params(DATA / "bam-params" / f"{model}.json")


@pytest.fixture(scope="module")
def batch() -> LogBatch:
    return LogBatch.of(load_logs([DATA / "processed" / n for n in NAMES]))


def test_the_bam_engine_reproduces_bams_replay_table(batch):
    # tests/data/bam_replay_mae.csv: `python -m bam.mae` of BAM 1.0.2, one log at a time (docs/servo.md, The
    # anchor). The same discretisation in the same double arithmetic: measured 5e-15 relative; 0.5 % is the bound
    # the servo is held to (an engine that differs in any step - the duty's window, the stop-torque clip, the
    # q update with the new v - misses it by far more: docs/servo.md lists the bam-reference gap, 1-13 mrad)
    rows = list(csv.DictReader(ANCHOR.open()))
    assert [r["log"] for r in rows] == list(batch.names)
    maes = mae(rollout([bam(m) for m in MODELS], batch), batch)  # (6, 12), one call
    for i, m in enumerate(MODELS):
        want = np.array([float(r[f"{m}_rad"]) for r in rows])
        np.testing.assert_allclose(maes[i], want, rtol=5e-3, atol=0, err_msg=m)


def test_the_anchor_is_bams_published_table():
    # the CSV regenerated here agrees with the table BAM's data README publishes (rounded to 0.1 mrad)
    published_m1 = [57.8, 40.3, 26.8, 92.0, 61.3, 34.6, 103.1, 126.0, 51.4, 112.8, 123.1, 61.2]
    published_m6 = [30.4, 26.2, 16.3, 67.5, 38.8, 28.3, 76.5, 102.8, 53.9, 88.4, 86.4, 64.7]
    rows = list(csv.DictReader(ANCHOR.open()))
    np.testing.assert_allclose([1e3 * float(r["m1_rad"]) for r in rows], published_m1, atol=0.05 + 1e-9)
    np.testing.assert_allclose([1e3 * float(r["m6_rad"]) for r in rows], published_m6, atol=0.05 + 1e-9)


def test_the_vectorised_engine_equals_one_set_and_one_log_at_a_time(batch):
    sets = [bam("m1"), bam("m4"), bam("m6")]
    q = rollout(sets, batch)
    assert q.shape == (3, 12, batch.N)
    one = rollout(sets[1], LogBatch.of([read_log(DATA / "processed" / NAMES[7])]))
    np.testing.assert_allclose(q[1, 7, : one.shape[-1]], one[0, 0], rtol=0, atol=1e-12)
    # and the plant stepped one sample at a time from Python (the same formulas on floats)
    log = read_log(DATA / "processed" / NAMES[10])
    q_plant = simulate_log(BamServo(sets[2], Bench.of(log)), log)
    np.testing.assert_allclose(q_plant, q[2, 10, : log.N], rtol=0, atol=1e-9)


def test_coefficient_arrays_pass_through_for_perturbed_sets(batch):
    c = coefficient_matrix([bam("m1")])
    c2 = np.repeat(c, 4, axis=0)
    c2[1:, 0] *= [0.9, 1.0, 1.1]  # kt perturbed
    q = rollout(c2, batch)
    np.testing.assert_array_equal(q[0], q[2])
    assert not np.allclose(q[1], q[0]) and not np.allclose(q[3], q[0])
    with pytest.raises(ConfigError, match=r"shape \(P, 17\)"):
        rollout(np.zeros((2, 3)), batch)


def _frictionless(model="m1", **changes):
    return bam(model).with_values(**{"friction_base": 0.0, "friction_viscous": 0.0, **changes})


BENCH = Bench(mass=0.49, length=0.1, kp=100, vin=7.4)


def _energy(p, bench, q, v):
    inertia = bench.inertia(p.armature)
    return 0.5 * inertia * v * v + bench.mass * GRAVITY * bench.length * (1 - np.cos(q + p.q_offset))


def _swing(plant, q0, steps):
    plant.reset(q0, 0.0)
    return np.array([plant.step(0.0, DT, torque_enable=False) for _ in range(steps)])


def test_torque_off_without_friction_the_reference_conserves_the_pendulums_energy():
    p = _frictionless()
    x = _swing(ReferenceServo(p, BENCH), 1.0, 400)
    e = _energy(p, BENCH, x[:, 0], x[:, 1]) / _energy(p, BENCH, 1.0, 0.0)
    assert x[:, 0].min() < -0.9  # it swings through the bottom to the other side
    # rtol 1e-10 per 5 ms interval over 400 intervals: a drift below 400 * 1e-10 = 4e-8
    assert np.max(np.abs(e - 1)) <= 4e-8


@pytest.mark.parametrize("h", [2.5e-4, 1e-4])
def test_torque_off_without_friction_mujoco_keeps_the_energy_to_first_order(h):
    # the torque-off actuator must not brake (ctrl = 0 would: k_t^2 v / R of back-EMF, 7 % energy per swing).
    # MuJoCo's semi-implicit Euler is symplectic: the energy oscillates by O(omega h) relative without drifting;
    # omega = sqrt(m g l / I) = 8.5 rad/s, so the bound omega * h (2.1e-3 at h = 2.5e-4, measured 0.94e-3)
    p = _frictionless()
    x = _swing(MujocoServo(p, BENCH, timestep=h), 1.0, 400)
    e = _energy(p, BENCH, x[:, 0], x[:, 1]) / _energy(p, BENCH, 1.0, 0.0)
    omega = math.sqrt(BENCH.mass * GRAVITY * BENCH.length / BENCH.inertia(p.armature))
    assert np.max(np.abs(e - 1)) <= omega * h


def test_torque_off_without_friction_bams_step_loses_energy_at_its_closed_form_rate():
    # linearised about the bottom, BAM's step (v += a dt; q += v dt + a dt^2 / 2 with the new v) is the map
    # [[1 - 1.5 w^2 dt^2, dt], [-w^2 dt, 1]] of determinant 1 - w^2 dt^2 / 2: the energy decays as
    # (1 - w^2 dt^2 / 2)^n, w^2 = m g l cos(0) / I. The fitted rate of log E over 400 steps (6 swings) matches
    # it to 1 % (the energy's oscillation within a swing leaks into the fit: measured 0.2 %)
    p = _frictionless()
    q_eq = -p.q_offset
    x = _swing(BamServo(p, BENCH), q_eq + 1e-3, 400)
    e = _energy(p, BENCH, x[:, 0], x[:, 1])
    w2 = BENCH.mass * GRAVITY * BENCH.length / BENCH.inertia(p.armature)
    rate = np.polyfit(np.arange(1, 401), np.log(e), 1)[0]
    assert rate == pytest.approx(math.log(1 - 0.5 * w2 * DT**2), rel=0.01)


def _run(plant, q0, goal, steps):
    plant.reset(q0, 0.0)
    for _ in range(steps):
        q, v = plant.step(goal, DT)
    return q, v


ENGINES = ("bam", "mujoco", "reference")


@pytest.mark.parametrize("engine", ENGINES)
def test_a_stalled_servo_holds_where_the_p_law_balances_gravity(engine):
    # the firmware's P law inside the current window: k_t vin kp g (goal - q) / R = m g l sin(q + q_offset);
    # no Coulomb friction, so the equilibrium is unique; back-EMF damps the approach (k_t^2 / R = 0.037 N m s/rad,
    # decay rate 2.8 /s: after 8 s the residue is e^-22 of 0.7 rad, below 1e-7 rad)
    p = _frictionless()
    goal = 1.0
    gain = p.kt * BENCH.vin * BENCH.kp * ERROR_GAIN / p.R
    mgl = BENCH.mass * GRAVITY * BENCH.length
    q_star = brentq(lambda q: gain * (goal - q) - mgl * math.sin(q + p.q_offset), -1.0, goal)
    assert BENCH.kp * ERROR_GAIN * (goal - q_star) < p.R * MAX_CURRENT / BENCH.vin  # inside the window
    q, v = _run(make_plant(engine, p, BENCH), 0.0, goal, 1600)
    assert q == pytest.approx(q_star, abs=1e-7) and abs(v) < 1e-6


@pytest.mark.parametrize("engine", ENGINES)
def test_a_servo_stalled_at_its_current_limit_holds_kt_times_1_75_A(engine):
    # a load heavier than the servo: m g l = 0.98 N m > k_t * 1.75 A = 0.68 N m. With the goal far above, the
    # firmware's window holds i = 1.75 A, so the servo stalls where m g l sin(q + q_offset) = k_t * 1.75 A.
    # In the window the current does not depend on v (no back-EMF damping): f_v = 0.05 N m s/rad damps it
    # (decay 2.1 /s: e^-17 of 0.7 rad after 8 s, below 1e-6 rad), and viscous friction is 0 at rest
    p = _frictionless(friction_viscous=0.05)
    heavy = Bench(mass=1.0, length=0.1, kp=800, vin=7.4)
    mgl = heavy.mass * GRAVITY * heavy.length
    q_star = math.asin(p.kt * MAX_CURRENT / mgl) - p.q_offset
    q, v = _run(make_plant(engine, p, heavy), 0.0, 2.5, 1600)
    assert q == pytest.approx(q_star, abs=1e-6) and abs(v) < 1e-5


@pytest.mark.parametrize("engine", ("bam", "reference"))
def test_a_servo_held_by_coulomb_friction_does_not_move(engine):
    # |tau_m + tau_e| <= tau_f at rest: stiction holds the joint exactly (BAM's stop-torque clip; the
    # reference's stuck phase), whatever the goal inside that band
    p = bam("m1").with_values(friction_base=0.3)
    q0 = 0.2
    tau_e = -BENCH.mass * GRAVITY * BENCH.length * math.sin(q0 + p.q_offset)  # -0.11 N m
    plant = make_plant(engine, p, BENCH)
    plant.reset(q0, 0.0)
    for goal in (0.2, 0.5, -0.1):
        tau_m = p.kt * BENCH.vin * BENCH.kp * ERROR_GAIN * (goal - q0) / p.R
        assert abs(tau_m + tau_e) < 0.3
        for _ in range(50):
            q, v = plant.step(goal, DT)
        assert q == q0 and v == 0.0


def test_mujoco_needs_a_timestep_dividing_the_step_and_plants_refuse_bad_inputs():
    plant = MujocoServo(bam("m2"), BENCH, timestep=3e-4)
    plant.reset(0.0, 0.0)
    with pytest.raises(ConfigError, match="does not divide the step duration"):
        plant.step(0.1, DT)
    with pytest.raises(ConfigError, match="goal must be finite"):
        BamServo(bam("m1"), BENCH).step(float("nan"), DT)
    with pytest.raises(ConfigError, match="reset needs a finite state"):
        ReferenceServo(bam("m1"), BENCH).reset(0.0, float("inf"))
    with pytest.raises(ConfigError, match="engine must be one of"):
        make_plant("ode", bam("m1"), BENCH)


def test_a_plants_state_round_trips():
    plant = MujocoServo(bam("m5"), BENCH)
    plant.reset(0.1, 0.0)
    plant.step(0.6, DT)
    s = plant.state()
    a = plant.step(0.6, DT)
    plant.set_state(s)
    assert plant.step(0.6, DT) == a and plant.n_joints == 1
