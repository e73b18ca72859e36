"""Learning on the identified servo (docs/servo.md "Learning on the twin"): the split of the XL330 into mjilc's
controller and plant, so that the paper's approaches run through mjilc's own loop (`mjilc.control.loop.run_episode`, the
driver, `mjilc run examples/xl330.toml` via `mjilc.servo.experiment`) with no change to the loop.

The loop's signals are torques [N m]: the plant's input u is the motor torque the commanded voltage asks for at
rest, u = (k_t / R) V_c (the stall torque of V_c), so the friction the learner finds, the figures and the
recording are in N m as for every other plant.

* **controller** = the firmware's P loop, from the goal error to u,
      u_fb[n] = K (goal[n] - y[n]),   K = kp g vin k_t / R  [N m/rad]   (g = mjilc.servo.model.ERROR_GAIN)
  i.e. mjilc's `ControllerParams(kp=K, kd=0, T)` with no model feed-forward (`NoFeedForward`); its output is
  held over the sample, as BAM's discretisation holds the firmware's duty.
* **plant** = the drive and the joint (`DriveMujocoServo`, `DriveReferenceServo`): V_c = (R / k_t) u, clipped to
  the current-limit window V in [k_t v - R i_max, k_t v + R i_max] and to the PWM limit |V| <= vin (both
  properties of the drive, evaluated at every substep from the joint's own q, v), then the motor
  k_t (V - k_t v) / R, the pendulum's gravity and the friction budget of the identified model, on MuJoCo
  (`kind = "mujoco"`) or the scipy reference (`kind = "analytic"`). At rest and inside the window the motor
  gives exactly u; moving, u - (k_t^2 / R) v: the back-EMF is a viscous torque the learner sees as friction.
* **ILC by reference injection**: the goal is r + u_ilc (the loop's reference injection, [rad]).
* **friction feed-forward**: the loop adds u_fric [N m] to u, which is the goal offset
      Delta q = u_fric / K = u_fric / (kp g vin k_t / R)   [rad]
  (docs/servo.md); |duty| <= 1 is enforced by the plant's PWM limit, whatever the offset asks.

The share of samples at the duty limit (|V_c| >= vin, or V_c outside the current window at the sample's
velocity) is reported per trial (`duty_limited_share`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ConfigError
from .model import ERROR_GAIN, IMAX, KT, MAX_DUTY, R_, T_REF, Bench, ServoParams, at_temperature
from .plants import DEFAULT_TIMESTEP, MujocoServo, ReferenceServo

SERVO_NOISE_VARIANCE = (2 * math.pi / 4096) ** 2 / 12  # [rad^2] the encoder's quantisation (1 count = 1.53 mrad)


class _TorqueInput:
    """Mixin: the plant's input is the stall torque u = (k_t / R) V_c [N m] of the commanded voltage V_c (held
    over the step), not a goal position."""

    def _motor(self, u: float, q: float, v: float, enable: bool) -> tuple[float, float]:
        """(V, tau_m): V_c = (R / k_t) u clipped to the current window about the back-EMF and to the PWM limit."""
        c, vin = self._c, self.bench.vin  # type: ignore[attr-defined]
        kt, R = c[KT], c[R_]
        volts = min(max(u * R / kt, kt * v - R * c[IMAX]), kt * v + R * c[IMAX])
        volts = min(max(volts, -MAX_DUTY * vin), MAX_DUTY * vin)
        return volts, ((kt * volts / R - kt**2 * v / R) if enable else 0.0)

    @property
    def position(self) -> float:
        return float(self.state()[0])  # type: ignore[attr-defined]

    @property
    def velocity(self) -> float:
        return float(self.state()[1])  # type: ignore[attr-defined]


class DriveMujocoServo(_TorqueInput, MujocoServo):
    """The drive and the joint on MuJoCo; `step(u, T)` with u [N m] (module docstring)."""


class DriveReferenceServo(_TorqueInput, ReferenceServo):
    """The drive and the joint on the scipy reference; `step(u, T)` with u [N m] (module docstring)."""


def drive_servo(kind: str, params: ServoParams, bench: Bench, *, timestep: float = DEFAULT_TIMESTEP,
                temperature: float = T_REF) -> Any:
    """The servo plant with a torque input (module docstring): kind "mujoco" or "analytic" (the scipy
    reference). A model with a temperature coefficient of R runs at R(temperature) (`at_temperature`)."""
    if not math.isfinite(temperature):
        raise ConfigError(f"plant.temperature must be finite, got {temperature!r} deg C")
    params = at_temperature(params, temperature)
    if kind == "mujoco":
        return DriveMujocoServo(params, bench, timestep=timestep)
    if kind == "analytic":
        return DriveReferenceServo(params, bench)
    raise ConfigError(f"plant.kind must be 'mujoco' or 'analytic' for the xl330, got {kind!r}")


def torque_per_volt(params: ServoParams, temperature: float = T_REF) -> float:
    """k_t / R(temperature) [N m/V]: the stall torque of one volt."""
    c = at_temperature(params, temperature).coefficients()
    return float(c[KT] / c[R_])


def loop_gain(bench: Bench) -> float:
    """kp g vin [V/rad]: the firmware's P law from goal error to voltage."""
    return bench.kp * ERROR_GAIN * bench.vin


def firmware_gain(params: ServoParams, bench: Bench, temperature: float = T_REF) -> float:
    """K = kp g vin k_t / R [N m/rad]: the firmware's P law from goal error to the stall torque u."""
    return loop_gain(bench) * torque_per_volt(params, temperature)


def duty_limited_share(u: np.ndarray, velocity: np.ndarray, params: ServoParams, bench: Bench,
                       temperature: float = T_REF) -> float:
    """Share of samples whose commanded voltage V_c = (R / k_t) u (u [N m], velocity [rad/s], arrays (N,)) the drive
    clips at the sample's start: |V_c| >= vin (the PWM limit) or V_c outside [k_t v - R i_max, k_t v + R i_max]
    (the current window)."""
    c = at_temperature(params, temperature).coefficients()
    R = c[R_]
    volts = np.asarray(u, dtype=float) * R / c[KT]
    lo, hi = c[KT] * velocity - R * c[IMAX], c[KT] * velocity + R * c[IMAX]
    limited = (np.abs(volts) >= MAX_DUTY * bench.vin) | (volts < lo) | (volts > hi)
    return float(np.mean(limited))


__all__ = ["DriveMujocoServo", "DriveReferenceServo", "SERVO_NOISE_VARIANCE", "drive_servo", "duty_limited_share",
           "firmware_gain", "loop_gain", "torque_per_volt"]
