"""Feedback laws and feed-forwards: the discrete PD of eq. 31, a PID with its integral part recorded, and the
inertia feed-forward of eq. 32 (`mjilc.core` states the contracts).

PD (eq. 31), F(z) = K_P + (K_D/T)(z - 1)/z on the control error e_c:

    u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]),           e_c[-1] = 0,  u_I = 0.

PID: the PD plus an integral part, backward Euler (the integral responds to e_c[n] at sample n):

    u_I[n]  = u_I[n-1] + K_I T e_c[n],                           u_I[-1] = the preload (default 0),
    u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]) + u_I[n].

With K_I = 0 and no preload the PID is the PD to the last bit (u_fb + 0.0 is exact). Gains are per joint:
a float (the same for every joint) or a sequence of n values.

Inertia feed-forward (eq. 32), F_f(z) = J*(z - 1)^2/(T^2 z^2) on the reference, with r[-1] = r[-2] = r[0]:

    u_ff[n] = J*/T^2 (r[n] - 2 r[n-1] + r[n-2]).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError, finite, require
from .params import ControllerParams

__all__ = ["PD", "PID", "InertiaFeedForward", "NoFeedForward", "inertia_feedforward", "resolve"]


def _gains(name: str, value: Any, unit: str) -> float | tuple[float, ...]:
    if np.ndim(value) == 0:
        return finite(name, value, unit)
    vals = tuple(finite(f"{name}[{i}]", v, unit) for i, v in enumerate(np.asarray(value, dtype=object).ravel()))
    require(len(vals) >= 1, f"{name} must be a number or a non-empty sequence, got {value!r}")
    return vals


def _per_joint(name: str, value: float | tuple[float, ...], n: int) -> float | np.ndarray:
    if isinstance(value, tuple):
        require(len(value) == n, f"{name} has {len(value)} values for {n} joints; give one per joint or a number")
        return np.array(value)
    return value if n == 1 else np.full(n, value)


class PD:
    """The discrete PD of eq. 31 (module docstring). kp [N m/rad], kd [N m s/rad], T [s]."""

    def __init__(self, kp: Any = ControllerParams.kp, kd: Any = ControllerParams.kd, T: float = ControllerParams.T):
        self.kp = _gains("kp", kp, "N m/rad")
        self.kd = _gains("kd", kd, "N m s/rad")
        self.T = finite("T", T, "s")
        require(self.T > 0, f"T must be > 0, got {self.T!r} s")
        lengths = {len(g) for g in (getattr(self, k, 0.0) for k in ("kp", "kd", "ki")) if isinstance(g, tuple)}
        require(len(lengths) <= 1, f"per-joint gains of different lengths {sorted(lengths)}; give n values each")
        self.reset(lengths.pop() if lengths else 1)

    def reset(self, n_joints: int, integral: Any = None) -> None:
        """Clear e_c[-1]; a PD has no integral part, so a non-zero preload is an error."""
        require(integral is None or not np.any(np.asarray(integral) != 0),
                "a PD has no integral part to preload; use PID(ki=...) with a gravity preload")
        self._n = n_joints
        self._kp = _per_joint("kp", self.kp, n_joints)
        self._kd_T = _per_joint("kd", self.kd, n_joints) / self.T
        self._prev = 0.0 if n_joints == 1 else np.zeros(n_joints)

    def step(self, e_c: Any) -> tuple[Any, Any]:
        fb = self._kp * e_c + self._kd_T * (e_c - self._prev)
        self._prev = e_c
        return fb, 0.0

    def lockstep_gains(self) -> tuple[Any, Any, Any, Any] | None:
        """(K_P, K_D/T, K_I T, u_I[-1]) as `step` uses them after `reset` (floats or per joint), for the lock-step
        batch's vectorised controller; None for a subclass that overrides `step`."""
        if type(self).step is not PD.step:
            return None
        return self._kp, self._kd_T, 0.0, 0.0

    def describe(self) -> dict:
        return {"kind": "pd", "kp": self.kp, "kd": self.kd, "T": self.T}


class PID(PD):
    """The PD plus a backward-Euler integral part u_I, recorded by the loop (module docstring).

    ki [N m/(rad s)]. `reset(n, integral)` preloads u_I[-1] (e.g. the learner's gravity torque at the start pose,
    so that each trial starts at rest in the same state)."""

    def __init__(self, kp: Any = ControllerParams.kp, kd: Any = ControllerParams.kd, ki: Any = 0.0,
                 T: float = ControllerParams.T):
        self.ki = _gains("ki", ki, "N m/(rad s)")
        super().__init__(kp, kd, T)

    def reset(self, n_joints: int, integral: Any = None) -> None:
        super().reset(n_joints)
        self._ki_T = _per_joint("ki", self.ki, n_joints) * self.T
        if integral is None:
            self._I = 0.0 if n_joints == 1 else np.zeros(n_joints)
        else:
            I0 = np.asarray(integral, dtype=float).reshape(-1)
            require(I0.size == n_joints and bool(np.all(np.isfinite(I0))),
                    f"integral preload must be {n_joints} finite values, got {integral!r}")
            self._I = float(I0[0]) if n_joints == 1 else I0.copy()

    def lockstep_gains(self) -> tuple[Any, Any, Any, Any] | None:
        if type(self).step is not PID.step:
            return None
        return self._kp, self._kd_T, self._ki_T, self._I

    def step(self, e_c: Any) -> tuple[Any, Any]:
        self._I = self._I + self._ki_T * e_c
        fb = self._kp * e_c + self._kd_T * (e_c - self._prev) + self._I
        self._prev = e_c
        return fb, self._I

    def describe(self) -> dict:
        return {"kind": "pid", "kp": self.kp, "kd": self.kd, "ki": self.ki, "T": self.T}


def inertia_feedforward(r: np.ndarray, T: float, J_ff: float) -> np.ndarray:
    """Eq. 32 on r (along axis 0) with r[-1] = r[-2] = r[0]: J*/T^2 (r[n] - 2 r[n-1] + r[n-2])."""
    ext = np.concatenate(([r[0], r[0]], r))
    return J_ff * (ext[2:] - 2 * ext[1:-1] + ext[:-2]) / (T * T)


@dataclass(frozen=True)
class InertiaFeedForward:
    """Eq. 32 with J* = `J` [kg m^2] (a float, or one per joint); None = the plant's J (`plant.params.J`)."""

    J: Any = None

    def torque(self, reference, plant) -> np.ndarray:
        J = self.J
        if J is None:
            params = getattr(plant, "params", None)
            if not hasattr(params, "J"):
                raise ConfigError("InertiaFeedForward(J=None) takes J from plant.params.J, which this plant lacks; "
                                  "give J explicitly")
            J = params.J
        J = np.asarray(J, dtype=float)
        if not (np.all(np.isfinite(J)) and np.all(J >= 0)):  # the message only when needed: repr costs ~70 us
            raise ConfigError(f"feed-forward J* must be finite and >= 0, got {J!r}")
        return inertia_feedforward(reference.r, reference.T, float(J) if J.ndim == 0 else J)

    def integral_preload(self, reference, plant) -> None:
        return None

    def describe(self) -> dict:
        return {"kind": "inertia", "J": self.J if self.J is None or np.ndim(self.J) == 0 else list(self.J)}


@dataclass(frozen=True)
class NoFeedForward:
    """No model-based feed-forward: u_ff = 0."""

    def torque(self, reference, plant) -> np.ndarray:
        return np.zeros_like(reference.r)

    def integral_preload(self, reference, plant) -> None:
        return None

    def describe(self) -> dict:
        return {"kind": "none"}


def resolve(controller: Any, feedforward: Any, n_joints: int):
    """(Controller, FeedForward) from what `run_episode` was given.

    A `ControllerParams` is the paper's loop: a PID(kp, kd, ki, T) (a PD when ki = 0) and, unless a feed-forward is
    given, eq. 32 with J* = `J_ff` (None: the plant's J). A controller object is used as it is, with the given
    feed-forward or, when None, eq. 32 with the plant's J for one joint and none for several."""
    if isinstance(controller, ControllerParams):
        c = controller
        ctl = PD(c.kp, c.kd, c.T) if c.ki == 0 else PID(c.kp, c.kd, c.ki, c.T)
        ff = feedforward if feedforward is not None else InertiaFeedForward(c.J_ff)
        return ctl, ff
    for attr in ("T", "reset", "step"):
        if not hasattr(controller, attr):
            raise ConfigError(f"controller must be a ControllerParams or implement mjilc.core.Controller "
                              f"(T, reset, step); {type(controller).__name__} has no {attr!r}")
    if feedforward is None:
        feedforward = InertiaFeedForward() if n_joints == 1 else NoFeedForward()
    for attr in ("torque", "integral_preload"):
        if not hasattr(feedforward, attr):
            raise ConfigError(f"feedforward must implement mjilc.core.FeedForward (torque, integral_preload); "
                              f"{type(feedforward).__name__} has no {attr!r}")
    return controller, feedforward
