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
