"""The paper's joint (eq. 28-29): its inertia and its Coulomb and viscous friction, frozen and validated.

Every field is checked once, at construction; a bad value raises `mjilc.ConfigError` (a `ValueError`) naming
the field, the value and its unit. `mjilc.model.robot.Robot.joint_params` is this view of a one-link robot.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import finite, require

__all__ = ["JointParams"]


@dataclass(frozen=True)
class JointParams:
    """Rigid revolute joint with Coulomb and viscous friction (paper eq. 28-29, values of Section 6).

    J x'' = u - f_c sign(x') - f_v x'  while x' != 0;  x'' = 0 while x' = 0 and |u| <= f_c.

    Parameters
    ----------
    J : float, default 0.0094
        Inertia about the axis [kg m^2], > 0.
    fc : float, default 0.2
        Coulomb friction f_c [N m], >= 0.
    fv : float, default 0.01
        Viscous friction f_v [N m s/rad], >= 0.

    Raises
    ------
    mjilc.ConfigError
        If a value is not a finite number, J <= 0, fc < 0 or fv < 0.

    Examples
    --------
    >>> from mjilc import JointParams
    >>> JointParams()
    JointParams(J=0.0094, fc=0.2, fv=0.01)
    >>> JointParams(fc=0.0).fc  # a frictionless joint
    0.0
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
