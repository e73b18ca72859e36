"""The feedback laws: the discrete PD of eq. 31 and a PID with its integral part recorded (`mjilc.core` states
the contract; `mjilc.control.feedforward` re-exports both, `ControllerDesign` below makes them from a design).

PD (eq. 31), F(z) = K_P + (K_D/T)(z - 1)/z on the control error e_c:

    u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]),           e_c[-1] = 0,  u_I = 0.

PID: the PD plus an integral part, backward Euler (the integral responds to e_c[n] at sample n):

    u_I[n]  = u_I[n-1] + K_I T e_c[n],                           u_I[-1] = the preload (default 0),
    u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]) + u_I[n].

With K_I = 0 and no preload the PID is the PD to the last bit (u_fb + 0.0 is exact). Gains are per joint:
a float (the same for every joint) or a sequence of n values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import finite, require
from ..model.edge import joint_value
from ..model.joint import JointParams  # noqa: F401 (re-exported: the former mjilc.control.feedback held it)

__all__ = ["ControllerDesign", "ControllerParams", "JointParams", "PAPER_KD", "PAPER_KP", "PAPER_T", "PD", "PID"]

# The paper's loop (Section 6), typed once: `ControllerDesign` reads its defaults from here
PAPER_KP = 12.7  # proportional gain K_P [N m/rad]
PAPER_KD = 0.4  # derivative gain K_D [N m s/rad]
PAPER_T = 0.01  # sample time [s]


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
    return joint_value(np.full(n, value), n)  # a float for one joint (the edge, mjilc.model.edge)


class PD:
    """The discrete PD of eq. 31 (module docstring): u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]).

    Parameters
    ----------
    kp : float or sequence of float, default 12.7
        Proportional gain K_P [N m/rad], one number or one per joint.
    kd : float or sequence of float, default 0.4
        Derivative gain K_D [N m s/rad], one number or one per joint.
    T : float, default 0.01
        Sample time [s], > 0.

    Raises
    ------
    mjilc.ConfigError
        If a gain is not finite, T <= 0, or per-joint gains have different lengths.

    Examples
    --------
    >>> from mjilc import PD
    >>> pd = PD(kp=2.0, kd=0.1, T=0.01)
    >>> pd.reset(1)  # one joint, e_c[-1] = 0
    >>> u_fb, u_I = pd.step(0.01)  # 2.0 * 0.01 + (0.1/0.01) * 0.01
    >>> round(u_fb, 6), u_I
    (0.12, 0.0)
    >>> round(pd.step(0.01)[0], 6)  # the derivative part is gone once e_c is constant
    0.02
    """

    def __init__(self, kp: Any = PAPER_KP, kd: Any = PAPER_KD, T: float = PAPER_T):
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
        self._prev = joint_value(np.zeros(n_joints), n_joints)

    def step(self, e_c: Any) -> tuple[Any, Any]:
        """u_fb = K_P e_c + (K_D/T)(e_c - e_c[-1]) for the control error e_c [rad]; returns (u_fb, u_I = 0) [N m]."""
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
        """JSON-able: {"kind": "pd", kp, kd, T}."""
        return {"kind": "pd", "kp": self.kp, "kd": self.kd, "T": self.T}


class PID(PD):
    """The PD plus a backward-Euler integral part u_I, recorded by the loop (module docstring).

    u_I[n] = u_I[n-1] + K_I T e_c[n];  u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]) + u_I[n].
    `reset(n, integral)` preloads u_I[-1] (e.g. the learner's gravity torque at the start pose, so that each trial
    starts at rest in the same state).

    Parameters
    ----------
    kp : float or sequence of float, default 12.7
        Proportional gain K_P [N m/rad], one number or one per joint.
    kd : float or sequence of float, default 0.4
        Derivative gain K_D [N m s/rad], one number or one per joint.
    ki : float or sequence of float, default 0.0
        Integral gain K_I [N m/(rad s)], one number or one per joint.
    T : float, default 0.01
        Sample time [s], > 0.

    Raises
    ------
    mjilc.ConfigError
        If a gain is not finite, T <= 0, per-joint gains have different lengths, or (in `reset`) the integral
        preload is not n finite values.

    Examples
    --------
    >>> from mjilc import PID
    >>> pid = PID(kp=2.0, kd=0.1, ki=1.0, T=0.01)
    >>> pid.reset(1)
    >>> u_fb, u_I = pid.step(0.01)  # u_I = 1.0 * 0.01 * 0.01
    >>> round(u_fb, 6), round(u_I, 6)
    (0.1201, 0.0001)
    >>> pid.reset(1, integral=[0.5])  # preload u_I[-1] = 0.5 N m
    >>> round(pid.step(0.0)[1], 6)
    0.5
    """

    def __init__(self, kp: Any = PAPER_KP, kd: Any = PAPER_KD, ki: Any = 0.0,
                 T: float = PAPER_T):
        self.ki = _gains("ki", ki, "N m/(rad s)")
        super().__init__(kp, kd, T)

    def reset(self, n_joints: int, integral: Any = None) -> None:
        super().reset(n_joints)
        self._ki_T = _per_joint("ki", self.ki, n_joints) * self.T
        if integral is None:
            self._I = joint_value(np.zeros(n_joints), n_joints)
        else:
            I0 = np.asarray(integral, dtype=float).reshape(-1)
            require(I0.size == n_joints and bool(np.all(np.isfinite(I0))),
                    f"integral preload must be {n_joints} finite values, got {integral!r}")
            self._I = joint_value(I0, n_joints)

    def lockstep_gains(self) -> tuple[Any, Any, Any, Any] | None:
        if type(self).step is not PID.step:
            return None
        return self._kp, self._kd_T, self._ki_T, self._I

    def step(self, e_c: Any) -> tuple[Any, Any]:
        """u_I += K_I T e_c, u_fb = K_P e_c + (K_D/T)(e_c - e_c[-1]) + u_I; returns (u_fb, u_I) [N m]."""
        self._I = self._I + self._ki_T * e_c
        fb = self._kp * e_c + self._kd_T * (e_c - self._prev) + self._I
        self._prev = e_c
        return fb, self._I

    def describe(self) -> dict:
        """JSON-able: {"kind": "pid", kp, kd, ki, T}."""
        return {"kind": "pid", "kp": self.kp, "kd": self.kd, "ki": self.ki, "T": self.T}


# The controller's design (formerly mjilc.control.feedback): the PD/PID of any robot and eq. 32's J_ff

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

    F(z) = K_P + (K_D/T)(z - 1)/z (+ K_I T z/(z - 1)) on the control error, per joint (`mjilc.control.feedforward`);
    F_f(z) = J*(z - 1)^2/(T^2 z^2) on the reference for the single joint (eq. 32).

    `controller()` is the `PD` when ki is the number 0 (the paper's loop) and a `PID` otherwise (per-joint gains
    are always a PID, whose integral part can be preloaded with the gravity torque). The positional order
    (kp, kd, T, J_ff, ki) is that of the former `ControllerParams`; `ControllerParams` and
    `mjilc.control.design.PIDDesign` are this class under their former names.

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
        Design rule: m_j = M̂(q0)_jj [kg m^2] (`mjilc.control.design.design_pid`, docs/arm.md); None for gains given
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

