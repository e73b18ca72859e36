"""Learning on the servo twin (`mjilc.servo.twin`, docs/servo.md "Learning on the twin"): the split into
firmware controller and drive plant, the duty-limit share, and examples/xl330.toml run through mjilc.driver."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mjilc.controllers import NoFeedForward
from mjilc.errors import ConfigError
from mjilc.loop import run_episode
from mjilc.params import ControllerParams
from mjilc.reference import from_samples
from mjilc.servo.logs import data_dir, load_logs
from mjilc.servo.model import ERROR_GAIN, Bench, read_params
from mjilc.servo.plants import MujocoServo, ReferenceServo
from mjilc.servo.twin import (duty_limited_share, example_path, loop_gain, read_twin_config, run_twin,
                              voltage_servo)

BENCH = Bench(mass=0.49, length=0.1, kp=400, vin=7.4)
M3 = data_dir() / "bam-params" / "m3.json"


def test_loop_gain_is_the_firmware_p_law_in_volts():
    assert loop_gain(BENCH) == pytest.approx(400 * ERROR_GAIN * 7.4, rel=1e-15)


@pytest.mark.parametrize("kind", ["mujoco", "analytic"])
def test_voltage_plant_with_the_p_law_equals_the_goal_plant_within_the_hold(kind):
    # one step of the voltage plant driven by V_c = K (goal - q) equals the goal plant's step exactly when the
    # firmware is held over the step. The goal plants re-evaluate the P law every substep (MuJoCo) or
    # continuously (reference), so the two differ by the hold: over one 5 ms step from rest at a small error
    # the voltage changes by K * dq, dq ~ a dt^2 / 2, a second-order effect. Bound: 1e-6 rad (measured ~1e-7)
    params = read_params(M3)
    goal, dt = 0.05, 0.005
    plant = voltage_servo(kind, params, BENCH)
    ref = MujocoServo(params, BENCH) if kind == "mujoco" else ReferenceServo(params, BENCH)
    plant.reset(0.0, 0.0)
    ref.reset(0.0, 0.0)
    q, _ = plant.step(loop_gain(BENCH) * goal, dt)
    q_ref, _ = ref.step(goal, dt)
    assert q == pytest.approx(q_ref, abs=1e-6)
    assert q > 0


def test_the_drive_clips_the_command_to_the_pwm_limit_and_the_current_window():
    params = read_params(M3)
    plant = voltage_servo("mujoco", params, BENCH)
    v = 1.0
    volts, _ = plant._motor(100.0, 0.0, v, True)
    window = params.kt * v + params.R * 1.75
    assert volts == pytest.approx(min(window, BENCH.vin), rel=1e-15)
    volts, _ = plant._motor(-100.0, 0.0, 0.0, True)
    assert volts == pytest.approx(max(-params.R * 1.75, -BENCH.vin), rel=1e-15)
    # the share: one sample inside, one beyond the PWM limit, one outside the window
    u = np.array([0.5, 8.0, -params.R * 1.75 - 0.1])
    assert duty_limited_share(u, np.zeros(3), params, BENCH) == pytest.approx(2 / 3, rel=1e-15)


def test_a_servo_episode_runs_through_mjilcs_loop_unchanged():
    # the loop's reference injection moves the goal: u_ilc = a constant c adds K c to the commanded voltage
    params = read_params(M3)
    log = load_logs([data_dir() / "processed" / "2026-01-15_10h29m14.json"])[0]
    ref = from_samples(log.goal[:200], 0.005)
    K = loop_gain(BENCH)
    ctl = ControllerParams(kp=K, kd=0.0, T=0.005)
    ep0 = run_episode(voltage_servo("mujoco", params, BENCH), ref, controller=ctl, feedforward=NoFeedForward(),
                      noise_variance=0.0)
    ep1 = run_episode(voltage_servo("mujoco", params, BENCH), ref, controller=ctl, feedforward=NoFeedForward(),
                      noise_variance=0.0, ilc_input=np.full(200, 0.01))
    assert ep1.u[0] - ep0.u[0] == pytest.approx(K * 0.01, rel=1e-12)  # the same state at n = 0
    np.testing.assert_allclose(ep0.u_fb, K * (ep0.r - ep0.x), rtol=1e-12, atol=1e-12)  # P law, noise-free


def test_the_example_runs_and_ilc_lowers_the_error():
    cfg = read_twin_config(example_path())
    assert cfg.T == 0.005 and set(cfg.kinds) == {"mujoco", "analytic"}
    assert [name.split(" ")[0] for name, _ in cfg.references] == ["sin_sin", "sin_time_square"]
    cfg = replace(cfg, kinds=("mujoco",), references=cfg.references[:1],
                  approaches=tuple(a for a in cfg.approaches if a["name"] == "I"))
    res = run_twin(cfg, iterations=3, samples=400)  # 2 s of sin_sin: short, but the ILC works already
    a = res["mujoco"][cfg.references[0][0]]["I"]
    assert len(a["rms"]) == 3 and all(math.isfinite(x) for x in a["rms"])
    assert a["rms"][2] < 0.7 * a["rms"][0]  # conventional ILC, gamma 0.5: the error falls each trial
    assert 0.0 <= a["duty_limited_share_last"] <= 1.0


def test_bad_twin_config_is_one_clear_error(tmp_path):
    base = example_path().read_text().replace('"../mjilc/data/bam-xl330/', f'"{data_dir().as_posix()}/')
    text = base.replace('robot = "xl330"', 'robot = "puma560"')
    p = tmp_path / "x.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match="plant.robot must be 'xl330'"):
        read_twin_config(p)
    p.write_text(base.replace('kp = 400', 'kp = -1'))
    with pytest.raises(ConfigError, match="kp >= 0"):
        read_twin_config(p)
    p.write_text(base.replace('kind = "firmware"', 'kind = "pd"'))
    with pytest.raises(ConfigError, match="controller.kind must be 'firmware'"):
        read_twin_config(p)
