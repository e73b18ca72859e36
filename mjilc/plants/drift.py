"""Friction that drifts over trials: a plant wrapper whose friction levels change between trials.

`DriftingPlant(build, friction, law)` is itself a `mjilc.core.Plant` (single joint). `build(friction)` makes the
inner plant (`AnalyticJoint`/`IntegratedJoint` or `MujocoJoint`) for a `Coulomb` or `Stribeck` plant friction;
before trial k the driver calls `begin_trial(k)`, which sets the levels (f_c, f_v) of that trial from the law and
rebuilds the inner plant if they changed (the joint's state is carried over by `state()`/`set_state()`).
Stribeck friction keeps its shape: f_s scales with f_c (f_s/f_c fixed) and v_s stays.

Two laws (docs/drift.md):

  ScheduleDrift(fc=(...), fv=(...))   f_c(k), f_v(k) given per trial, the last value held; the same for every
                                       approach (the controlled experiment). `ScheduleDrift.ramp(...)`: linear.
  ThermalDrift(C, R, ...)             a joint temperature Theta [K] carried across trials:
                                           C dTheta/dt = P_loss - (Theta - Theta_amb)/R,
                                       P_loss the friction power, integrated through every trial and through
                                       `rest` seconds between trials (P_loss = 0 there); the levels of trial k
                                           f_c = f_c0 exp(-alpha_c (Theta_k - Theta_amb)),
                                           f_v = f_v0 exp(-alpha_v (Theta_k - Theta_amb)),
                                       Theta_k the temperature at the start of trial k (friction is held over a
                                       trial: it changes by < 2 % from one trial to the next at the defaults).

Heat bookkeeping, exact for any single-joint plant without gravity: over a step of duration h with the torque u
held, the work that went into friction (the heat) is W = u (x1 - x0) - J (v1^2 - v0^2)/2 (applied work minus the
gain in kinetic energy). Within the step P_loss = W/h is held, so the thermal ODE has the closed form
Theta1 = Theta_inf + (Theta0 - Theta_inf) e^{-h/(R C)}, Theta_inf = Theta_amb + R P_loss (R = inf: Theta1 =
Theta0 + W/C).

`DriftingPlant.state()` appends Theta to the inner plant's state; `reset` places the joint and leaves Theta alone
(the temperature is the plant's history, not a trial's initial condition). `history` holds one record per trial:
its levels, the temperature at its start and end, and the heat it made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError, finite, require
from ..model.friction import Coulomb, PlantFriction, Stribeck

__all__ = ["DriftingPlant", "ScheduleDrift", "ThermalDrift", "scaled_friction", "friction_work"]


def _levels(name: str, values: Any, unit: str) -> tuple[float, ...]:
    if values is None:
        return ()
    vals = tuple(values) if isinstance(values, (list, tuple, np.ndarray)) else (values,)
    out = []
    for i, v in enumerate(vals):
        v = finite(f"{name}[{i}]", v, unit)
        require(v >= 0, f"{name}[{i}] = {v!r} {unit} is outside the drift law's range: friction levels must be >= 0")
        out.append(v)
    return tuple(out)


@dataclass(frozen=True)
class ScheduleDrift:
    """f_c(k), f_v(k) per trial k (k = 0, 1, ...): `fc[k]`, `fv[k]` [N m], [N m s/rad], the last value held
    after the list ends; an empty list keeps the plant's nominal level."""

    fc: tuple[float, ...] = ()
    fv: tuple[float, ...] = ()
    thermal = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "fc", _levels("drift.fc", self.fc, "N m"))
        object.__setattr__(self, "fv", _levels("drift.fv", self.fv, "N m s/rad"))

    @classmethod
    def ramp(cls, *, fc: tuple[float, float] | None = None, fv: tuple[float, float] | None = None,
             trials: int) -> "ScheduleDrift":
        """Linear from the first to the second value over trials 0 .. trials - 1, then held."""
        require(isinstance(trials, int) and trials >= 1, f"drift.trials = {trials!r} must be an integer >= 1")
        line = (lambda a, b: tuple(np.linspace(a, b, trials).tolist()) if trials > 1 else (b,))
        return cls(fc=line(*fc) if fc is not None else (), fv=line(*fv) if fv is not None else ())

    def levels(self, k: int, temperature: float, nominal: tuple[float, float]) -> tuple[float, float]:
        fc = self.fc[min(k, len(self.fc) - 1)] if self.fc else nominal[0]
        fv = self.fv[min(k, len(self.fv) - 1)] if self.fv else nominal[1]
        return fc, fv

    def describe(self) -> dict:
        return {"kind": "schedule", "fc": list(self.fc), "fv": list(self.fv)}


@dataclass(frozen=True)
class ThermalDrift:
    """A joint temperature carried across trials (module docstring). The defaults make f_c fall by about 30 %
    over a 50-trial run of the paper protocol (measured in docs/drift.md).

    C: heat capacity [J/K]; R: thermal resistance to ambient [K/W] (math.inf: no cooling); theta_amb: ambient
    and initial temperature [deg C]; rest: time between trials [s] (cooling only); alpha_c, alpha_v: how fast
    f_c and f_v fall with temperature [1/K] (>= 0: friction never grows as the joint warms)."""

    C: float = 1.0
    R: float = 200.0
    theta_amb: float = 20.0
    rest: float = 1.0
    alpha_c: float = 0.02
    alpha_v: float = 0.02
    thermal = True

    def __post_init__(self) -> None:
        C = finite("drift.C", self.C, "J/K")
        require(C > 0, f"drift.C = {C!r} J/K is outside the drift law's range: the heat capacity must be > 0")
        R = float(self.R)
        require(R > 0 and not math.isnan(R), f"drift.R = {self.R!r} K/W is outside the drift law's range: the "
                                             "thermal resistance must be > 0 (inf: no cooling)")
        rest = finite("drift.rest", self.rest, "s")
        require(rest >= 0, f"drift.rest = {rest!r} s is outside the drift law's range: the rest time must be >= 0")
        for key in ("alpha_c", "alpha_v"):
            a = finite(f"drift.{key}", getattr(self, key), "1/K")
            require(a >= 0, f"drift.{key} = {a!r} 1/K is outside the drift law's range: it must be >= 0 "
                            "(friction falls as the joint warms)")
            object.__setattr__(self, key, a)
        for key, value in (("C", C), ("R", R), ("rest", rest),
                           ("theta_amb", finite("drift.theta_amb", self.theta_amb, "deg C"))):
            object.__setattr__(self, key, value)

    def levels(self, k: int, temperature: float, nominal: tuple[float, float]) -> tuple[float, float]:
        rise = temperature - self.theta_amb
        return nominal[0] * math.exp(-self.alpha_c * rise), nominal[1] * math.exp(-self.alpha_v * rise)

    def advance(self, theta: float, heat: float, duration: float) -> float:
        """Theta after `duration` [s] with the heat `heat` [J] delivered at a constant rate (module docstring)."""
        if math.isinf(self.R):
            return theta + heat / self.C
        theta_inf = self.theta_amb + self.R * heat / duration
        return theta_inf + (theta - theta_inf) * math.exp(-duration / (self.R * self.C))

    def cool(self, theta: float, duration: float) -> float:
        """Theta after resting `duration` [s] (no friction power)."""
        if duration == 0 or math.isinf(self.R):
            return theta
        return self.theta_amb + (theta - self.theta_amb) * math.exp(-duration / (self.R * self.C))

    def describe(self) -> dict:
        return {"kind": "thermal", "C": self.C, "R": self.R, "theta_amb": self.theta_amb, "rest": self.rest,
                "alpha_c": self.alpha_c, "alpha_v": self.alpha_v}


def scaled_friction(friction: PlantFriction, fc: float, fv: float) -> PlantFriction:
    """`friction` with Coulomb level fc and viscous fv; a Stribeck f_s scales with f_c (f_s/f_c kept)."""
    if type(friction) is Coulomb:
        return Coulomb(fc, fv)
    if type(friction) is Stribeck:
        fs = friction.fs * (fc / friction.fc) if friction.fc > 0 else friction.fs + (fc - friction.fc)
        return Stribeck(fc=fc, fs=fs, vs=friction.vs, fv=fv)
    raise ConfigError(f"plant.drift needs coulomb or stribeck plant friction, got {friction.kind}; "
                      "drop [plant.drift] or choose plant.friction = \"coulomb\" or \"stribeck\"")


def friction_work(J: float, torque: float, x0: float, v0: float, x1: float, v1: float) -> float:
    """The work [J] that went into friction over a step with `torque` held: u (x1 - x0) - J (v1^2 - v0^2)/2."""
    return torque * (x1 - x0) - 0.5 * J * (v1 * v1 - v0 * v0)


@dataclass
class TrialRecord:
    """One trial of a drifting plant: its index, levels, temperature at start and end [deg C], heat [J]."""

    trial: int
    fc: float
    fv: float
    temperature_start: float
    temperature_end: float = math.nan
    heat: float = 0.0

    def as_dict(self) -> dict:
        return {"trial": self.trial, "fc": self.fc, "fv": self.fv, "temperature_start": self.temperature_start,
                "temperature_end": self.temperature_end, "heat": self.heat}


class DriftingPlant:
    """A single-joint plant whose friction levels follow `law` from trial to trial (module docstring).

    build: friction -> a fresh inner plant with that friction; friction: the nominal (cold, trial-0) plant
    friction, `Coulomb` or `Stribeck`; law: a `ScheduleDrift` or `ThermalDrift`."""

    n_joints = 1

    def __init__(self, build: Callable[[PlantFriction], Any], friction: PlantFriction, law: Any) -> None:
        require(isinstance(law, (ScheduleDrift, ThermalDrift)),
                f"law must be a ScheduleDrift or a ThermalDrift, got {type(law).__name__}")
        scaled_friction(friction, friction.fc, friction.fv)  # refuses what cannot drift
        self.build, self.nominal, self.law = build, friction, law
        self.friction = friction
        self.inner = build(friction)
        self.temperature = law.theta_amb if isinstance(law, ThermalDrift) else math.nan
        self.history: list[TrialRecord] = []
        self._heat = 0.0

    @property
    def params(self):
        """The inner plant's current `JointParams` (J and the levels in effect)."""
        return self.inner.params

    def begin_trial(self, k: int) -> None:
        """Set the friction of trial k (called by the driver before each trial; module docstring)."""
        self._close_trial()
        law = self.law
        if law.thermal and self.history:
            self.temperature = law.cool(self.temperature, law.rest)
        fc, fv = law.levels(k, self.temperature, (self.nominal.fc, self.nominal.fv))
        if (fc, fv) != (self.friction.fc, self.friction.fv):
            s = self.inner.state()
            self.friction = scaled_friction(self.nominal, fc, fv)
            self.inner = self.build(self.friction)
            self.inner.set_state(s)
        self.history.append(TrialRecord(k, fc, fv, self.temperature))
        self._heat = 0.0

    def _close_trial(self) -> None:
        if self.history and math.isnan(self.history[-1].temperature_end):
            self.history[-1].temperature_end = self.temperature
            self.history[-1].heat = self._heat

    def records(self) -> list[dict]:
        """The per-trial records (the last trial closed at the current temperature)."""
        self._close_trial()
        return [r.as_dict() for r in self.history]

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None:
        """Place the joint; the temperature is kept."""
        self.inner.reset(position, velocity)

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        s0 = self.inner.state()
        x1, v1 = self.inner.step(torque, duration)
        heat = friction_work(self.inner.params.J, float(torque), float(s0[0]), float(s0[1]), float(x1), float(v1))
        self._heat += heat
        if self.law.thermal:
            self.temperature = self.law.advance(self.temperature, heat, duration)
        return x1, v1

    def state(self) -> np.ndarray:
        """The inner plant's state, then Theta [deg C] (nan for a schedule)."""
        return np.append(self.inner.state(), self.temperature)

    def set_state(self, s) -> None:
        a = np.asarray(s, dtype=float).reshape(-1)
        self.inner.set_state(a[:-1])
        self.temperature = float(a[-1])

    @property
    def position(self) -> float:
        return float(self.inner.state()[0])

    @property
    def velocity(self) -> float:
        return float(self.inner.state()[1])

    def describe(self) -> dict:
        return {"law": self.law.describe(), "nominal": self.nominal.describe()}
