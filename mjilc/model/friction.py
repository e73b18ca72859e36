"""Plant friction: what the joint really does, as opposed to the learner's friction models (`mjilc.learning.friction_model`).

Three frozen, validated descriptions of the friction torque tau_F(v) [N m] of a joint at velocity v [rad/s]:

  Coulomb(fc, fv)                    tau_F = f_c sign(v) + f_v v                      (paper eq. 28, the default)
  Stribeck(fc, fs, vs, fv)           tau_F = (f_c + (f_s - f_c) e^{-(v/v_s)^2}) sign(v) + f_v v   (eq. 6)
  AsymmetricCoulomb(fc_pos, fc_neg, fv)  tau_F = f_c+ (v > 0), -f_c- (v < 0), plus f_v v
  LuGre(fc, fs, vs, sigma0, sigma1, sigma2)  dynamic: a bristle state z (docs/lugre.md); the curves here
                                     are its steady sliding friction g(v) sign(v) + sigma2 v

With the joint at rest it sticks while the applied torque u lies in the breakaway band
-breakaway(-1) <= u <= breakaway(+1), and otherwise breaks away in the direction of u. The breakaway level
in direction s is the limit of |tau_F(v) - f_v v| as v -> 0 from that side: f_c (Coulomb), f_s (Stribeck),
f_c+ or f_c- (asymmetric). While moving in direction s, J v' = u - tau_F(v) (eq. 28 with eq. 6).

`torque(v)` is the kinetic curve with sign(0) = 0 (what plots draw as the "true friction" and learned models
are compared against); `branch(s)` is the same curve on the side s extended smoothly through v = 0 (what an
integrator needs while the joint moves in direction s).

One sign convention everywhere: tau_F is the friction torque the joint must overcome, positive moving
positive, so a joint obeys J v' = u - tau_F(v) (an arm: M(q) qdd + h(q, qd) = tau - tau_F(qd), per joint). A
plant's read-out `friction_torque` (MuJoCo's constraint force) is the torque friction exerts on the joint, -tau_F.

An arm has one law per joint: `PerJointFriction(laws)`, a tuple of these (the former `ArmFriction`,
`FrictionTable`, `Drive`'s fc_pos/fc_neg/damping and `ArmParams.friction_torque`, docs/architecture.md).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numpy as np

from ..errors import ConfigError, finite, require
from .joint import JointParams


def _direction(direction: int) -> int:
    require(direction in (1, -1) and not isinstance(direction, bool),
            f"direction must be +1 (positive motion) or -1 (negative motion), got {direction!r}")
    return int(direction)


def _scalar_or_array(v, out: np.ndarray):
    return float(out) if np.ndim(v) == 0 else out


class PlantFriction(abc.ABC):
    """The friction of a plant: tau_F(v) [N m] at v [rad/s] and the breakaway levels at rest [N m].

    An abstract base (`abc.ABC`): it takes no parameters itself; its subclasses (`Coulomb`, `Stribeck`,
    `AsymmetricCoulomb`, `LuGre`) are frozen dataclasses whose fields are the law's parameters, and they provide
    `torque(v)`, `breakaway(direction)`, `branch(direction)` and `joint_params(J)`. The sign convention:
    J x'' = u - tau_F(x').

    Examples
    --------
    >>> from mjilc import Coulomb, PlantFriction
    >>> law = Coulomb(fc=0.2, fv=0.01)
    >>> isinstance(law, PlantFriction)
    True
    >>> law.sticks(0.15), law.sticks(0.25)  # inside / outside the breakaway band [-0.2, 0.2] N m
    (True, False)
    >>> law.describe()
    {'kind': 'coulomb', 'fc': 0.2, 'fv': 0.01}
    """

    kind: ClassVar[str]
    fv: float

    @abc.abstractmethod
    def torque(self, v):
        """tau_F(v) [N m] for a float or array v [rad/s]; 0 at v = 0 (sign(0) = 0)."""

    @abc.abstractmethod
    def breakaway(self, direction: int) -> float:
        """The level [N m] |u| must exceed, from rest, to move in `direction` (+1 or -1)."""

    @abc.abstractmethod
    def branch(self, direction: int) -> Callable[[float], float]:
        """tau_F on the side `direction` of v = 0, a smooth scalar function of all real v [rad/s] -> [N m];
        branch(s)(0) = s breakaway(s)."""

    @abc.abstractmethod
    def joint_params(self, J: float) -> JointParams:
        """The Coulomb-viscous summary as `JointParams(J, fc, fv)`: f_c the kinetic (large-speed) Coulomb level
        (the mean of f_c+ and f_c- for the asymmetric model), f_v the viscous coefficient."""

    def describe(self) -> dict:
        """JSON-able: {"kind": ..., and every field}."""
        return {"kind": self.kind, **asdict(self)}  # type: ignore[call-overload]

    def sticks(self, torque: float) -> bool:
        """True when the joint at rest stays at rest under `torque` [N m] (inside the breakaway band)."""
        return -self.breakaway(-1) <= torque <= self.breakaway(1)


def _magnitude(name: str, value, unit: str, why: str) -> float:
    value = finite(name, value, unit)
    require(value >= 0, f"{name} must be >= 0, got {value!r} {unit}; {why}")
    return value


_FV_WHY = "viscous friction is dissipative"


@dataclass(frozen=True)
class Coulomb(PlantFriction):
    """Coulomb and viscous friction (paper eq. 28-29): tau_F = f_c sign(v) + f_v v; stuck while |u| <= f_c.

    Parameters
    ----------
    fc : float, default 0.2
        Coulomb friction f_c [N m], >= 0 (the paper's, typed once in `JointParams`).
    fv : float, default 0.01
        Viscous friction f_v [N m s/rad], >= 0.

    Raises
    ------
    mjilc.ConfigError
        If fc or fv is negative or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import Coulomb
    >>> Coulomb().torque(np.array([-1.0, 0.0, 1.0]))  # -f_c - f_v, 0 (sign(0) = 0), f_c + f_v [N m]
    array([-0.21,  0.  ,  0.21])
    >>> Coulomb(fc=0.3).breakaway(+1)
    0.3
    """

    kind: ClassVar[str] = "coulomb"
    fc: float = JointParams.fc  # Coulomb friction f_c [N m] (the paper's, typed once in `JointParams`)
    fv: float = JointParams.fv  # viscous friction f_v [N m s/rad]

    def __post_init__(self) -> None:
        object.__setattr__(self, "fc", _magnitude("fc", self.fc, "N m", "Coulomb friction is a magnitude"))
        object.__setattr__(self, "fv", _magnitude("fv", self.fv, "N m s/rad", _FV_WHY))

    @classmethod
    def from_joint(cls, params: JointParams) -> Coulomb:
        """The friction `JointParams` describes: Coulomb(params.fc, params.fv)."""
        return cls(params.fc, params.fv)

    def torque(self, v):
        a = np.asarray(v, dtype=float)
        return _scalar_or_array(v, self.fc * np.sign(a) + self.fv * a)

    def breakaway(self, direction: int) -> float:
        _direction(direction)
        return self.fc

    def branch(self, direction: int) -> Callable[[float], float]:
        c, fv = _direction(direction) * self.fc, self.fv
        return lambda v: c + fv * v

    def joint_params(self, J: float) -> JointParams:
        return JointParams(J=J, fc=self.fc, fv=self.fv)

    # the band of a static Coulomb law, as `AsymmetricCoulomb` names it (fc_pos = fc_neg = f_c, no offset)
    @property
    def fc_pos(self) -> float:
        """f_c [N m]: the level moving positive."""
        return self.fc

    @property
    def fc_neg(self) -> float:
        """f_c [N m]: the magnitude of the level moving negative."""
        return self.fc

    @property
    def symmetric(self) -> float:
        """f_c [N m]: the half-width of the breakaway band."""
        return self.fc

    @property
    def offset(self) -> float:
        """0 [N m]: the band is centred on zero torque."""
        return 0.0


@dataclass(frozen=True)
class Stribeck(PlantFriction):
    """Static friction with the Stribeck effect (paper eq. 6, the static LuGre model).

    tau_F(v) = (f_c + (f_s - f_c) e^{-(v/v_s)^2}) sign(v) + f_v v,

    stuck at rest while |u| <= f_s (the breakaway level), f_s >= f_c. f_s = f_c is Coulomb friction.

    Parameters
    ----------
    fc : float, default 0.2
        Coulomb (kinetic) friction f_c [N m], >= 0.
    fs : float, default 0.3
        Static (breakaway) friction f_s [N m], >= fc.
    vs : float, default 0.1
        Stribeck velocity v_s [rad/s], > 0.
    fv : float, default 0.01
        Viscous friction f_v [N m s/rad], >= 0.

    Raises
    ------
    mjilc.ConfigError
        If a value is not finite, fc or fv is negative, fs < fc or vs <= 0.

    Examples
    --------
    >>> from mjilc import Stribeck
    >>> law = Stribeck()
    >>> round(law.torque(0.1), 4)  # (0.2 + 0.1 e^{-1}) + 0.01 * 0.1
    0.2378
    >>> law.breakaway(+1), law.level(0.0)  # f_s at rest
    (0.3, 0.3)
    """

    kind: ClassVar[str] = "stribeck"
    fc: float = JointParams.fc  # Coulomb (kinetic) friction f_c [N m]
    fs: float = 0.3  # static (breakaway) friction f_s [N m]
    vs: float = 0.1  # Stribeck velocity v_s [rad/s]
    fv: float = JointParams.fv  # viscous friction f_v [N m s/rad]

    def __post_init__(self) -> None:
        object.__setattr__(self, "fc", _magnitude("fc", self.fc, "N m", "Coulomb friction is a magnitude"))
        object.__setattr__(self, "fs", finite("fs", self.fs, "N m"))
        object.__setattr__(self, "vs", finite("vs", self.vs, "rad/s"))
        object.__setattr__(self, "fv", _magnitude("fv", self.fv, "N m s/rad", _FV_WHY))
        require(self.fs >= self.fc, f"fs must be >= fc = {self.fc!r} N m, got {self.fs!r} N m; the breakaway "
                                    "(static) level is at least the Coulomb level (fs = fc is plain Coulomb)")
        require(self.vs > 0, f"vs must be > 0, got {self.vs!r} rad/s; the Stribeck velocity sets how fast "
                             "friction falls from fs to fc")

    def level(self, v: float) -> float:
        """The friction magnitude f_c + (f_s - f_c) e^{-(v/v_s)^2} [N m] at v [rad/s] (f_s at rest)."""
        w = v / self.vs
        return self.fc + (self.fs - self.fc) * math.exp(-w * w)

    def torque(self, v):
        a = np.asarray(v, dtype=float)
        mag = self.fc + (self.fs - self.fc) * np.exp(-np.square(a / self.vs))
        return _scalar_or_array(v, mag * np.sign(a) + self.fv * a)

    def breakaway(self, direction: int) -> float:
        _direction(direction)
        return self.fs

    def branch(self, direction: int) -> Callable[[float], float]:
        s = float(_direction(direction))
        c, d, k, fv, exp = s * self.fc, s * (self.fs - self.fc), 1.0 / self.vs, self.fv, math.exp
        return lambda v: c + d * exp(-(v * k) * (v * k)) + fv * v

    def joint_params(self, J: float) -> JointParams:
        return JointParams(J=J, fc=self.fc, fv=self.fv)


@dataclass(frozen=True)
class AsymmetricCoulomb(PlantFriction):
    """Direction-dependent Coulomb friction: tau_F = f_c+ (v > 0), -f_c- (v < 0), 0 (v = 0), plus f_v v.

    At rest the joint breaks away positive only if u > f_c+ and negative only if u < -f_c-. Equivalently:
    symmetric Coulomb friction of level (f_c+ + f_c-)/2 plus a constant torque (f_c+ - f_c-)/2 that opposes
    positive u, both at rest and in motion (that is how MuJoCo emulates it).

    Parameters
    ----------
    fc_pos : float, default 0.25
        Coulomb friction when moving positive, f_c+ [N m], >= 0.
    fc_neg : float, default 0.15
        Coulomb friction when moving negative, f_c- [N m], a magnitude >= 0 (the friction is -fc_neg).
    fv : float, default 0.01
        Viscous friction f_v [N m s/rad], >= 0.

    Raises
    ------
    mjilc.ConfigError
        If a value is negative or not finite.

    Examples
    --------
    >>> from mjilc import AsymmetricCoulomb
    >>> law = AsymmetricCoulomb(fc_pos=0.25, fc_neg=0.15, fv=0.01)
    >>> law.torque(1.0), law.torque(-1.0)
    (0.26, -0.16)
    >>> law.symmetric, law.offset  # the band's half-width and centre [N m]
    (0.2, 0.05)
    >>> law.sticks(0.2), law.sticks(-0.2)  # the band is [-0.15, 0.25] N m
    (True, False)
    """

    kind: ClassVar[str] = "asymmetric"
    fc_pos: float = 0.25  # Coulomb friction when moving positive f_c+ [N m]
    fc_neg: float = 0.15  # Coulomb friction when moving negative f_c- [N m] (a magnitude)
    fv: float = JointParams.fv  # viscous friction f_v [N m s/rad]

    def __post_init__(self) -> None:
        object.__setattr__(self, "fc_pos", _magnitude("fc_pos", self.fc_pos, "N m", "Coulomb friction is a magnitude"))
        object.__setattr__(self, "fc_neg", _magnitude("fc_neg", self.fc_neg, "N m", "Coulomb friction is a "
                                                      "magnitude (the friction moving negative is -fc_neg)"))
        object.__setattr__(self, "fv", _magnitude("fv", self.fv, "N m s/rad", _FV_WHY))

    @property
    def symmetric(self) -> float:
        """(f_c+ + f_c-)/2 [N m]: the half-width of the breakaway band."""
        return 0.5 * (self.fc_pos + self.fc_neg)

    @property
    def offset(self) -> float:
        """(f_c+ - f_c-)/2 [N m]: the centre of the breakaway band, the friction's constant part in motion."""
        return 0.5 * (self.fc_pos - self.fc_neg)

    def torque(self, v):
        a = np.asarray(v, dtype=float)
        coulomb = np.where(a > 0, self.fc_pos, np.where(a < 0, -self.fc_neg, 0.0))
        return _scalar_or_array(v, coulomb + self.fv * a)

    def breakaway(self, direction: int) -> float:
        return self.fc_pos if _direction(direction) > 0 else self.fc_neg

    def branch(self, direction: int) -> Callable[[float], float]:
        c, fv = (self.fc_pos if _direction(direction) > 0 else -self.fc_neg), self.fv
        return lambda v: c + fv * v

    def joint_params(self, J: float) -> JointParams:
        return JointParams(J=J, fc=self.symmetric, fv=self.fv)


@dataclass(frozen=True)
class LuGre(PlantFriction):
    """The LuGre dynamic friction model (Canudas de Wit et al. 1995; MuJoCo's native `dcmotor ... lugre=`):

    z' = v - sigma0 |v| z / g(v),   g(v) = f_c + (f_s - f_c) e^{-(v/v_s)^2},
    tau_F = sigma0 z + sigma1 z' + sigma2 v,

    with z the bristle deflection [rad]. Unlike the static models, tau_F depends on the state z as well as on
    v, so it needs a plant that carries z (`mjilc.plants.lugre.LuGreJoint`, `MujocoJoint`); docs/lugre.md has
    the derivation of the default parameters for the paper's joint and the passivity discussion.

    The static descriptions below are the steady-sliding limit (z' = 0, z = g(v) sign(v)/sigma0):
    `torque(v)` = g(v) sign(v) + sigma2 v, the Stribeck curve with f_v = sigma2; `breakaway` is f_s, the
    level the joint breaks away at under a slowly rising torque (pre-sliding displacement before it).

    Parameters
    ----------
    fc : float, default 0.2
        Coulomb (kinetic) friction f_c [N m], > 0.
    fs : float, default 0.3
        Static (breakaway) friction f_s [N m], >= fc.
    vs : float, default 0.1
        Stribeck velocity v_s [rad/s], > 0.
    sigma0 : float, default 2000.0
        Bristle stiffness sigma_0 [N m/rad], > 0: f_c/sigma0 = 1e-4 rad of pre-sliding.
    sigma1 : float, default 8.66
        Bristle damping sigma_1 [N m s/rad], >= 0: damping ratio 0.9998 at J = 0.0094 kg m^2 (docs/lugre.md).
    sigma2 : float, default 0.01
        Viscous friction sigma_2 [N m s/rad], >= 0 (the paper's f_v).

    Raises
    ------
    mjilc.ConfigError
        If a value is not finite, fc <= 0, fs < fc, vs <= 0, sigma0 <= 0, or sigma1 or sigma2 is negative.

    Examples
    --------
    >>> from mjilc import LuGre
    >>> law = LuGre()
    >>> round(law.torque(1.0), 4)  # steady sliding: g(1) + sigma2 = 0.2 + 0.1 e^{-100} + 0.01
    0.21
    >>> law.breakaway(+1), round(law.damping_ratio(0.0094), 4)
    (0.3, 0.9998)
    >>> law.passive()  # sigma2 > sigma1 (f_s - f_c)/f_c fails: sufficient only (docs/lugre.md)
    False
    """

    kind: ClassVar[str] = "lugre"
    fc: float = JointParams.fc  # Coulomb (kinetic) friction f_c [N m]
    fs: float = Stribeck.fs  # static (breakaway) friction f_s [N m]
    vs: float = Stribeck.vs  # Stribeck velocity v_s [rad/s]
    sigma0: float = 2000.0  # bristle stiffness sigma_0 [N m/rad]: f_c/sigma0 = 1e-4 rad of pre-sliding
    sigma1: float = 8.66  # bristle damping sigma_1 [N m s/rad]: damping ratio 0.9998 at J = 0.0094 (docs/lugre.md)
    sigma2: float = JointParams.fv  # viscous friction sigma_2 [N m s/rad] (the paper's f_v)

    def __post_init__(self) -> None:
        object.__setattr__(self, "fc", _magnitude("fc", self.fc, "N m", "Coulomb friction is a magnitude"))
        object.__setattr__(self, "fs", finite("fs", self.fs, "N m"))
        object.__setattr__(self, "vs", finite("vs", self.vs, "rad/s"))
        require(self.fc > 0, f"fc must be > 0 for LuGre friction, got {self.fc!r} N m; the bristle relaxation "
                             "sigma0 |v| z / g(v) divides by the friction level")
        require(self.fs >= self.fc, f"fs must be >= fc = {self.fc!r} N m, got {self.fs!r} N m; the breakaway "
                                    "(static) level is at least the Coulomb level (fs = fc: no Stribeck dip)")
        require(self.vs > 0, f"vs must be > 0, got {self.vs!r} rad/s; the Stribeck velocity sets how fast "
                             "friction falls from fs to fc")
        s0 = finite("sigma0", self.sigma0, "N m/rad")
        require(s0 > 0, f"sigma0 must be > 0, got {self.sigma0!r} N m/rad; the bristle stiffness sets the "
                        "pre-sliding displacement fc/sigma0 (e.g. 2000 for 1e-4 rad at fc = 0.2 N m)")
        object.__setattr__(self, "sigma0", s0)
        for name, why in (("sigma1", "bristle damping is dissipative (e.g. 2 sqrt(J sigma0) for critical)"),
                          ("sigma2", _FV_WHY)):
            object.__setattr__(self, name, _magnitude(name, getattr(self, name), "N m s/rad", why))

    @property
    def fv(self) -> float:  # type: ignore[override]
        """The viscous coefficient f_v = sigma2 [N m s/rad]."""
        return self.sigma2

    def level(self, v):
        """g(v) = f_c + (f_s - f_c) e^{-(v/v_s)^2} [N m] for a float or array v [rad/s]."""
        a = np.asarray(v, dtype=float)
        return _scalar_or_array(v, self.fc + (self.fs - self.fc) * np.exp(-np.square(a / self.vs)))

    def steady_z(self, v):
        """The bristle deflection of steady sliding at v [rad/s]: g(v) sign(v)/sigma0 [rad]."""
        a = np.asarray(v, dtype=float)
        return _scalar_or_array(v, self.level(a) * np.sign(a) / self.sigma0)

    def damping_ratio(self, J: float) -> float:
        """The bristles' damping ratio near rest, (sigma1 + sigma2) / (2 sqrt(J sigma0)), for inertia J [kg m^2]:
        linearised at |v| -> 0, J x'' + (sigma1 + sigma2) x' + sigma0 x = u."""
        return (self.sigma1 + self.sigma2) / (2.0 * math.sqrt(J * self.sigma0))

    def passive(self) -> bool:
        """The sufficient passivity condition sigma2 > sigma1 (f_s - f_c)/f_c (docs/lugre.md: not necessary)."""
        return self.sigma2 > self.sigma1 * (self.fs - self.fc) / self.fc

    @classmethod
    def for_joint(cls, J: float = JointParams.J, *, fc: float = JointParams.fc, fs: float = Stribeck.fs,
                  vs: float = Stribeck.vs, presliding: float = 1e-4, damping_ratio: float = 1.0,
                  sigma2: float = JointParams.fv) -> LuGre:
        """Parameters from physical choices (docs/lugre.md): sigma0 = f_c/presliding (the steady bristle
        deflection at f_c is `presliding` [rad]), sigma1 = 2 damping_ratio sqrt(J sigma0) - sigma2 (so the
        linearised bristle mode near rest has that damping ratio; 0 if sigma2 alone damps more), sigma2 the
        viscous coefficient."""
        J = finite("J", J, "kg m^2")
        require(J > 0, f"J must be > 0, got {J!r} kg m^2")
        d = finite("presliding", presliding, "rad")
        require(d > 0, f"presliding must be > 0, got {presliding!r} rad; e.g. 1e-4")
        zeta = finite("damping_ratio", damping_ratio)
        require(zeta > 0, f"damping_ratio must be > 0, got {damping_ratio!r}; 1 is critical")
        sigma0 = fc / d
        sigma1 = max(0.0, 2.0 * zeta * math.sqrt(J * sigma0) - sigma2)
        return cls(fc=fc, fs=fs, vs=vs, sigma0=sigma0, sigma1=sigma1, sigma2=sigma2)

    def torque(self, v):
        a = np.asarray(v, dtype=float)
        return _scalar_or_array(v, self.level(a) * np.sign(a) + self.sigma2 * a)

    def breakaway(self, direction: int) -> float:
        _direction(direction)
        return self.fs

    def branch(self, direction: int) -> Callable[[float], float]:
        s = float(_direction(direction))
        c, d, k, fv, exp = s * self.fc, s * (self.fs - self.fc), 1.0 / self.vs, self.sigma2, math.exp
        return lambda v: c + d * exp(-(v * k) * (v * k)) + fv * v

    def joint_params(self, J: float) -> JointParams:
        return JointParams(J=J, fc=self.fc, fv=self.sigma2)


def _levels(name: str, value, unit: str, n: int | None) -> tuple[float, ...]:
    """`value` (a float, or a sequence of n floats) as a tuple of finite floats >= 0."""
    arr = np.atleast_1d(np.asarray(value, dtype=object))
    if arr.ndim != 1 or arr.size == 0:
        raise ConfigError(f"{name} must be a number or a 1-D sequence (one value per joint), got {value!r}")
    out = tuple(finite(f"{name}[{i}]", v, unit) for i, v in enumerate(arr))
    if n is not None and len(out) != n:
        raise ConfigError(f"{name} has {len(out)} values but the arm has {n} joints (from fv); give one per joint")
    for i, v in enumerate(out):
        require(v >= 0, f"{name}[{i}] must be >= 0, got {v!r} {unit}; friction levels are magnitudes")
    return out


#: the laws with a fixed Coulomb band [-f_c-, f_c+] plus viscous friction: what the arm plants simulate
STATIC_COULOMB: tuple[type[PlantFriction], ...] = (Coulomb, AsymmetricCoulomb)


@dataclass(frozen=True)
class PerJointFriction:
    """The friction of an n-joint robot: one `PlantFriction` law per joint, `laws[i]` for joint i.

    tau_F,i(qd_i) = laws[i].torque(qd_i) (the module's one sign convention: M qdd + h = tau - tau_F). For the
    static Coulomb laws (`Coulomb`, `AsymmetricCoulomb`, what `MujocoArm` and `StickSlipArm` simulate) the
    per-joint band views `fv`, `fc_pos`, `fc_neg`, `frictionloss` = (f_c+ + f_c-)/2 and `offset` =
    (f_c+ - f_c-)/2 are defined; `from_levels(fv, fc_pos, fc_neg)` builds one `AsymmetricCoulomb` per joint
    (the former `ArmFriction(fv, fc_pos, fc_neg)` and `FrictionTable(fv, fc_pos, fc_neg)`).

    Parameters
    ----------
    laws : tuple of PlantFriction
        One law per joint, at least one (a single `PlantFriction` is one joint).

    Raises
    ------
    mjilc.ConfigError
        If there is no law or one is not a `PlantFriction`.

    Examples
    --------
    >>> from mjilc import Coulomb, PerJointFriction, Stribeck
    >>> two = PerJointFriction.from_levels(fv=(0.1, 0.2), fc_pos=(1.0, 2.0), fc_neg=(1.0, 1.0))
    >>> two.n_joints, two.laws[1]
    (2, AsymmetricCoulomb(fc_pos=2.0, fc_neg=1.0, fv=0.2))
    >>> two.laws[1].offset  # (f_c+ - f_c-)/2 [N m]
    0.5
    >>> PerJointFriction((Coulomb(), Stribeck())).n_joints
    2
    """

    laws: tuple[PlantFriction, ...]

    def __post_init__(self) -> None:
        laws = tuple(self.laws) if not isinstance(self.laws, PlantFriction) else (self.laws,)
        require(len(laws) >= 1, "PerJointFriction needs one friction law per joint, got none")
        for i, law in enumerate(laws):
            require(isinstance(law, PlantFriction), f"laws[{i}] must be a PlantFriction (Coulomb, Stribeck, "
                                                    f"AsymmetricCoulomb, LuGre), got {type(law).__name__}")
        object.__setattr__(self, "laws", laws)

    # --- named constructors --------------------------------------------------------------------------------

    @staticmethod
    def from_levels(fv, fc_pos, fc_neg) -> PerJointFriction:
        """One `AsymmetricCoulomb(fc_pos[i], fc_neg[i], fv[i])` per joint; each argument a float (one joint) or
        a sequence of n values >= 0: fv [N m s/rad], fc_pos [N m], fc_neg [N m] (a magnitude)."""
        v = _levels("fv", fv, "N m s/rad", None)
        hi = _levels("fc_pos", fc_pos, "N m", len(v))
        lo = _levels("fc_neg", fc_neg, "N m", len(v))
        return PerJointFriction(tuple(AsymmetricCoulomb(fc_pos=a, fc_neg=b, fv=c) for a, b, c in zip(hi, lo, v)))

    @staticmethod
    def none(n: int) -> PerJointFriction:
        """No friction on any of the n joints (the rigid body alone)."""
        return PerJointFriction.from_levels((0.0,) * n, (0.0,) * n, (0.0,) * n)

    @staticmethod
    def of(params) -> PerJointFriction:
        """The friction of a robot's drives (`ArmParams.friction`)."""
        return params.friction

    @staticmethod
    def viscous_only(params) -> PerJointFriction:
        """A robot's viscous friction, no Coulomb friction."""
        n = params.n_joints
        return PerJointFriction.from_levels(tuple(params.damping), (0.0,) * n, (0.0,) * n)

    @staticmethod
    def coerce(friction, n: int, *, table: PerJointFriction, robot: str = "the robot") -> PerJointFriction:
        """What the arm plants accept as `friction=`: "table" (`table`), "none", a `PerJointFriction`, a sequence
        of n `PlantFriction` laws, or any object with per-joint `fv`, `fc_pos`, `fc_neg`; the laws must be
        static Coulomb laws (`STATIC_COULOMB`) and there must be n of them."""
        why = f"friction must be 'table', 'none', one PlantFriction per joint or per-joint fv, fc_pos, fc_neg, " \
              f"got {friction!r}"
        if isinstance(friction, str):
            if friction not in ("table", "none"):
                raise ConfigError(why)
            out = table if friction == "table" else PerJointFriction.none(n)
        elif isinstance(friction, PerJointFriction):
            out = friction
        elif all(hasattr(friction, k) for k in ("fv", "fc_pos", "fc_neg")):
            out = PerJointFriction.from_levels(tuple(friction.fv), tuple(friction.fc_pos), tuple(friction.fc_neg))
        elif isinstance(friction, (tuple, list)) and all(isinstance(f, PlantFriction) for f in friction):
            out = PerJointFriction(tuple(friction))
        else:
            raise ConfigError(why)
        require(out.n_joints == n, f"friction has {out.n_joints} joints, {robot} has {n}; give one per joint")
        for i, law in enumerate(out.laws):
            require(isinstance(law, STATIC_COULOMB), f"joint {i}: {law.kind} friction is not simulated on an arm; "
                                                     "use coulomb or asymmetric (a fixed band plus viscous)")
        return out

    # --- views ---------------------------------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """The number of joints n, len(laws)."""
        return len(self.laws)

    def __len__(self) -> int:
        return len(self.laws)

    def __getitem__(self, i: int) -> PlantFriction:
        return self.laws[i]

    def __iter__(self):
        return iter(self.laws)

    def _static(self) -> tuple:
        bad = [f"{i}: {law.kind}" for i, law in enumerate(self.laws) if not isinstance(law, STATIC_COULOMB)]
        require(not bad, f"the band views (fv, fc_pos, fc_neg) need static Coulomb laws; joints {bad} are not")
        return self.laws

    @property
    def fv(self) -> tuple[float, ...]:
        """Viscous coefficient per joint [N m s/rad]."""
        return tuple(law.fv for law in self.laws)

    @property
    def fc_pos(self) -> tuple[float, ...]:
        """Coulomb level moving positive per joint [N m]."""
        return tuple(law.fc_pos for law in self._static())  # type: ignore[attr-defined]

    @property
    def fc_neg(self) -> tuple[float, ...]:
        """Coulomb magnitude moving negative per joint [N m]."""
        return tuple(law.fc_neg for law in self._static())  # type: ignore[attr-defined]

    @property
    def frictionloss(self) -> np.ndarray:
        """(f_c+ + f_c-)/2 per joint [N m]: the symmetric part (MuJoCo's frictionloss)."""
        return np.array([law.symmetric for law in self._static()])  # type: ignore[attr-defined]

    @property
    def offset(self) -> np.ndarray:
        """(f_c+ - f_c-)/2 per joint [N m]: the band's centre, the constant part of the friction in motion."""
        return np.array([law.offset for law in self._static()])  # type: ignore[attr-defined]

    def torque(self, qd):
        """tau_F [N m] per joint at qd [rad/s], shape (n,) or (N, n); 0 Coulomb part at qd_i = 0."""
        a = np.asarray(qd, dtype=float)
        require(a.ndim in (1, 2) and a.shape[-1] == self.n_joints,
                f"qd must have shape ({self.n_joints},) or (N, {self.n_joints}), got {a.shape}")
        return np.stack([np.asarray(law.torque(a[..., i])) for i, law in enumerate(self.laws)], axis=-1)

    def describe(self) -> dict:
        """JSON-able: per-joint fv, fc_pos, fc_neg lists for static Coulomb laws (the arm's summary, as before),
        else {"laws": [each law's describe()]}."""
        if all(isinstance(law, STATIC_COULOMB) for law in self.laws):
            return {"fv": list(self.fv), "fc_pos": list(self.fc_pos), "fc_neg": list(self.fc_neg)}
        return {"laws": [law.describe() for law in self.laws]}


KINDS: dict[str, type[PlantFriction]] = {"coulomb": Coulomb, "stribeck": Stribeck, "asymmetric": AsymmetricCoulomb,
                                         "lugre": LuGre}


def plant_friction(kind: str, **values: float) -> PlantFriction:
    """Build the friction model named `kind` ("coulomb", "stribeck", "asymmetric", "lugre") from its fields, e.g.
    plant_friction("stribeck", fc=0.2, fs=0.3, vs=0.1, fv=0.01). Every field of the model must be given."""
    require(kind in KINDS, f"plant friction must be one of {', '.join(KINDS)}; got {kind!r}")
    cls = KINDS[kind]
    names = [f.name for f in fields(cls)]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(f"{kind} friction has no field {unknown[0]!r}; its fields are {', '.join(names)}")
    missing = [n for n in names if n not in values]
    if missing:
        raise ConfigError(f"{kind} friction needs {', '.join(missing)} (fields: {', '.join(names)})")
    return cls(**values)


def as_plant_friction(friction: PlantFriction | None, params: JointParams) -> PlantFriction:
    """`friction`, or `Coulomb.from_joint(params)` for None; `ConfigError` for anything else."""
    if friction is None:
        return Coulomb.from_joint(params)
    if not isinstance(friction, PlantFriction):
        raise ConfigError(f"friction must be a PlantFriction (Coulomb, Stribeck, AsymmetricCoulomb, LuGre) or None, "
                          f"got {type(friction).__name__}")
    return friction


__all__ = [
    "KINDS",
    "AsymmetricCoulomb",
    "Coulomb",
    "LuGre",
    "PerJointFriction",
    "PlantFriction",
    "STATIC_COULOMB",
    "Stribeck",
    "as_plant_friction",
    "plant_friction",
]
