"""Two disturbances a velocity-only friction model cannot represent and ILC can learn (docs/disturbances.md):

* **cogging** (`Cogging`): a torque periodic in position, tau_cog(q) = G A sin(p G q + phi) on the joint, with A
  [N m] the amplitude at the motor, p the periods per motor revolution, phi [rad] the phase and G the gear (motor
  angle G q). In MuJoCo it is a second actuator, `<dcmotor input="none" cogging="A p phi" gear="G">` with a
  negligible motor constant (`COGGING_MOTORCONST`, whose back-EMF braking K^2 G^2 v / R is ~1e-24 N m at 1 rad/s);
  on the integrated exact plant it is a term of the equation of motion (`mjilc.plants.integrated`).
* **actuator delay** (`DelayedDrive` for the exact plants, MuJoCo's actuator `delay` for MuJoCo): the torque the
  controller asks for at sample n acts over sample n + d; the first d samples of a trial get 0 N m.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import finite, require

__all__ = ["COGGING_MOTORCONST", "COGGING_SCALE", "Cogging", "DelayedDrive", "mujoco_delay"]

COGGING_MOTORCONST = 1e-12  # [N m/A]: MuJoCo's dcmotor refuses 0; its braking K^2/R G^2 v is then ~1e-24 N m
# The largest cogging amplitude at the joint, G A, as a multiple of the peak torque the reference needs (eq. 32's
# inertia feed-forward + the friction at r', `mjilc.learning.constrained.feedforward_need`: 0.249 N m on the paper's
# joint). Cogging is a ripple on the drive's torque; ten times what the whole motion needs is a different
# mechanism (the joint then locks in the cogging's wells), and the exact plant's event handling is sized below
# it (`mjilc.plants.integrated.MAX_COGGING_EVENTS`; docs/disturbances.md).
COGGING_SCALE = 10.0


@dataclass(frozen=True)
class Cogging:
    """tau_cog(q) = G A sin(p G q + phi) [N m] on the joint (module docstring).

    A: amplitude at the motor [N m] (>= 0); p: periods per motor revolution (> 0); phi: phase [rad];
    gear: G (> 0; the single joint is direct drive, G = 1)."""

    A: float
    p: float
    phi: float = 0.0
    gear: float = 1.0

    def __post_init__(self) -> None:
        for key, unit in (("A", "N m"), ("p", "periods per motor revolution"), ("phi", "rad"), ("gear", "")):
            object.__setattr__(self, key, finite(f"cogging {key}", getattr(self, key), unit))
        require(self.A >= 0, f"cogging A must be >= 0, got {self.A!r} N m")
        require(self.p > 0, f"cogging p must be > 0, got {self.p!r} periods per motor revolution")
        require(self.gear > 0, f"cogging gear must be > 0, got {self.gear!r}")

    def check_scale(self, need_peak: float, drive_limit: tuple[float, float] | None = None) -> None:
        """Refuse (`ConfigError`, one line) G A above `COGGING_SCALE` times `need_peak` [N m], the peak |torque| the
        reference needs, or above the drive's limit max(|u_min|, |u_max|) [N m] (the drive could not hold the
        joint against it). Without this bound a huge A overflows the plants (MuJoCo's integrator, the exact
        plant's stick/slip events) instead of being refused."""
        need = finite("the reference's peak torque need", need_peak, "N m")
        amplitude = self.gear * self.A
        bound = COGGING_SCALE * need
        require(amplitude <= bound,
                f"cogging G A = {amplitude:.6g} N m exceeds {COGGING_SCALE:g} x the {need:.6g} N m the reference needs "
                f"at its peak ({bound:.6g} N m, docs/disturbances.md); lower cogging A to at most {bound / self.gear:.6g} N m")
        if drive_limit is not None:
            limit = max(abs(float(drive_limit[0])), abs(float(drive_limit[1])))
            require(amplitude <= limit,
                    f"cogging G A = {amplitude:.6g} N m exceeds the drive limit {limit:.6g} N m (plant.u_min, "
                    f"plant.u_max): the drive could not hold the joint against it; lower cogging A to at most "
                    f"{limit / self.gear:.6g} N m")

    def torque(self, q: Any) -> Any:
        """G A sin(p G q + phi) [N m] at the joint angle q [rad] (a float or an array)."""
        G = self.gear
        if isinstance(q, float):
            return G * self.A * math.sin(self.p * G * q + self.phi)
        return G * self.A * np.sin(self.p * G * np.asarray(q, dtype=float) + self.phi)

    def describe(self) -> dict:
        return {"A": self.A, "p": self.p, "phi": self.phi, "gear": self.gear}


def mujoco_delay(samples: int, T: float, timestep: float) -> tuple[float, int]:
    """(actuator delay [s], nsample) that make MuJoCo's actuator delay exactly `samples` samples of T.

    The delay is samples T - timestep/2 and nsample = samples T / timestep + 1 (>= delay/timestep + 1, so the
    history holds the whole delay). Half a substep short: MuJoCo reads its control history at d.time - delay,
    and d.time is a sum of timesteps, so with the delay exactly samples T the read can land a rounding error
    before the sample that starts the step and take the previous one (measured: one substep late after 0.14 s
    at timestep 1e-4 with nsample 201); mid-substep it reads the control set samples T earlier (zero-order hold).
    """
    d = int(samples)
    require(d >= 0, f"delay must be >= 0 samples, got {samples!r}")
    if d == 0:
        return 0.0, 0
    steps = round(d * T / timestep)
    require(abs(steps * timestep - d * T) <= 1e-9 * d * T, f"delay {d} x T = {d * T!r} s is not a whole number "
                                                            f"of MuJoCo timesteps ({timestep!r} s)")
    return d * T - 0.5 * timestep, steps + 1


class DelayedDrive:
    """`plant` (one joint) whose torque acts `samples` samples late: `step(u, T)` applies the torque given
    `samples` calls earlier (0 N m for the first ones after `reset`). Everything but `reset`, `step` and
    `lockstep` is the wrapped plant's; no fast stepper is offered (the queue is in `step`)."""

    def __init__(self, plant: Any, samples: int) -> None:
        require(isinstance(samples, (int, np.integer)) and not isinstance(samples, bool) and samples >= 1,
                f"delay must be an integer >= 1 samples, got {samples!r}")
        self.plant, self.samples = plant, int(samples)
        self._queue: deque[float] = deque([0.0] * self.samples)

    def __getattr__(self, name: str) -> Any:
        if name in ("plant", "_queue"):  # not yet set (copy, deepcopy, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.plant, name)

    def lockstep(self) -> None:
        return None

    def reset(self, *args: Any, **kwargs: Any) -> None:
        self._queue = deque([0.0] * self.samples)
        self.plant.reset(*args, **kwargs)

    def set_state(self, s: Any) -> None:
        self._queue = deque([0.0] * self.samples)
        self.plant.set_state(s)

    def step(self, torque: Any, duration: float) -> tuple[Any, Any]:
        t = float(np.asarray(torque, dtype=float).reshape(-1)[0])
        self._queue.append(t)
        return self.plant.step(self._queue.popleft(), duration)

    def describe(self) -> dict:
        inner = self.plant.describe() if hasattr(self.plant, "describe") else {"plant": type(self.plant).__name__}
        return {**inner, "delay_samples": self.samples}
