"""The servo model (mjilc.servo.model): parameter files and their validation, the firmware's duty and holding
torque, the friction budgets M1-M6 against their written formulas, the plants' float arithmetic against the
numpy functions."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from mjilc.cli import main
from mjilc.errors import ConfigError
from mjilc.servo.logs import data_dir
from mjilc.servo.model import (ERROR_GAIN, MAX_CURRENT, MODEL_PARAMETERS, MODELS, Bench, ServoParams,
                               firmware_duty, friction_budget, gravity_torque, motor_torque, params_toml,
                               read_params)
from mjilc.servo.plants import ReferenceServo

PARAMS = data_dir() / "bam-params"
BENCH = Bench(mass=0.49, length=0.1, kp=400, vin=7.4)


def bam(model: str) -> ServoParams:
    return read_params(PARAMS / f"{model}.json")


def test_the_error_gain_is_counts_per_rad_over_kp_divisor_times_pwm_limit():
    assert ERROR_GAIN == pytest.approx((4096 / (2 * math.pi)) / (256 * 885), rel=1e-15)


@pytest.mark.parametrize("model", MODELS)
def test_bam_files_read_with_exactly_their_models_parameters(model):
    p = bam(model)
    raw = json.loads((PARAMS / f"{model}.json").read_text())
    assert p.model == model and p.values() == {k: raw[k] for k in MODEL_PARAMETERS[model]}
    assert set(raw) == set(MODEL_PARAMETERS[model]) | {"model", "actuator"}


@pytest.mark.parametrize("model", MODELS)
def test_our_toml_round_trips_and_is_told_apart_by_content(tmp_path, model):
    p = bam(model)
    path = tmp_path / "fitted.json"  # the suffix says json; the content is TOML
    path.write_text(params_toml(p, fit={"logs": 12, "method": 'least "squares"\\', "mae_mrad": 51.7}))
    q = read_params(path)
    assert q.model == model and q.values() == p.values()  # repr() of a float round-trips exactly
    assert "[values]" in path.read_text() and "# [N m/A]" in path.read_text()
    assert tomllib.loads(path.read_text())["fit"] == {"logs": 12, "method": 'least "squares"\\', "mae_mrad": 51.7}


BAD_PARAMS = [
    ('{"model": "m7", "actuator": "xl330"}', "model must be one of"),
    ('{"model": "m1", "actuator": "mx106", "kt": 1}', "actuator 'mx106' is not modelled"),
    ('{"model": "m1", "actuator": "xl330", "kt": 0.4, "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": 0.01}', "m1 needs friction_viscous"),
    ('{"model": "m1", "actuator": "xl330", "kt": -0.4, "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": 0.01, "friction_viscous": 0.0}', "kt must be > 0"),
    ('{"model": "m1", "actuator": "xl330", "kt": 0.4, "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": -0.01, "friction_viscous": 0.0}', "friction_base must be >= 0"),
    ('{"model": "m1", "actuator": "xl330", "kt": 0.4, "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": 0.01, "friction_viscous": 0.0, "alpha": 2}', "alpha is not a parameter of m1"),
    ('{"model": "m1", "actuator": "xl330", "kt": 0.4, "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": 0.01, "friction_viscous": 0.0, "ktt": 2}', "unknown parameter 'ktt'"),
    ('{"model": "m1", "actuator": "xl330", "kt": "0.4", "R": 4, "armature": 0.002, "q_offset": 0, '
     '"friction_base": 0.01, "friction_viscous": 0.0}', "kt must be a number"),
    ('{"model": "m1",', "not valid JSON"),
    ('model = "m1"\n', "the [values] table is missing"),
    ('model = "m1"\nvalues = 3\nextra = 1\n', "unknown key 'extra'"),
    ('model = \n', "neither a BAM JSON object nor valid TOML"),
]


@pytest.mark.parametrize("text,message", BAD_PARAMS, ids=[m for _, m in BAD_PARAMS])
def test_a_bad_parameter_file_is_one_line_naming_it(tmp_path, text, message):
    path = tmp_path / "p.json"
    path.write_text(text)
    with pytest.raises(ConfigError) as exc:
        read_params(path)
    assert message in str(exc.value) and str(path) in str(exc.value) and "\n" not in str(exc.value)


def test_the_cli_refuses_a_bad_parameter_file_with_exit_2(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text('model = "m2"\n[values]\nkt = 0.4\n')
    log = data_dir() / "processed" / "2026-01-15_10h28m10.json"
    assert main(["replay", str(path), str(log), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "m2 needs R" in err and str(path) in err
    assert main(["replay", str(tmp_path / "missing.json"), str(log), "--out", str(tmp_path / "o")]) == 2
    assert "no such parameter file" in capsys.readouterr().err


def test_the_duty_is_the_p_law_inside_the_current_window_then_clipped_to_one():
    p = bam("m1")
    kt, R, vin, kp = p.kt, p.R, BENCH.vin, BENCH.kp
    small = 0.05  # [rad]: kp g e = 400 * 0.00288 * 0.05 = 0.058, inside the window (+-0.54 at v = 0)
    assert firmware_duty(small, 0.0, 0.0, kp, vin, kt, R) == pytest.approx(kp * ERROR_GAIN * small, rel=1e-15)
    span = R * MAX_CURRENT / vin
    assert span < 1  # this parameter set: the current limit binds before the PWM limit at rest
    assert firmware_duty(3.0, 0.0, 0.0, kp, vin, kt, R) == pytest.approx(span, rel=1e-15)
    assert firmware_duty(-3.0, 0.0, 0.0, kp, vin, kt, R) == pytest.approx(-span, rel=1e-15)
    v = 10.0  # [rad/s]: the window's centre moves to k_t v / vin = 0.52, its top 1.07 is cut at 1
    assert firmware_duty(3.0, 0.0, v, kp, vin, kt, R) == 1.0
    assert firmware_duty(-3.0, 0.0, v, kp, vin, kt, R) == pytest.approx(kt * v / vin - span, rel=1e-14)


@pytest.mark.parametrize("model", MODELS)
def test_a_stalled_servos_holding_torque_is_kt_times_the_current_limit(model):
    # at v = 0 with a large error the firmware's window holds i = 1.75 A exactly: tau = k_t * 1.75 A
    p = bam(model)
    volts = BENCH.vin * firmware_duty(2.0, 0.0, 0.0, BENCH.kp, BENCH.vin, p.kt, p.R)
    assert motor_torque(volts, 0.0, p.kt, p.R) == pytest.approx(p.kt * MAX_CURRENT, rel=1e-14)
    assert volts / p.R == pytest.approx(MAX_CURRENT, rel=1e-14)
    assert motor_torque(volts, 0.0, p.kt, p.R, False) == 0.0  # torque off: nothing, not even back-EMF
    assert motor_torque(0.0, 5.0, p.kt, p.R, False) == 0.0


def test_the_current_window_keeps_the_current_at_its_limit_at_any_speed_it_can_reach():
    p = bam("m3")
    speeds = [v for v in (-3.0, -0.5, 0.0, 0.7, 2.0, 4.0) if abs(p.kt * v) + p.R * MAX_CURRENT < BENCH.vin]
    assert len(speeds) >= 4  # where the window lies inside +-1 (the limit is reachable)
    for v in speeds:
        volts = BENCH.vin * firmware_duty(10.0, 0.0, v, BENCH.kp, BENCH.vin, p.kt, p.R)
        assert (volts - p.kt * v) / p.R == pytest.approx(MAX_CURRENT, rel=1e-12)


def test_gravity_is_minus_m_g_l_sin_of_q_plus_offset():
    assert gravity_torque(math.pi / 2, 0.0, 0.49, 0.1) == pytest.approx(-0.49 * 9.80665 * 0.1, rel=1e-15)
    assert gravity_torque(-0.03, 0.03, 0.49, 0.1) == 0.0


def _budget_by_hand(p: ServoParams, tm: float, te: float, v: float) -> float:
    """The budgets as the module docstring writes them, one model at a time."""
    s = math.exp(-abs(v / p.dtheta_stribeck) ** p.alpha) if p.dtheta_stribeck else 0.0
    m = p.model
    if m == "m1":
        return p.friction_base
    if m == "m2":
        return p.friction_base + s * p.friction_stribeck
    if m == "m3":
        return p.friction_base + p.load_friction_base * abs(te - tm)
    if m == "m4":
        return (p.friction_base + s * p.friction_stribeck
                + (p.load_friction_base + s * p.load_friction_stribeck) * abs(te - tm))
    out = (p.friction_base + s * p.friction_stribeck + abs(p.load_friction_external * te - p.load_friction_motor * tm)
           + s * abs(p.load_friction_external_stribeck * te - p.load_friction_motor_stribeck * tm))
    if m == "m6" and np.sign(te) != np.sign(tm):
        if abs(te) < abs(tm):
            out += s * p.load_friction_external_quad * te**2
        elif abs(te) > abs(tm):
            out += s * p.load_friction_motor_quad * tm**2
    return out


@pytest.mark.parametrize("model", MODELS)
def test_the_unified_budget_equals_each_models_formula(model):
    p = bam(model)
    rng = np.random.default_rng(1)
    for tm, te, v in rng.normal(0, [0.5, 0.5, 3.0], size=(300, 3)):
        assert friction_budget(p.coefficients(), tm, te, v) == pytest.approx(_budget_by_hand(p, tm, te, v),
                                                                              rel=1e-13, abs=1e-16)


def test_m6s_quadratic_term_acts_only_when_motor_and_load_oppose():
    p = bam("m6").with_values(friction_base=0.0, friction_stribeck=0.0, load_friction_motor=0.0,
                              load_friction_external=0.0, load_friction_motor_stribeck=0.0,
                              load_friction_external_stribeck=0.0)
    c = p.coefficients()
    assert friction_budget(c, 0.4, 0.2, 0.0) == 0.0  # same signs: nothing
    assert friction_budget(c, 0.4, -0.2, 0.0) == pytest.approx(p.load_friction_external_quad * 0.04, rel=1e-15)
    assert friction_budget(c, -0.2, 0.4, 0.0) == pytest.approx(p.load_friction_motor_quad * 0.04, rel=1e-15)
    s = math.exp(-(1.0 / p.dtheta_stribeck) ** p.alpha)  # Stribeck-weighted
    assert friction_budget(c, 0.4, -0.2, 1.0) == pytest.approx(s * p.load_friction_external_quad * 0.04, rel=1e-14)


@pytest.mark.parametrize("model", MODELS)
def test_the_plants_float_arithmetic_equals_the_numpy_functions(model):
    plant = ReferenceServo(bam(model), BENCH)
    p, c = plant.params, plant.params.coefficients()
    rng = np.random.default_rng(2)
    for goal, q, v in rng.normal(0, [1.0, 1.0, 4.0], size=(200, 3)):
        volts, tm = plant._motor(goal, q, v, True)
        want_v = BENCH.vin * firmware_duty(goal, q, v, BENCH.kp, BENCH.vin, p.kt, p.R)
        assert volts == pytest.approx(want_v, rel=1e-15, abs=1e-15)
        assert tm == pytest.approx(motor_torque(want_v, v, p.kt, p.R), rel=1e-13, abs=1e-15)
        te = plant._gravity(q)
        assert te == pytest.approx(gravity_torque(q, p.q_offset, BENCH.mass, BENCH.length), rel=1e-15, abs=1e-17)
        assert plant._budget(tm, te, v) == pytest.approx(friction_budget(c, tm, te, v), rel=1e-14, abs=1e-17)


def test_a_bench_is_validated():
    with pytest.raises(ConfigError, match="bench needs"):
        Bench(mass=0.0, length=0.1, kp=100, vin=7.4)
    with pytest.raises(ConfigError, match="bench vin must be a finite number"):
        Bench(mass=0.5, length=0.1, kp=100, vin=float("nan"))
    assert Bench(mass=0.5, length=0.1, kp=100, vin=7.4).inertia(0.001) == pytest.approx(0.006, rel=1e-15)
