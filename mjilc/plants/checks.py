"""The input checks every plant makes, with the same one-line messages."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError


def check_state(position: float, velocity: float) -> tuple[float, float]:
    """(position [rad], velocity [rad/s]) as floats, or `ConfigError` if either is not finite."""
    if not (math.isfinite(position) and math.isfinite(velocity)):
        raise ConfigError(f"reset needs a finite state, got position={position!r}, velocity={velocity!r}")
    return float(position), float(velocity)


def check_torque(torque: float) -> float:
    if not math.isfinite(torque):
        raise ConfigError(f"torque must be finite, got {torque!r} N m")
    return float(torque)


def check_duration(duration: float) -> float:
    if not (duration > 0 and math.isfinite(duration)):
        raise ConfigError(f"duration must be finite and > 0, got {duration!r} s")
    return float(duration)


class StateJoint:
    """The state (x, x') and the protocol's `reset`/`position`/`velocity`/`state`/`set_state` of a single joint
    integrated in Python (`mjilc.core.Plant` with n_joints = 1)."""

    n_joints = 1
    _x: float = 0.0
    _v: float = 0.0

    def state(self) -> np.ndarray:
        """(x [rad], x' [rad/s])."""
        return np.array([self._x, self._v])

    def set_state(self, s) -> None:
        """Restore a `state()`."""
        s = np.asarray(s, dtype=float).reshape(-1)
        if s.shape != (2,):
            raise ConfigError(f"state must be (position, velocity), got shape {s.shape}")
        self._x, self._v = check_state(float(s[0]), float(s[1]))

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None:
        """Place the joint at `position` [rad] with `velocity` [rad/s]."""
        self._x, self._v = check_state(position, velocity)

    @property
    def position(self) -> float:
        """Joint angle x [rad]."""
        return self._x

    @property
    def velocity(self) -> float:
        """Joint velocity x' [rad/s]."""
        return self._v


__all__ = ["StateJoint", "check_duration", "check_state", "check_torque"]
