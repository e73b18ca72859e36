"""Frozen, validated parameters of the joint (paper eq. 28-29) and of the controller of any robot (eq. 31-32).

Every field is checked once, at construction; a bad value raises `mjilc.ConfigError` (a `ValueError`)
naming the field, the value and its unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import finite, require
from .feedback import PAPER_KD, PAPER_KP, PAPER_T, PD, PID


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


def _gain(name: str, value: Any, unit: str, *, nonnegative: bool = False) -> float | tuple[float, ...]:
    """A gain: a finite number (the same for every joint) or a non-empty tuple of them (one per joint)."""
    if np.ndim(value) == 0:
        out: float | tuple[float, ...] = finite(name, value, unit)
        vals: tuple[float, ...] = (out,)
        shown = repr(out)
    else:
        vals = tuple(finite(f"{name}[{i}]", v, unit) for i, v in enumerate(np.asarray(value, dtype=object).ravel()))
        require(len(vals) >= 1, f"{name} must be a number or a non-empty sequence, got {value!r} {unit}")
        out = vals
        shown = repr(list(vals))
    if nonnegative:
        require(all(v >= 0 for v in vals), f"{name} must be >= 0, got {shown} {unit}; 0 is the paper's PD")
    return out


def _floats(name: str, value: Any) -> tuple[float, ...] | None:
    return None if value is None else tuple(finite(f"{name}[{i}]", v, "") for i, v in enumerate(value))


@dataclass(frozen=True)
class ControllerDesign:
    """The feedback controller of any robot: a discrete PID at sample time T (the paper's PD of eq. 31 is ki = 0).

    It also holds the feed-forward inertia of eq. 32 and, for gains chosen by a design rule, how they were chosen.

    F(z) = K_P + (K_D/T)(z - 1)/z (+ K_I T z/(z - 1)) on the control error, per joint (`mjilc.controllers`);
    F_f(z) = J*(z - 1)^2/(T^2 z^2) on the reference for the single joint (eq. 32).

    `controller()` is the `PD` when ki is the number 0 (the paper's loop) and a `PID` otherwise (per-joint gains
    are always a PID, whose integral part can be preloaded with the gravity torque). The positional order
    (kp, kd, T, J_ff, ki) is that of the former `ControllerParams`; `ControllerParams` and
    `mjilc.arm_control.PIDDesign` are this class under their former names.

    Parameters
    ----------
    kp : float or tuple of float, default 12.7
        Proportional gain K_P [N m/rad]: a number (the same for every joint) or one per joint.
    kd : float or tuple of float, default 0.4
        Derivative gain K_D [N m s/rad], a number or one per joint.
    T : float, default 0.01
        Sample time [s], > 0.
    J_ff : float or None, default None
        J* of eq. 32 [kg m^2], >= 0; None means "equal to the plant's J".
    ki : float or tuple of float, default 0.0
        Integral gain K_I [N m/(rad s)], >= 0, a number or one per joint; 0 is the paper's PD.
    inertia : tuple of float or None, default None
        Design rule: m_j = M̂(q0)_jj [kg m^2] (`mjilc.arm_control.design_pid`, docs/arm.md); None for gains given
        directly (the paper's).
    bandwidth : tuple of float or None, default None
        Design rule: w_j [rad/s].
    damping_ratio : tuple of float or None, default None
        Design rule: zeta_j [-].
    spectral_radius : float or None, default None
        Design rule: the spectral radius of the sampled linearised loop [-].

    Raises
    ------
    mjilc.ConfigError
        If a gain is not finite (ki negative), T <= 0, J_ff < 0, or per-joint gains have different lengths.

    Examples
    --------
    >>> from mjilc import ControllerParams
    >>> c = ControllerParams()  # the paper's PD at T = 0.01 s
    >>> c.kp, c.kd, c.T, type(c.controller()).__name__
    (12.7, 0.4, 0.01, 'PD')
    >>> type(ControllerParams(ki=1.0).controller()).__name__
    'PID'
    >>> ControllerParams(T=0.0)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: T must be > 0, got 0.0 s; the paper's loop runs at T = 0.01 s
    """

    kp: float | tuple[float, ...] = PAPER_KP  # proportional gain K_P [N m/rad]
    kd: float | tuple[float, ...] = PAPER_KD  # derivative gain K_D [N m s/rad]
    T: float = PAPER_T  # sample time [s]
    J_ff: float | None = None  # feed-forward inertia J* [kg m^2]; None = the plant's J
    ki: float | tuple[float, ...] = 0.0  # integral gain K_I [N m/(rad s)]; 0 = the paper's PD
    inertia: tuple[float, ...] | None = None  # design rule: m_j = M̂(q0)_jj [kg m^2]
    bandwidth: tuple[float, ...] | None = None  # design rule: w_j [rad/s]
    damping_ratio: tuple[float, ...] | None = None  # design rule: zeta_j
    spectral_radius: float | None = None  # design rule: rho of the sampled linearised loop

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", _gain("kp", self.kp, "N m/rad"))
        object.__setattr__(self, "kd", _gain("kd", self.kd, "N m s/rad"))
        object.__setattr__(self, "T", finite("T", self.T, "s"))
        require(self.T > 0, f"T must be > 0, got {self.T!r} s; the paper's loop runs at T = 0.01 s")
        object.__setattr__(self, "ki", _gain("ki", self.ki, "N m/(rad s)", nonnegative=True))
        if self.J_ff is not None:
            object.__setattr__(self, "J_ff", finite("J_ff", self.J_ff, "kg m^2"))
            require(self.J_ff >= 0, f"J_ff must be >= 0 (or None for the plant's J), got {self.J_ff!r} kg m^2")
        lengths = {len(g) for g in (self.kp, self.kd, self.ki) if isinstance(g, tuple)}
        require(len(lengths) <= 1, f"per-joint gains of different lengths {sorted(lengths)}; give n values each")
        for name in ("inertia", "bandwidth", "damping_ratio"):
            object.__setattr__(self, name, _floats(name, getattr(self, name)))
        if self.spectral_radius is not None:
            object.__setattr__(self, "spectral_radius", finite("spectral_radius", self.spectral_radius, ""))

    @property
    def per_joint(self) -> bool:
        """True when a gain is given per joint (a tuple), False when every gain is one number."""
        return any(isinstance(g, tuple) for g in (self.kp, self.kd, self.ki))

    @property
    def integral(self) -> bool:
        """True for a PID (ki per joint or a non-zero number), False for the paper's PD (ki = 0)."""
        return isinstance(self.ki, tuple) or self.ki != 0

    def controller(self) -> PD:
        """A fresh `PD` (ki = 0) or `PID` with these gains (its own filter memory)."""
        return PID(self.kp, self.kd, self.ki, self.T) if self.integral else PD(self.kp, self.kd, self.T)

    def feedforward_inertia(self, joint: JointParams) -> float:
        """J* of eq. 32: `J_ff`, or the plant's J when `J_ff` is None."""
        return joint.J if self.J_ff is None else self.J_ff

    def describe(self) -> dict:
        """The design rule and its gains when the gains came from one (the former `PIDDesign.describe`), else
        the gains, T and J_ff."""
        if self.inertia is None:
            lst = lambda g: list(g) if isinstance(g, tuple) else g  # noqa: E731
            return {"kind": "pid" if self.integral else "pd", "kp": lst(self.kp), "kd": lst(self.kd),
                    "ki": lst(self.ki), "T": self.T, "J_ff": self.J_ff}
        return {"rule": "m_j (s + w)(s^2 + 2 zeta w s + w^2), m_j = M(q0)_jj with armature",
                **{k: list(getattr(self, k)) for k in ("inertia", "bandwidth", "damping_ratio", "kp", "kd", "ki")},
                "T": self.T, "spectral_radius": self.spectral_radius}


ControllerParams = ControllerDesign  # former name (the single joint's PD/PID and eq. 32), kept for old callers


__all__ = ["ControllerDesign", "ControllerParams", "JointParams"]
