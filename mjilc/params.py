"""Frozen, validated parameters of the joint (paper eq. 28-29) and its controller (eq. 31-32).

Every field is checked once, at construction; a bad value raises `mjilc.ConfigError` (a `ValueError`)
naming the field, the value and its unit.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import finite, require


@dataclass(frozen=True)
class JointParams:
    """Rigid revolute joint with Coulomb and viscous friction (paper eq. 28-29, values of Section 6).

    J x'' = u - f_c sign(x') - f_v x'  while x' != 0;  x'' = 0 while x' = 0 and |u| <= f_c.
    """

    J: float = 0.0094  # inertia about the axis [kg m^2]
    fc: float = 0.2  # Coulomb friction [N m]
    fv: float = 0.01  # viscous friction [N m s/rad]

    def __post_init__(self) -> None:
        object.__setattr__(self, "J", finite("J", self.J, "kg m^2"))
        object.__setattr__(self, "fc", finite("fc", self.fc, "N m"))
        object.__setattr__(self, "fv", finite("fv", self.fv, "N m s/rad"))
        require(self.J > 0, f"J must be > 0, got {self.J!r} kg m^2; use the joint's inertia about its axis")
        require(self.fc >= 0, f"fc must be >= 0, got {self.fc!r} N m; Coulomb friction is a magnitude")
        require(self.fv >= 0, f"fv must be >= 0, got {self.fv!r} N m s/rad; viscous friction is dissipative")


@dataclass(frozen=True)
class ControllerParams:
    """Discrete PD (eq. 31), or a PID when ki > 0, and inertia feed-forward (eq. 32) at sample time T.

    F(z) = K_P + (K_D/T)(z - 1)/z on the control error (+ K_I T z/(z - 1) for a PID, `mjilc.controllers`);
    F_f(z) = J*(z - 1)^2/(T^2 z^2) on the reference.
    `J_ff` is J* [kg m^2]; None means "equal to the plant's J".
    """

    kp: float = 12.7  # proportional gain K_P [N m/rad]
    kd: float = 0.4  # derivative gain K_D [N m s/rad]
    T: float = 0.01  # sample time [s]
    J_ff: float | None = None  # feed-forward inertia J* [kg m^2]; None = the plant's J
    ki: float = 0.0  # integral gain K_I [N m/(rad s)]; 0 = the paper's PD (a PID otherwise, `mjilc.controllers.PID`)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", finite("kp", self.kp, "N m/rad"))
        object.__setattr__(self, "kd", finite("kd", self.kd, "N m s/rad"))
        object.__setattr__(self, "T", finite("T", self.T, "s"))
        require(self.T > 0, f"T must be > 0, got {self.T!r} s; the paper's loop runs at T = 0.01 s")
        object.__setattr__(self, "ki", finite("ki", self.ki, "N m/(rad s)"))
        require(self.ki >= 0, f"ki must be >= 0, got {self.ki!r} N m/(rad s); 0 is the paper's PD")
        if self.J_ff is not None:
            object.__setattr__(self, "J_ff", finite("J_ff", self.J_ff, "kg m^2"))
            require(self.J_ff >= 0, f"J_ff must be >= 0 (or None for the plant's J), got {self.J_ff!r} kg m^2")

    def feedforward_inertia(self, joint: JointParams) -> float:
        """J* of eq. 32: `J_ff`, or the plant's J when `J_ff` is None."""
        return joint.J if self.J_ff is None else self.J_ff


__all__ = ["ControllerParams", "JointParams"]
