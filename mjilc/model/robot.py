"""Arm parameter tables: the PUMA 560 (Corke & Armstrong-Helouvry 1994) and a two-link planar arm.

Both are frozen, validated dataclasses; the MJCF assets (`assets/puma560.xml`, `assets/two_link.xml`) are
generated from them by `mjcf_text` (script `scripts/make_puma560_xml.py`) and the independent Pinocchio
model (`mjilc.plants.pinocchio`) is built from them directly. Sources and the facts used: docs/arm.md.

Conventions (both arms): standard (distal) Denavit-Hartenberg, the transform from frame i-1 to frame i is
Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); joint i turns about z_{i-1}; link i's centre of mass r_i and its inertia
I_i about the centre of mass are expressed in frame i. Gravity is 9.81 m/s^2 along -z of the base frame.

Joint friction (referred to the joint): one law per joint, `Drive.friction` (`mjilc.model.friction`, the one
sign convention M qdd + h = tau - tau_F): tau_F = f_v qd + f_c+ when qd > 0, f_v qd - f_c- when qd < 0; at rest
the joint stays stuck while the torque that would hold it lies in [-f_c-, f_c+].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from ..errors import ConfigError, finite, require
from .friction import AsymmetricCoulomb, Coulomb, PerJointFriction, PlantFriction
from .joint import JointParams
from .sensors import GaussianNoise, Sensor, check_sensor, puma560_encoders

GRAVITY = 9.81  # [m/s^2], along -z of the base frame
MAX_MASS_SCALE = 10.0  # a model error beyond 10x a link's mass is another robot, not an error
MUJOCO_MIN_MASS = 1e-15  # [kg]; MuJoCo's mjMINVAL, the smallest body mass it compiles for a moving body
RobotName = Literal["puma560", "two_link"]
ROBOTS: tuple[str, ...] = ("puma560", "two_link")


def _vec(name: str, value, n: int, unit: str) -> tuple[float, ...]:
    try:
        items = tuple(value)
    except TypeError:
        raise ConfigError(f"{name} must be a sequence of {n} numbers, got {value!r}") from None
    require(len(items) == n, f"{name} must have {n} entries, got {len(items)}: {items!r}")
    return tuple(finite(name, v, unit) for v in items)


@dataclass(frozen=True)
class Link:
    """One link: its DH row and its mass properties in frame i.

    d [m], a [m], alpha [rad]: the DH row (theta = q). mass [kg]; com (x, y, z) [m] in frame i; inertia
    (I_xx, I_yy, I_zz) [kg m^2] about the centre of mass, principal axes = frame i's axes.
    """

    d: float
    a: float
    alpha: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("d", "a", "alpha"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        m = finite("mass", self.mass, "kg")
        require(m >= 0, f"link mass must be >= 0, got {m!r} kg")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", _vec("com", self.com, 3, "m"))
        inertia = _vec("inertia", self.inertia, 3, "kg m^2")
        require(min(inertia) >= 0, f"principal inertias must be >= 0, got {inertia!r} kg m^2")
        object.__setattr__(self, "inertia", inertia)

    @property
    def consistent(self) -> bool:
        """True when the principal inertias satisfy the triangle inequality (A + B >= C for each ordering)."""
        a, b, c = self.inertia
        return a + b >= c and b + c >= a and a + c >= b


@dataclass(frozen=True)
class Drive:
    """A joint's drive train referred to the joint side.

    armature: reflected motor inertia G^2 Jm [kg m^2]; friction: the joint's friction law (`mjilc.model.friction`;
    the tables use `AsymmetricCoulomb(|G| Tc+, |G| |Tc-|, G^2 B)`: viscous f_v = G^2 B [N m s/rad], Coulomb
    levels moving positive and negative, both magnitudes [N m]); limits (lower, upper) [rad]; gear: G (motor
    turns per joint turn, sign = direction). `damping`, `fc_pos`, `fc_neg`, `frictionloss` and `offset` are
    views of `friction` (the former fields).
    """

    armature: float
    friction: PlantFriction
    limits: tuple[float, float] = (-math.inf, math.inf)
    gear: float = 1.0

    def __post_init__(self) -> None:
        v = finite("armature", self.armature, "kg m^2")
        require(v >= 0, f"armature must be >= 0 (a magnitude), got {v!r} kg m^2")
        object.__setattr__(self, "armature", v)
        require(isinstance(self.friction, PlantFriction),
                f"a drive's friction must be a PlantFriction (Coulomb, AsymmetricCoulomb, Stribeck, LuGre), got "
                f"{type(self.friction).__name__}")
        lo, hi = (float(x) for x in self.limits)
        require(not (math.isnan(lo) or math.isnan(hi)) and lo < hi, f"limits must be (lower < upper), got {self.limits!r}")
        object.__setattr__(self, "limits", (lo, hi))
        g = finite("gear", self.gear)
        require(g != 0, "gear ratio must be nonzero, got 0")
        object.__setattr__(self, "gear", g)

    @property
    def damping(self) -> float:
        """f_v [N m s/rad]: the viscous coefficient (MuJoCo's joint damping)."""
        return self.friction.fv

    @property
    def fc_pos(self) -> float:
        """f_c+ [N m]: the Coulomb level moving positive."""
        return PerJointFriction((self.friction,)).fc_pos[0]

    @property
    def fc_neg(self) -> float:
        """f_c- [N m]: the Coulomb magnitude moving negative."""
        return PerJointFriction((self.friction,)).fc_neg[0]

    @property
    def frictionloss(self) -> float:
        """(f_c+ + f_c-)/2 [N m]: the symmetric level MuJoCo's frictionloss carries (half the band's width)."""
        return float(PerJointFriction((self.friction,)).frictionloss[0])

    @property
    def offset(self) -> float:
        """(f_c+ - f_c-)/2 [N m]: the band's centre; the constant torque -offset completes the asymmetry."""
        return float(PerJointFriction((self.friction,)).offset[0])


@dataclass(frozen=True)
class MotorSide:
    """A PUMA 560 drive as published, at the motor side: G, Jm [kg m^2], B [N m s/rad], Tc+, Tc- [N m]
    (Tc- negative), limits [deg]. `drive()` refers it to the joint (G^2 Jm, G^2 B, |G| Tc+, |G| |Tc-|)."""

    G: float
    Jm: float
    B: float
    Tc_pos: float
    Tc_neg: float
    limits_deg: tuple[float, float]

    def drive(self) -> Drive:
        g2 = self.G * self.G
        return Drive(armature=g2 * self.Jm,
                     friction=AsymmetricCoulomb(fc_pos=abs(self.G) * self.Tc_pos, fc_neg=abs(self.G) * abs(self.Tc_neg),
                                                fv=g2 * self.B),
                     limits=(math.radians(self.limits_deg[0]), math.radians(self.limits_deg[1])), gear=self.G)


@dataclass(frozen=True)
class Robot:
    """A serial robot of n revolute joints: DH links, drives (each with its friction law), tool offset, poses.

    The one description of what is simulated, for any n: `single_joint(J, friction)` is the paper's joint (one
    link), `puma560()` and `two_link()` the arms (`ArmParams` is this class's former name, kept as an alias).

    Parameters
    ----------
    name : str
        "single_joint", "puma560", "two_link" or your own.
    links : tuple of Link
        One per joint: the DH row (d [m], a [m], alpha [rad]) and the mass properties; each link's inertia must
        be physically consistent (A + B >= C).
    drives : tuple of Drive
        One per joint: the armature [kg m^2], the friction law (`PlantFriction`) and the joint limits [rad].
    tool : tuple of 3 float, default (0, 0, 0)
        The tool frame's origin [m] in the last DH frame (its axes are that frame's).
    poses : dict, default {}
        Named joint vectors [rad], n values each.
    gravity : float, default 9.81
        Gravity [m/s^2] along -z of the world.
    base_tilt : float, default 0.0
        The DH base frame is the world frame turned by this angle [rad] about world x.
    sensor : mjilc.model.sensors sensor, default GaussianNoise()
        What its joints' sensors read (`mjilc.model.sensors`: `GaussianNoise`, eq. 30, or `Encoder`, one value or
        one per joint), an experiment's default measurement (docs/sensors.md); the PUMA 560's encoders by default
        on `puma560()`, the paper's noise on the others.

    Raises
    ------
    mjilc.ConfigError
        If links and drives differ in number or are of the wrong type, a link's inertia is inconsistent, a value
        is not finite, a pose has the wrong length, or the sensor is invalid; `pose(name)` raises it for an
        unknown pose.

    Examples
    --------
    >>> from mjilc import Robot, single_joint
    >>> joint = single_joint()
    >>> mine = Robot(name="mine", links=joint.links, drives=joint.drives, gravity=0.0)
    >>> mine.n_joints, mine.joint_params
    (1, JointParams(J=0.0094, fc=0.2, fv=0.01))
    >>> Robot(name="broken", links=joint.links, drives=())  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: an arm needs one drive per link, got 1 links and 0 drives
    """

    name: str
    links: tuple[Link, ...]
    drives: tuple[Drive, ...]
    tool: tuple[float, float, float] = (0.0, 0.0, 0.0)
    poses: dict = field(default_factory=dict)
    gravity: float = GRAVITY
    base_tilt: float = 0.0
    sensor: Sensor = GaussianNoise()

    def __post_init__(self) -> None:
        require(len(self.links) >= 1 and len(self.links) == len(self.drives),
                f"an arm needs one drive per link, got {len(self.links)} links and {len(self.drives)} drives")
        for lk in self.links:
            require(isinstance(lk, Link), f"links must be Link objects, got {type(lk).__name__}")
            require(lk.consistent, f"link inertia {lk.inertia!r} kg m^2 violates A + B >= C; use a physical "
                    "(consistent) variant (see docs/arm.md)")
        object.__setattr__(self, "tool", _vec("tool", self.tool, 3, "m"))
        object.__setattr__(self, "gravity", finite("gravity", self.gravity, "m/s^2"))
        object.__setattr__(self, "base_tilt", finite("base_tilt", self.base_tilt, "rad"))
        poses = {k: np.array(_vec(f"pose {k}", v, len(self.links), "rad")) for k, v in dict(self.poses).items()}
        for arr in poses.values():
            arr.setflags(write=False)
        object.__setattr__(self, "poses", poses)
        check_sensor(self.sensor, "a robot's sensor")
        self.sensor.quanta(len(self.links)), self.sensor.variances(len(self.links))  # one value or one per joint

    @property
    def n_joints(self) -> int:
        """The number of joints n."""
        return len(self.links)

    @property
    def armature(self) -> np.ndarray:
        """(n,) reflected motor inertias G^2 J_m [kg m^2]."""
        return np.array([d.armature for d in self.drives])

    @property
    def damping(self) -> np.ndarray:
        """(n,) viscous friction coefficients [N m s/rad]."""
        return np.array([d.damping for d in self.drives])

    @property
    def fc_pos(self) -> np.ndarray:
        """(n,) Coulomb levels moving positive, f_c+ [N m]."""
        return np.array([d.fc_pos for d in self.drives])

    @property
    def fc_neg(self) -> np.ndarray:
        """(n,) Coulomb levels moving negative, f_c- [N m] (magnitudes)."""
        return np.array([d.fc_neg for d in self.drives])

    @property
    def limits(self) -> np.ndarray:
        """(n, 2) joint limits [rad]."""
        return np.array([d.limits for d in self.drives])

    def pose(self, name: str) -> np.ndarray:
        """A copy of the named pose [rad], shape (n,); `ConfigError` naming the poses if there is none such."""
        if name not in self.poses:
            raise ConfigError(f"{self.name} has no pose {name!r}; choose one of {sorted(self.poses)}")
        return self.poses[name].copy()

    @property
    def friction(self) -> PerJointFriction:
        """The friction law of every joint (its drive's), `mjilc.model.friction.PerJointFriction`."""
        return PerJointFriction(tuple(d.friction for d in self.drives))

    def friction_torque(self, qd: np.ndarray) -> np.ndarray:
        """The torque friction exerts on the joints [N m] at qd (n,) or (N, n) [rad/s]: -tau_F(qd), the sign of a
        plant's `friction_torque` read-out (kept for old callers; the law is `friction.torque`, tau_F)."""
        return -self.friction.torque(qd)

    @property
    def joint_params(self) -> JointParams:
        """A one-link robot as `JointParams(J, fc, fv)` (the view the single-joint code reads): J the inertia
        about the joint axis (the link's, moved to the axis, plus the drive's armature) [kg m^2], fc and fv the
        Coulomb-viscous summary of the joint's friction law (`PlantFriction.joint_params`)."""
        require(self.n_joints == 1, f"joint_params is the view of a one-link robot; {self.name} has "
                                    f"{self.n_joints} joints")
        link, drive = self.links[0], self.drives[0]
        R, p = dh_fixed(link)
        r = p + R @ np.array(link.com)  # centre of mass in the joint's frame (axis z)
        I = R @ np.diag(link.inertia) @ R.T
        J = float(I[2, 2] + link.mass * (r[0] * r[0] + r[1] * r[1]) + drive.armature)
        return drive.friction.joint_params(J)

    @property
    def J(self) -> float:
        """A one-link robot's inertia about its axis [kg m^2] (`joint_params.J`; eq. 32's J* by default)."""
        return self.joint_params.J

    def with_model_error(self, mass_scale=1.0, payload: float = 0.0) -> "Robot":
        """A learner's nominal model: each link's mass and inertia times `mass_scale` (a float, or one per link,
        each in (0, MAX_MASS_SCALE]) and a point `payload` [kg] at the tool frame's origin, in
        [0, total link mass], merged into the last link (parallel axes).

        The payload must lie on a principal axis through the last link's centre of mass (true for both arms
        here: the PUMA's tool and link-6 centre of mass are on z6, the two-link tip and centre of mass on x2),
        so that the merged inertia stays diagonal in the link frame."""
        n = self.n_joints
        scales = np.broadcast_to(np.asarray(mass_scale, dtype=float), (n,)) if np.ndim(mass_scale) == 0 else \
            np.asarray(_vec("mass_scale", mass_scale, n, ""))
        for i, k in enumerate(scales):
            require(math.isfinite(k) and 0 < k <= MAX_MASS_SCALE,
                    f"mass_scale[{i}] = {float(k)!r} is outside (0, {MAX_MASS_SCALE:g}]; a model error scales a mass by a "
                    "positive factor, e.g. 1.1")
        total = sum(lk.mass for lk in self.links)
        mp = finite("payload", payload, "kg")
        require(0 <= mp <= total, f"payload = {mp!r} kg is outside [0, {total:g}] kg (0 to the arm's link mass)")
        links = [replace(lk, mass=lk.mass * k, inertia=tuple(v * k for v in lk.inertia))
                 for lk, k in zip(self.links, scales)]
        if mp > 0:
            last = links[-1]
            r, p = np.array(last.com), np.array(self.tool)
            m = last.mass + mp
            c = (last.mass * r + mp * p) / m
            inertia = np.diag(last.inertia).astype(float)
            for mass, x in ((last.mass, r - c), (mp, p - c)):
                inertia += mass * (float(x @ x) * np.eye(3) - np.outer(x, x))
            off = np.abs(inertia - np.diag(np.diag(inertia))).max()
            require(off <= 1e-12 * max(1.0, np.abs(inertia).max()),
                    f"payload at {tuple(p)} m is off the last link's principal axes; it would need products of inertia")
            links[-1] = replace(last, mass=m, com=tuple(c), inertia=tuple(np.diag(inertia)))
        return replace(self, links=tuple(links))

    def with_link_mass(self, index: int, mass: float) -> "Robot":
        """A copy with link `index` (0-based) given `mass` [kg] (e.g. MuJoCo's minimum for a massless link)."""
        links = list(self.links)
        links[index] = replace(links[index], mass=mass)
        return replace(self, links=tuple(links))


ArmParams = Robot  # the former name (an arm's table), kept for old callers


def single_joint(J: float = JointParams.J, friction: PlantFriction | None = None,
                 sensor: Sensor = GaussianNoise()) -> Robot:
    """The paper's joint (eq. 28-29, Section 6) as a one-link robot.

    A body of inertia J [kg m^2] about the vertical hinge axis (mass 1 kg on the axis, diagonal inertia
    (J, J, J), as assets/robot_joint.xml), no armature, no gravity, and `friction` as its drive's law.
    `single_joint(J, friction).joint_params` is `JointParams(J, fc, fv)`.

    Parameters
    ----------
    J : float, default 0.0094
        Inertia about the axis [kg m^2], > 0.
    friction : PlantFriction or None, default None
        The joint's friction law; None is `Coulomb()`, the paper's f_c = 0.2 N m and f_v = 0.01 N m s/rad.
    sensor : mjilc.model.sensors sensor, default GaussianNoise()
        What the joint's sensor reads; eq. 30's noise by default.

    Returns
    -------
    Robot
        name "single_joint", one link and drive, gravity 0, pose "zero".

    Raises
    ------
    mjilc.ConfigError
        If J is not finite and > 0.

    Examples
    --------
    >>> from mjilc import Stribeck, single_joint
    >>> single_joint().joint_params
    JointParams(J=0.0094, fc=0.2, fv=0.01)
    >>> joint = single_joint(0.02, Stribeck(fc=0.1, fs=0.15))
    >>> joint.n_joints, joint.gravity, joint.joint_params  # f_c, f_v: the Coulomb-viscous summary
    (1, 0.0, JointParams(J=0.02, fc=0.1, fv=0.01))
    """
    J = finite("J", J, "kg m^2")
    require(J > 0, f"J must be > 0, got {J!r} kg m^2; use the joint's inertia about its axis")
    law = Coulomb() if friction is None else friction
    link = Link(d=0.0, a=0.0, alpha=0.0, mass=1.0, com=(0.0, 0.0, 0.0), inertia=(J, J, J))
    return Robot(name="single_joint", links=(link,), drives=(Drive(armature=0.0, friction=law),),
                 poses={"zero": (0.0,)}, gravity=0.0, sensor=sensor)


# --- frames ------------------------------------------------------------------------------------------------

def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dh_fixed(link: Link) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of Tz(d) Tx(a) Rx(alpha): the part of a DH row that does not depend on q."""
    return rot_x(link.alpha), np.array([link.a, 0.0, link.d])


def forward_kinematics(params: Robot, q) -> tuple[np.ndarray, np.ndarray]:
    """Tool frame (position [m], rotation matrix) in the world by the plain product of DH transforms."""
    q = np.asarray(q, dtype=float)
    R, p = rot_x(params.base_tilt), np.zeros(3)
    for qi, link in zip(q, params.links):
        Rl, pl = dh_fixed(link)
        Rq = R @ rot_z(qi)
        p = p + Rq @ pl
        R = Rq @ Rl
    return p + R @ np.array(params.tool), R


# --- the PUMA 560 ------------------------------------------------------------------------------------------

# Corke & Armstrong-Helouvry (1994) via roboticstoolbox-python 1.5.0 `Puma560`; links 1 and 3 in the
# physically consistent variant (docs/arm.md): the published (0, 0.35, 0) and (0.066, 0.086, 0.0125) violate
# the triangle inequality.
PUMA560_PUBLISHED_INERTIA = {0: (0.0, 0.35, 0.0), 2: (0.066, 0.086, 0.0125)}
_HALF_PI = math.pi / 2
PUMA560_LINKS = (
    Link(d=0.67183, a=0.0, alpha=_HALF_PI, mass=0.0, com=(0, 0, 0), inertia=(0.175, 0.35, 0.175)),
    Link(d=0.0, a=0.4318, alpha=0.0, mass=17.4, com=(-0.3638, 0.006, 0.2275), inertia=(0.13, 0.524, 0.539)),
    Link(d=0.15005, a=0.0203, alpha=-_HALF_PI, mass=4.8, com=(-0.0203, -0.0141, 0.070),
         inertia=(0.0735, 0.086, 0.0125)),
    Link(d=0.4318, a=0.0, alpha=_HALF_PI, mass=0.82, com=(0, 0.019, 0), inertia=(1.8e-3, 1.3e-3, 1.8e-3)),
    Link(d=0.0, a=0.0, alpha=-_HALF_PI, mass=0.34, com=(0, 0, 0), inertia=(0.3e-3, 0.4e-3, 0.3e-3)),
    Link(d=0.0, a=0.0, alpha=0.0, mass=0.09, com=(0, 0, 0.032), inertia=(0.15e-3, 0.15e-3, 0.04e-3)),
)
PUMA560_MOTORS = (
    MotorSide(G=-62.6111, Jm=200e-6, B=1.48e-3, Tc_pos=0.395, Tc_neg=-0.435, limits_deg=(-160, 160)),
    MotorSide(G=107.815, Jm=200e-6, B=0.817e-3, Tc_pos=0.126, Tc_neg=-0.071, limits_deg=(-45, 225)),
    MotorSide(G=-53.7063, Jm=200e-6, B=1.38e-3, Tc_pos=0.132, Tc_neg=-0.105, limits_deg=(-225, 45)),
    MotorSide(G=76.0364, Jm=33e-6, B=71.2e-6, Tc_pos=11.2e-3, Tc_neg=-16.9e-3, limits_deg=(-110, 170)),
    MotorSide(G=71.923, Jm=33e-6, B=82.6e-6, Tc_pos=9.26e-3, Tc_neg=-14.5e-3, limits_deg=(-100, 100)),
    MotorSide(G=76.686, Jm=33e-6, B=36.7e-6, Tc_pos=3.96e-3, Tc_neg=-10.5e-3, limits_deg=(-266, 266)),
)
PUMA560_POSES = {
    "qz": (0, 0, 0, 0, 0, 0),
    "qr": (0, _HALF_PI, -_HALF_PI, 0, 0, 0),
    "qs": (0, 0, -_HALF_PI, 0, 0, 0),
    "qn": (0, math.pi / 4, -math.pi, 0, math.pi / 4, 0),
}
# The source's check figure: the rigid-body torque holding the arm still at qn [N m].
PUMA560_HOLDING_TORQUE_QN = (0.0, 31.6399, 6.03514, 0.0, 0.0282528, 0.0)
PUMA560_HOLDING_TORQUE_DIGITS = 6  # significant figures quoted in the source


def puma560() -> Robot:
    """The PUMA 560: six joints, consistent inertias, link 1 massless as published, tool 0.1 m along z6.

    Its joints are read by their encoders (`mjilc.model.sensors.puma560_encoders`: the published counts per degree, a
    Gaussian part of `PUMA560_NOISE_COUNTS` counts; docs/sensors.md). Takes no parameters.

    Returns
    -------
    Robot
        name "puma560", 6 links and drives (friction from the published tables), poses "qz", "qr", "qs",
        "qn" [rad], gravity 9.81 m/s^2.

    Examples
    --------
    >>> from mjilc import puma560
    >>> arm = puma560()
    >>> arm.name, arm.n_joints, arm.tool, arm.limits.shape
    ('puma560', 6, (0.0, 0.0, 0.1), (6, 2))
    >>> sorted(arm.poses), type(arm.sensor).__name__
    (['qn', 'qr', 'qs', 'qz'], 'Encoder')
    """
    return Robot(name="puma560", links=PUMA560_LINKS, drives=tuple(m.drive() for m in PUMA560_MOTORS),
                 tool=(0.0, 0.0, 0.1), poses=PUMA560_POSES, sensor=puma560_encoders())


# --- the two-link planar arm -------------------------------------------------------------------------------

@dataclass(frozen=True)
class TwoLinkParams:
    """Two uniform rods in the vertical x-z plane, both joints about the base's -y axis, so q1 is the angle of
    link 1 up from the +x axis and q2 link 2's angle relative to link 1 (the textbook arm, Spong et al.).

    l1, l2: lengths [m]; lc1, lc2: joint-to-centre-of-mass distances [m]; m1, m2 [kg]; I1, I2: inertias
    about the centre of mass normal to the plane [kg m^2]; armature, damping, fc_pos, fc_neg per joint.
    """

    l1: float = 0.5
    l2: float = 0.4
    lc1: float = 0.25
    lc2: float = 0.2
    m1: float = 2.0
    m2: float = 1.5
    I1: float = 2.0 * 0.5 ** 2 / 12  # uniform rod, m l^2 / 12
    I2: float = 1.5 * 0.4 ** 2 / 12
    armature: tuple[float, float] = (0.05, 0.02)
    damping: tuple[float, float] = (0.2, 0.1)
    fc_pos: tuple[float, float] = (0.8, 0.5)
    fc_neg: tuple[float, float] = (0.6, 0.3)
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "lc1", "lc2", "m1", "m2", "I1", "I2", "gravity"):
            v = finite(name, getattr(self, name))
            require(v > 0 or (name == "gravity" and v >= 0), f"{name} must be > 0, got {v!r}")
            object.__setattr__(self, name, v)
        for name in ("armature", "damping", "fc_pos", "fc_neg"):
            vals = _vec(name, getattr(self, name), 2, "")
            require(min(vals) >= 0, f"{name} must be >= 0 per joint, got {vals!r}")
            object.__setattr__(self, name, vals)

    def arm(self) -> Robot:
        """The same arm as DH links (alpha = 0, a = l, theta about the planar normal) for the generic code.

        The DH base frame is the world rotated +90 deg about x, so that its z axis is world -y; the planar
        arm then lives in the DH x-y plane and world z (up) is DH y."""
        # rods along frame i's -x from its origin at the link's far end: com at (-(l - lc), 0, 0);
        # the in-plane principal moment is I (about frame z); a small consistent moment along the rod
        links = (
            Link(d=0.0, a=self.l1, alpha=0.0, mass=self.m1, com=(self.lc1 - self.l1, 0, 0),
                 inertia=(1e-4, self.I1, self.I1)),
            Link(d=0.0, a=self.l2, alpha=0.0, mass=self.m2, com=(self.lc2 - self.l2, 0, 0),
                 inertia=(1e-4, self.I2, self.I2)),
        )
        drives = tuple(Drive(armature=self.armature[i], friction=AsymmetricCoulomb(
            fc_pos=self.fc_pos[i], fc_neg=self.fc_neg[i], fv=self.damping[i])) for i in range(2))
        return Robot(name="two_link", links=links, drives=drives, tool=(0.0, 0.0, 0.0),
                         poses={"down": (-_HALF_PI, 0.0), "horizontal": (0.0, 0.0), "up": (_HALF_PI, 0.0)},
                         gravity=self.gravity, base_tilt=_HALF_PI)

    # the textbook closed form (Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control", section 7.4.2),
    # with the armature added to the diagonal

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) [kg m^2]."""
        c2 = math.cos(q[1])
        m11 = (self.m1 * self.lc1 ** 2 + self.m2 * (self.l1 ** 2 + self.lc2 ** 2 + 2 * self.l1 * self.lc2 * c2)
               + self.I1 + self.I2)
        m12 = self.m2 * (self.lc2 ** 2 + self.l1 * self.lc2 * c2) + self.I2
        m22 = self.m2 * self.lc2 ** 2 + self.I2
        return np.array([[m11 + self.armature[0], m12], [m12, m22 + self.armature[1]]])

    def coriolis(self, q, qd) -> np.ndarray:
        """C(q, qd) qd [N m]: h = -m2 l1 lc2 sin q2; (h qd2 (2 qd1 + qd2), -h qd1^2)."""
        h = -self.m2 * self.l1 * self.lc2 * math.sin(q[1])
        return np.array([h * qd[1] * (2 * qd[0] + qd[1]), -h * qd[0] ** 2])

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) [N m]: the torque gravity demands to hold the arm, ((m1 lc1 + m2 l1) g c1 + m2 lc2 g c12,
        m2 lc2 g c12)."""
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        g = self.gravity
        return np.array([(self.m1 * self.lc1 + self.m2 * self.l1) * g * c1 + self.m2 * self.lc2 * g * c12,
                         self.m2 * self.lc2 * g * c12])

    def tool_position(self, q) -> np.ndarray:
        """Tip of link 2 in the world (x, y, z) [m]; the arm moves in the x-z plane."""
        x = self.l1 * math.cos(q[0]) + self.l2 * math.cos(q[0] + q[1])
        z = self.l1 * math.sin(q[0]) + self.l2 * math.sin(q[0] + q[1])
        return np.array([x, 0.0, z])


def two_link() -> Robot:
    """The textbook two-link planar arm (Spong et al.) with its default parameters, as a `Robot`.

    Two uniform rods in the vertical x-z plane (`TwoLinkParams()`: l1 = 0.5 m, l2 = 0.4 m, m1 = 2 kg,
    m2 = 1.5 kg, armature (0.05, 0.02) kg m^2, viscous (0.2, 0.1) N m s/rad, Coulomb f_c+ (0.8, 0.5) N m and
    f_c- (0.6, 0.3) N m), both joints about the base's -y axis, so q1 is link 1's angle up from +x and q2 link 2's
    relative to link 1; `TwoLinkParams(...).arm()` builds other sizes. Takes no parameters.

    Returns
    -------
    Robot
        name "two_link", 2 links and drives, gravity 9.81 m/s^2, the DH base turned by pi/2 about x, poses
        "down", "horizontal" and "up" [rad].

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import two_link
    >>> arm = two_link()
    >>> arm.name, arm.n_joints, sorted(arm.poses)
    ('two_link', 2, ['down', 'horizontal', 'up'])
    >>> arm.fc_pos, arm.fc_neg  # the Coulomb levels [N m] per joint
    (array([0.8, 0.5]), array([0.6, 0.3]))
    """
    return TwoLinkParams().arm()


def arm_params(robot: str) -> Robot:
    """The parameter table of `robot` ("puma560" or "two_link")."""
    if robot == "puma560":
        return puma560()
    if robot == "two_link":
        return two_link()
    raise ConfigError(f"unknown robot {robot!r}; choose one of {list(ROBOTS)}")


__all__ = ["ArmParams", "Drive", "GRAVITY", "Link", "MAX_MASS_SCALE", "MUJOCO_MIN_MASS", "MotorSide",
           "PUMA560_HOLDING_TORQUE_QN",
           "ROBOTS", "Robot", "TwoLinkParams", "arm_params", "forward_kinematics", "puma560", "single_joint",
           "two_link"]
