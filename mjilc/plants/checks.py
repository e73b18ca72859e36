"""The input checks every plant makes, with the same one-line messages."""

from __future__ import annotations

import math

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
    """The state (x, x') and the protocol's `reset`/`position`/`velocity` of a plant integrated in Python."""

    _x: float = 0.0
    _v: float = 0.0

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
