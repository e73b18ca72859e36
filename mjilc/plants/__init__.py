"""Plants: what produces the data. One protocol, two implementations (exact eq. 28-29, and MuJoCo)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from .analytic import AnalyticJoint
from .mujoco import MujocoJoint


@runtime_checkable
class Plant(Protocol):
    """A joint driven by a torque held constant (zero-order hold) over each call to `step`.

    Units: position [rad], velocity [rad/s], torque [N m], duration [s].
    """

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None: ...

    def step(self, torque: float, duration: float) -> tuple[float, float]: ...

    @property
    def position(self) -> float: ...

    @property
    def velocity(self) -> float: ...


__all__ = ["AnalyticJoint", "MujocoJoint", "Plant"]
