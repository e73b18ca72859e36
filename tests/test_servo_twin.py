"""Learning on the servo twin (`mjilc.servo.twin`, docs/servo.md "Learning on the twin"): the split into
firmware controller and drive plant (input u [N m], the stall torque of the commanded voltage), the duty-limit
share, an episode through mjilc's loop. `mjilc run examples/xl330.toml`: tests/test_servo_experiment.py."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc.control.feedforward import NoFeedForward
from mjilc.control.loop import run_episode
from mjilc.control.feedback import ControllerParams
from mjilc.control.reference import from_samples
from mjilc.servo.logs import data_dir, load_logs
from mjilc.servo.model import ERROR_GAIN, Bench, read_params
from mjilc.servo.plants import MujocoServo, ReferenceServo
from mjilc.servo.twin import drive_servo, duty_limited_share, firmware_gain, loop_gain, torque_per_volt

BENCH = Bench(mass=0.49, length=0.1, kp=400, vin=7.4)
M3 = data_dir() / "bam-params" / "m3.json"


def test_loop_gain_is_the_firmware_p_law_in_volts_and_in_newton_metres():
    assert loop_gain(BENCH) == pytest.approx(400 * ERROR_GAIN * 7.4, rel=1e-15)
    params = read_params(M3)  # no r_temp: R is R at any temperature
    assert torque_per_volt(params) == pytest.approx(params.kt / params.R, rel=1e-15)
    assert firmware_gain(params, BENCH) == pytest.approx(400 * ERROR_GAIN * 7.4 * params.kt / params.R, rel=1e-15)


@pytest.mark.parametrize("kind", ["mujoco", "analytic"])
def test_drive_plant_with_the_p_law_equals_the_goal_plant_within_the_hold(kind):
    # one step of the drive plant driven by u = K (goal - q) [N m] (V_c = (R/k_t) u) equals the goal plant's step exactly when the
    # firmware is held over the step. The goal plants re-evaluate the P law every substep (MuJoCo) or
    # continuously (reference), so the two differ by the hold: over one 5 ms step from rest at a small error
    # the voltage changes by K * dq, dq ~ a dt^2 / 2, a second-order effect. Bound: 1e-6 rad (measured ~1e-7)
    params = read_params(M3)
    goal, dt = 0.05, 0.005
    plant = drive_servo(kind, params, BENCH)
    ref = MujocoServo(params, BENCH) if kind == "mujoco" else ReferenceServo(params, BENCH)
    plant.reset(0.0, 0.0)
    ref.reset(0.0, 0.0)
    q, _ = plant.step(firmware_gain(params, BENCH) * goal, dt)
    q_ref, _ = ref.step(goal, dt)
    assert q == pytest.approx(q_ref, abs=1e-6)
    assert q > 0


def test_the_drive_clips_the_command_to_the_pwm_limit_and_the_current_window():
    params = read_params(M3)
    plant = drive_servo("mujoco", params, BENCH)
    v = 1.0
    volts, tau = plant._motor(100.0, 0.0, v, True)
    window = params.kt * v + params.R * 1.75
    assert volts == pytest.approx(min(window, BENCH.vin), rel=1e-15)
    assert tau == pytest.approx(params.kt * (volts - params.kt * v) / params.R, rel=1e-15)
    volts, _ = plant._motor(-100.0, 0.0, 0.0, True)
    assert volts == pytest.approx(max(-params.R * 1.75, -BENCH.vin), rel=1e-15)
    # inside the window at rest the motor gives exactly u: u is the stall torque of V_c
    volts, tau = plant._motor(0.1, 0.0, 0.0, True)
    assert volts == pytest.approx(0.1 * params.R / params.kt, rel=1e-15) and tau == pytest.approx(0.1, rel=1e-14)
    # the share: one sample inside, one beyond the PWM limit, one outside the window (volts times k_t/R)
    u = np.array([0.5, 8.0, -params.R * 1.75 - 0.1]) * params.kt / params.R
    assert duty_limited_share(u, np.zeros(3), params, BENCH) == pytest.approx(2 / 3, rel=1e-15)


def test_a_servo_episode_runs_through_mjilcs_loop_unchanged():
    # the loop's reference injection moves the goal: u_ilc = a constant c adds K c to the commanded stall torque u
    params = read_params(M3)
    log = load_logs([data_dir() / "processed" / "2026-01-15_10h29m14.json"])[0]
    ref = from_samples(log.goal[:200], 0.005)
    K = firmware_gain(params, BENCH)
    ctl = ControllerParams(kp=K, kd=0.0, T=0.005)
    ep0 = run_episode(drive_servo("mujoco", params, BENCH), ref, controller=ctl, feedforward=NoFeedForward(),
                      noise_variance=0.0)
    ep1 = run_episode(drive_servo("mujoco", params, BENCH), ref, controller=ctl, feedforward=NoFeedForward(),
                      noise_variance=0.0, ilc_input=np.full(200, 0.01))
    assert ep1.u[0] - ep0.u[0] == pytest.approx(K * 0.01, rel=1e-12)  # the same state at n = 0
    np.testing.assert_allclose(ep0.u_fb, K * (ep0.r - ep0.x), rtol=1e-12, atol=1e-12)  # P law, noise-free
