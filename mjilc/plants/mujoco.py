"""The one MuJoCo plant for n joints (`MujocoPlant`) and its one-link case, the paper's joint (`MujocoJoint`):
`assets/robot_joint.xml` with J, f_c, f_v written into the model. One MjSpec editor (`edit_spec`) writes every
joint's plant friction, cogging and motor delay for any n; one asset lookup (`asset_path`); one substeps check
(`MujocoSettings.substeps`). What follows describes the joint; an arm's joints are written alike, joint by joint.

f_c is the joint's `frictionloss` (a soft constraint; see the asset for the solver settings that make it
behave as ideal Coulomb stick-slip), f_v its `damping`, J the body inertia about the hinge axis. The torque
is held over a sample by `mujoco.mj_step(m, d, nstep)`, which runs the nstep substeps in C.

Richer plant friction (`mjilc.model.friction`, the `friction=` argument of `MujocoJoint`):

  * Stribeck (eq. 6): frictionloss is a symmetric friction *limit*, so before every substep it is set to the
    level at the current velocity, f_c + (f_s - f_c) e^{-(v/v_s)^2} (f_s at rest: the breakaway level);
    damping stays f_v. The substeps then run one `mj_step(m, d, 1)` at a time from Python (~1.5x the cost
    of the C loop; a `mujoco.set_mjcb_control` callback costs more, acts on every model in the process and
    comes too late: the friction rows are built in the position stage, before the control callback).
  * Asymmetric Coulomb: f_c+ when moving positive, -f_c- when moving negative, stuck while
    -f_c- <= u <= f_c+, is exactly symmetric Coulomb of level (f_c+ + f_c-)/2 plus a constant torque
    -(f_c+ - f_c-)/2 on the joint (the band's centre moves to (f_c+ - f_c-)/2 and each side's kinetic level
    comes out right). So frictionloss is constant and the offset is `qfrc_applied`: no per-step update,
    the same `mj_step(m, d, nstep)` as Coulomb.
  * LuGre (dynamic friction with a bristle state z): MuJoCo's native element, a `dcmotor` actuator on the
    joint with `lugre = (sigma0, sigma1, f_c, f_s, v_s)`, `input="none"`, motor constant 0 and damping sigma2,
    added through MjSpec (`add_lugre`); frictionloss and joint damping are 0. It adds one actuator state
    (`d.act`, the bristle z) and no control. Its semantics are recorded in docs/lugre.md; its accuracy
    depends on the integrator and timestep (`LUGRE_SETTINGS`, measured there).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from ..core import MujocoLanes
from ..errors import ConfigError, finite, require
from .checks import check_duration, check_state, check_torque
from .disturbances import mujoco_delay
from ..model.joint import JointParams
from ..model.friction import (STATIC_COULOMB, AsymmetricCoulomb, Coulomb, LuGre, PerJointFriction, PlantFriction,
                              Stribeck, as_plant_friction)
from ..model.robot import MUJOCO_MIN_MASS, ROBOTS, Robot, arm_params, dh_fixed, rot_x
from .lugre import lugre_torque
from .mjcf_checks import check_spec

# the plant frictions this plant models exactly (module docstring); any other PlantFriction is refused
REPRESENTABLE: tuple[type[PlantFriction], ...] = (Coulomb, Stribeck, AsymmetricCoulomb, LuGre)
FrictionName = Literal["table", "none"]  # the named `friction=` of `MujocoPlant`
TOOL_SITE = "tool"  # the site of a robot's tool frame (`MujocoPlant.tool_pose`)
DEFAULT_TIMESTEP = 1e-4  # [s]; T/100 at the paper's T = 10 ms (see assets/robot_joint.xml)
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


#: the bundled MJCF of each named robot (assets/): the paper's joint and the two arms
ROBOT_ASSETS = {"single_joint": "robot_joint.xml", "puma560": "puma560.xml", "two_link": "two_link.xml"}


def asset_path(robot: str = "single_joint") -> Path:
    """The bundled MJCF of `robot` ("single_joint", the default: robot_joint.xml; "puma560"; "two_link"): inside
    the installed wheel (mjilc/assets/), else at the source tree's top level. The one asset lookup (the arm's
    `mjilc.plants.arm.asset_path` is this function)."""
    require(robot in ROBOT_ASSETS, f"unknown robot {robot!r}; choose one of {list(ROBOT_ASSETS)[1:]}")
    name = ROBOT_ASSETS[robot]
    packaged = resources.files("mjilc") / "assets" / name
    if packaged.is_file():
        return Path(str(packaged))
    source = Path(__file__).resolve().parents[2] / "assets" / name
    if source.is_file():
        return source
    raise FileNotFoundError(f"{name} is neither in the mjilc package nor in ../assets; reinstall mjilc")


@dataclass(frozen=True)
class MujocoSettings:
    """MuJoCo options that decide how closely it follows eq. 28-29.

    solref_friction: (time constant [s], damping ratio) of the friction constraint; None means
    (2 x timestep, 1), the stiffest that MuJoCo's refsafe allows. solimp_friction: the impedance
    (d0, dwidth, width, midpoint, power); d close to 1 suppresses the creep of soft frictionloss.
    noslip_iterations: extra post-solve iterations that remove residual slip (0 = off).
    """

    timestep: float = DEFAULT_TIMESTEP
    integrator: str = "implicitfast"
    solref_friction: tuple[float, float] | None = None
    solimp_friction: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
    noslip_iterations: int = 0

    def __post_init__(self) -> None:
        ts = finite("timestep", self.timestep, "s")
        require(ts > 0, f"timestep must be > 0, got {self.timestep!r} s; e.g. 1e-4")
        object.__setattr__(self, "timestep", ts)
        require(
            self.integrator in INTEGRATORS,
            f"integrator must be one of {sorted(INTEGRATORS)}, got {self.integrator!r}",
        )
        if self.solref_friction is not None:
            ref = tuple(finite("solref_friction", v) for v in self.solref_friction)
            require(len(ref) == 2 and ref[0] > 0,
                    f"solref_friction = {list(ref)!r} needs two numbers, a time constant > 0 s and a damping ratio")
            object.__setattr__(self, "solref_friction", ref)
        imp = tuple(finite("solimp_friction", v) for v in self.solimp_friction)
        require(
            len(imp) == 5 and 0 < imp[0] < 1 and 0 < imp[1] < 1 and imp[2] > 0,
            f"solimp_friction = {list(imp)!r} needs (d0, dwidth, width, midpoint, power) with 0 < d0, dwidth < 1 "
            "and width > 0",
        )
        object.__setattr__(self, "solimp_friction", imp)
        require(
            isinstance(self.noslip_iterations, int) and not isinstance(self.noslip_iterations, bool)
            and self.noslip_iterations >= 0,
            f"noslip_iterations must be an integer >= 0, got {self.noslip_iterations!r}",
        )

    def substeps(self, duration: float, what: str = "duration") -> int:
        """duration / timestep as a whole number >= 1, or `ConfigError` naming `what` (the one check of the
        timestep against a sample time)."""
        n = round(duration / self.timestep)
        if n < 1 or abs(n * self.timestep - duration) > 1e-9 * duration:
            raise ConfigError(f"timestep = {self.timestep!r} s does not divide {what} = {duration!r} s (not a whole "
                              f"number of MuJoCo timesteps); choose {what}/n, e.g. {duration / max(1, n):.6g}")
        return n

    def resolved_solref(self) -> tuple[float, float]:
        return self.solref_friction if self.solref_friction is not None else (2.0 * self.timestep, 1.0)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["solref_friction"] = list(self.resolved_solref())
        out["solimp_friction"] = list(self.solimp_friction)
        return out


# MuJoCo's LuGre element against the exact LuGre joint, closed-loop paper episode with the paper's noise
# (docs/lugre.md): explicit Euler at T/200 is ~4e-5 rad off (first order in the timestep); implicitfast and
# implicit are ~1.5e-3 rad off at 1e-4 s, RK4 ~9e-5 rad at four times Euler's cost per step.
LUGRE_SETTINGS = MujocoSettings(timestep=5e-5, integrator="euler")


def write_friction(joint, law: PlantFriction, settings: MujocoSettings) -> None:
    """The one MjSpec editor of a joint's friction, for the single joint and every arm joint: frictionloss =
    f_c and damping (its linear term) = f_v of the law's Coulomb-viscous summary (`PlantFriction.joint_params`:
    (f_c+ + f_c-)/2 for asymmetric Coulomb, whose offset the plant applies as a constant torque; Stribeck's f_c,
    which the plant raises to the current level before each substep; LuGre's, which `add_lugre` then moves to
    its element), and the friction constraint's solref/solimp from `settings`."""
    summary = law.joint_params(1.0)  # J is not read
    joint.frictionloss = summary.fc
    damping = np.zeros(np.shape(joint.damping)) if np.ndim(joint.damping) else 0.0
    if np.ndim(damping):
        damping[0] = summary.fv  # MuJoCo 4: [linear, quadratic, cubic]; only the linear term
    else:
        damping = summary.fv
    joint.damping = damping
    joint.solref_friction = list(settings.resolved_solref())
    joint.solimp_friction = list(settings.solimp_friction)


def write_options(spec: mujoco.MjSpec, settings: MujocoSettings) -> None:
    """The simulation options of `settings` written into `spec`: timestep, integrator, noslip iterations."""
    spec.option.timestep = settings.timestep
    spec.option.integrator = INTEGRATORS[settings.integrator]
    spec.option.noslip_iterations = settings.noslip_iterations


def add_lugre(spec: mujoco.MjSpec, joint, friction: LuGre, *, name: str = "lugre") -> None:
    """Add MuJoCo's LuGre element to `joint` of `spec` (docs/lugre.md): the XML equivalent is
    `<dcmotor name="lugre" joint=J input="none" resistance="1" motorconst="0 0"
    lugre="sigma0 sigma1 fc fs vs" damping="sigma2"/>`. `set_to_dcmotor` refuses a zero motor constant, so
    the dcmotor's parameter slots are written as the XML compiler writes them (a test compares the models).
    The joint's own frictionloss and damping are set to 0: the element carries all the friction."""
    joint.frictionloss = 0.0
    joint.damping = np.zeros(np.shape(joint.damping)) if np.ndim(joint.damping) else 0.0
    act = spec.add_actuator(name=name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.dyntype = mujoco.mjtDyn.mjDYN_DCMOTOR
    act.gaintype = mujoco.mjtGain.mjGAIN_DCMOTOR
    act.biastype = mujoco.mjtBias.mjBIAS_DCMOTOR
    act.ctrlspec = int(mujoco.mjtCtrlInput.mjINPUT_NONE)  # no control input (`input="none"`)
    act.actearly = True  # the compiler requires it of a dcmotor (the XML default)
    dyn, gain, bias = np.zeros(10), np.zeros(10), np.zeros(10)
    dyn[5], dyn[6] = friction.sigma0, friction.sigma1  # bristle stiffness and damping
    gain[0], gain[1] = 1.0, 0.0  # resistance 1 (must be > 0), motor constant 0: no back-EMF braking
    bias[3], bias[4], bias[5] = friction.fc, friction.fs, friction.vs
    act.dynprm, act.gainprm, act.biasprm = dyn, gain, bias
    damping = np.zeros(np.shape(act.damping))
    damping[0] = friction.sigma2  # the actuator's linear damping: the viscous term sigma2 v
    act.damping = damping
    act.gear = [1.0, 0, 0, 0, 0, 0]


def add_cogging(spec: mujoco.MjSpec, joint, cogging, *, name: str = "cogging") -> None:
    """Add cogging (`mjilc.plants.disturbances.Cogging`) to `joint` of `spec`: the XML equivalent is
    `<dcmotor name="cogging" joint=J input="none" resistance="1" motorconst="K K" cogging="A p phi" gear="G"/>`
    with K = `COGGING_MOTORCONST`; MuJoCo applies G A sin(p G q + phi) on the joint (tests/test_disturbances.py
    measures it). Written as `add_lugre` writes its dcmotor (the compiler's slots: biasprm[0:3] = A, p, phi)."""
    from .disturbances import COGGING_MOTORCONST

    act = spec.add_actuator(name=name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.dyntype = mujoco.mjtDyn.mjDYN_DCMOTOR  # as the XML compiler writes it (no state without inductance)
    act.actdim = 0
    act.gaintype = mujoco.mjtGain.mjGAIN_DCMOTOR
    act.biastype = mujoco.mjtBias.mjBIAS_DCMOTOR
    act.ctrlspec = int(mujoco.mjtCtrlInput.mjINPUT_NONE)  # no control input (`input="none"`)
    act.actearly = True
    gain, bias = np.zeros(10), np.zeros(10)
    gain[0], gain[1] = 1.0, COGGING_MOTORCONST  # resistance 1, motor constant ~0: no back-EMF braking
    bias[0], bias[1], bias[2] = cogging.A, cogging.p, cogging.phi
    act.gainprm, act.biasprm, act.dynprm = gain, bias, np.zeros(10)  # dynprm 0: no inductance, no state
    act.gear = [cogging.gear, 0, 0, 0, 0, 0]


def actuator_names(n: int, kind: str) -> tuple[str, ...]:
    """The names `edit_spec` gives the `kind` ("lugre" or "cogging") element of each of n joints: `kind` + the
    joint's number (1-based), "lugre1" for the single joint's (names do not enter the dynamics)."""
    return tuple(f"{kind}{i + 1}" for i in range(n))


def edit_spec(
    spec: mujoco.MjSpec, joints, motors, laws, settings: MujocoSettings, *,
    cogging=None, delay: tuple[float, int] = (0.0, 0),
) -> None:
    """The one MjSpec editor of a MuJoCo plant of n joints (the single joint is its one-link case).

    For joint i (`joints[i]`, driven by `motors[i]`) with plant friction `laws[i]`: `write_friction` (frictionloss
    = f_c, damping = f_v of the law's Coulomb-viscous summary, the friction solver settings), then, for a LuGre
    law, MuJoCo's LuGre element (`add_lugre`, which moves all the friction onto it); `cogging[i]` (a
    `mjilc.plants.disturbances.Cogging` or None; one `Cogging` is the one joint's) adds a cogging dcmotor
    (`add_cogging`); `delay` = (delay [s], nsample) (`mjilc.plants.disturbances.mujoco_delay`) is written into
    every motor, (0, 0) for none; last the simulation options (`write_options`). The LuGre and cogging elements
    are named by `actuator_names`. Asymmetric Coulomb's constant torque and Stribeck's per-substep level are not
    model fields: the plant applies them (`MujocoPlant`).
    """
    joints, motors, laws = list(joints), list(motors), list(laws)
    n = len(joints)
    require(len(motors) == n and len(laws) == n,
            f"edit_spec needs one motor and one friction law per joint: {n} joints, {len(motors)} motors, "
            f"{len(laws)} laws")
    if cogging is None:
        cogging = [None] * n
    elif not isinstance(cogging, (tuple, list)):  # one Cogging: one joint's entry (refused below for an arm)
        cogging = [cogging]
    require(len(cogging) == n, f"cogging needs one entry (a Cogging or None) per joint, {n}, got {len(cogging)}; "
                               "one Cogging is the one joint's")
    for joint, law in zip(joints, laws):
        write_friction(joint, law, settings)
    lugre_names, cogging_names = actuator_names(n, "lugre"), actuator_names(n, "cogging")
    for i, (joint, law) in enumerate(zip(joints, laws)):
        if isinstance(law, LuGre):
            add_lugre(spec, joint, law, name=lugre_names[i])
    for i, (joint, cog) in enumerate(zip(joints, cogging)):
        if cog is not None:
            add_cogging(spec, joint, cog, name=cogging_names[i])
    if delay[1]:
        for motor in motors:
            motor.delay, motor.nsample = float(delay[0]), int(delay[1])
    write_options(spec, settings)


def build_model(
    params: JointParams, settings: MujocoSettings, mjcf: str | Path | None = None, *,
    lugre: LuGre | None = None, cogging=None, delay: tuple[float, int] = (0.0, 0),
) -> tuple[mujoco.MjModel, int, int, int]:
    """Compile the MJCF with `params` and `settings` written in; return (model, qpos adr, dof adr, actuator).
    `lugre`: add MuJoCo's LuGre element with these parameters (`add_lugre`); `cogging`: a
    `mjilc.plants.disturbances.Cogging` (`add_cogging`); `delay`: the motor's (delay [s], nsample)
    (`mjilc.plants.disturbances.mujoco_delay`), (0, 0) for none.

    Raises `ConfigError` for a file that does not load, lacks a single hinge joint driven by a motor, or
    whose inertia about the axis does not come out as J (e.g. extra bodies below the joint).
    """
    path = Path(mjcf) if mjcf is not None else asset_path()
    from ..model import limits  # before MuJoCo prints "XML contains a 'NaN'" and compiles it (docs/faults.md, Bounds)
    limits.check_mjcf_text(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"MJCF {str(path)!r} does not load: {first}") from None
    check_spec(spec, path)  # refuse what is not the joint of eq. 28-29 (gear, limits, extra parts)
    hinges = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    require(
        len(hinges) == 1 and len(spec.joints) == 1,
        f"MJCF {str(path)!r} must have exactly one joint, a hinge; it has {len(spec.joints)} joint(s), "
        f"{len(hinges)} hinge(s)",
    )
    joint = hinges[0]
    motors = [a for a in spec.actuators if a.target == joint.name]
    require(
        len(motors) >= 1 and bool(joint.name),
        f"MJCF {str(path)!r} needs a motor actuator on its named hinge joint; add "
        f"<motor joint=\"{joint.name or 'NAME'}\" gear=\"1\"/>",
    )
    body = joint.parent
    joint.armature = 0.0
    body.explicitinertial = True
    body.ipos = list(joint.pos)
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = [params.J, params.J, params.J]
    body.fullinertia = [math.nan] * 6
    if body.mass <= 0:
        body.mass = 1.0
    edit_spec(spec, [joint], [motors[0]], [lugre if lugre is not None else Coulomb.from_joint(params)], settings,
              cogging=cogging, delay=delay)
    try:
        model = spec.compile()
    except Exception as exc:
        raise ConfigError(f"MJCF {str(path)!r} does not compile: {str(exc).strip().splitlines()[0]}") from None
    from ..model import limits  # NaN or a length of 1e30 m compiles in MuJoCo (docs/faults.md, Bounds)
    limits.check_model(model, f"MJCF {str(path)!r}")
    require(model.nv == 1, f"MJCF {str(path)!r} must have one degree of freedom, it has {model.nv}")
    act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, motors[0].name) if motors[0].name else 0
    require(
        model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
        and model.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
        and model.actuator_gainprm[act, 0] == 1.0,
        f"MJCF {str(path)!r}: actuator {motors[0].name!r} must be a motor (gain 1, no bias) on the hinge",
    )
    model.actuator_ctrllimited[act] = 0
    model.actuator_forcelimited[act] = 0
    inertia = joint_inertia(model)
    require(
        abs(inertia - params.J) <= 1e-12 * params.J,
        f"MJCF {str(path)!r}: inertia about the hinge is {inertia!r} kg m^2 after writing J = {params.J!r}; "
        "the joint's body must carry all the inertia (no child bodies)",
    )
    return model, int(model.jnt_qposadr[0]), int(model.jnt_dofadr[0]), int(act)


def joint_inertia(model: mujoco.MjModel) -> float:
    """The 1x1 joint-space inertia M [kg m^2] of a one-dof model at qpos0 (MuJoCo 4: mj_fullM(m, d, M))."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    return float(mass[0, 0])


# --- the MJCF text of a Robot (the bundled arms are its output) -------------------------------------------------

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")


def _num(x: float) -> str:
    """A float written so that it reads back to the same double (repr), with -0 as 0."""
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


def _quat_x(angle: float) -> str:
    """The unit quaternion (w x y z) of a rotation by `angle` about x, exact for 0 and +-pi/2."""
    if angle == 0.0:
        return "1 0 0 0"
    return " ".join(_num(v) for v in (math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0))


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def mjcf_text(params: Robot, *, timestep: float = DEFAULT_TIMESTEP) -> str:
    """The MJCF of `params` (deterministic text; the committed assets are its output)."""
    n = params.n_joints
    mass_floor = {i: MUJOCO_MIN_MASS for i, lk in enumerate(params.links) if lk.mass < MUJOCO_MIN_MASS}
    lines = [
        f"<!-- {params.name}: generated by scripts/make_puma560_xml.py from mjilc.model.robot; do not edit by hand.",
        "  Joint i turns about z_(i-1) of the standard DH frames; q = 0 is the table's zero pose. Units SI.",
        "  Body i's frame is DH frame i-1 turned by q_i; its inertial element is link i's mass properties, placed",
        "  at Tz(d_i) Tx(a_i) Rx(alpha_i) (DH frame i). Geoms are display only: massless, colliding with nothing.",
        "  armature = G^2 Jm, damping = G^2 B (viscous), frictionloss = (f_c+ + f_c-)/2; the rest of the asymmetric",
        "  Coulomb friction is the constant joint torque -(f_c+ - f_c-)/2 of the custom numeric coulomb_offset,",
        "  which mjilc.plants.MujocoArm writes into qfrc_applied (MJCF has no constant joint torque).",
    ]
    if mass_floor:
        names = ", ".join(f"link{i + 1}" for i in mass_floor)
        lines.append(f"  {names}: mass 0 in the table; {MUJOCO_MIN_MASS!r} kg here, the least MuJoCo compiles for a moving")
        lines.append("  body (its centre of mass is on a fixed axis, so the mass enters no torque).")
    lines += [
        "  Friction constraints: solreffriction = (2 timesteps, 1), the stiffest refsafe allows; solimpfriction",
        "  d = 0.9999, so the creep under a held torque is (1 - d)/d of MuJoCo's default (see docs/arm.md). -->",
        f'<mujoco model="{params.name}">',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{_num(timestep)}" gravity="0 0 {_num(-params.gravity)}" integrator="implicitfast">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <default>",
        '    <geom contype="0" conaffinity="0" group="1" mass="0" rgba="0.7 0.7 0.75 1"/>',
        f'    <joint type="hinge" axis="0 0 1" limited="false" solreffriction="{_num(2 * timestep)} 1"'
        ' solimpfriction="0.9999 0.9999 0.001 0.5 2"/>',
        "  </default>",
        "  <custom>",
        f'    <numeric name="coulomb_offset" data="{_vec(-_band(d)[1] for d in params.drives)}"/>',
        "  </custom>",
        "  <worldbody>",
        '    <geom name="base" type="cylinder" size="0.08 0.02" pos="0 0 0.02" rgba="0.3 0.3 0.35 1"/>',
    ]
    indent = "    "
    parent_fixed = (rot_x(params.base_tilt), np.zeros(3))
    for i, (link, drive) in enumerate(zip(params.links, params.drives)):
        pos = parent_fixed[1]
        quat = _quat_x(params.base_tilt) if i == 0 else _quat_x(params.links[i - 1].alpha)
        lines.append(f'{indent}<body name="link{i + 1}" pos="{_vec(pos)}" quat="{quat}">')
        inner = indent + "  "
        lo, hi = drive.limits
        rng = f' range="{_num(lo)} {_num(hi)}"' if math.isfinite(lo) and math.isfinite(hi) else ""
        lines.append(
            f'{inner}<joint name="{JOINT_NAMES[i]}"{rng} armature="{_num(drive.armature)}" '
            f'damping="{_num(drive.damping)}" frictionloss="{_num(_band(drive)[0])}"/>'
        )
        R, p = dh_fixed(link)
        com = p + R @ np.array(link.com)
        mass = mass_floor.get(i, link.mass)
        lines.append(
            f'{inner}<inertial pos="{_vec(com)}" quat="{_quat_x(link.alpha)}" mass="{_num(mass)}" '
            f'diaginertia="{_vec(link.inertia)}"/>'
        )
        if link.d != 0.0:
            lines.append(f'{inner}<geom type="capsule" size="0.04" fromto="0 0 0 0 0 {_num(link.d)}"/>')
        if link.a != 0.0:
            lines.append(f'{inner}<geom type="capsule" size="0.035" fromto="0 0 {_num(link.d)} {_num(link.a)} 0 '
                         f'{_num(link.d)}"/>')
        if link.d == 0.0 and link.a == 0.0:
            lines.append(f'{inner}<geom type="sphere" size="0.03"/>')
        if i == n - 1:
            tool = p + R @ np.array(params.tool)
            lines.append(f'{inner}<site name="{TOOL_SITE}" pos="{_vec(tool)}" quat="{_quat_x(link.alpha)}" '
                         'size="0.015" rgba="1 0.4 0 1"/>')
        parent_fixed = (R, p)
        indent = inner
    for i in reversed(range(n)):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines.append("  </worldbody>")
    lines.append("  <actuator>")
    for i in range(n):
        lines.append(f'    <motor name="motor{i + 1}" joint="{JOINT_NAMES[i]}" gear="1" ctrllimited="false" '
                     'forcelimited="false"/>')
    lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _band(drive) -> tuple[float, float]:
    """(frictionloss, offset) [N m] of a drive's law as the MJCF text writes them: the static Coulomb laws' band
    ((f_c+ + f_c-)/2, (f_c+ - f_c-)/2); a Stribeck or LuGre law's Coulomb level and no offset (the plant writes
    its friction into the model through `mjilc.plants.mujoco.edit_spec` in any case)."""
    if isinstance(drive.friction, STATIC_COULOMB):
        return drive.frictionloss, drive.offset
    return drive.friction.joint_params(1.0).fc, 0.0


def _first_line(exc: Exception) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def plant_laws(friction, n: int, *, table: PerJointFriction, robot: str) -> PerJointFriction:
    """What `MujocoPlant` accepts as `friction=`: "table" (`table`, the robot's own laws), "none", a
    `PerJointFriction` or a sequence of n laws, each one MuJoCo models (`REPRESENTABLE`: Coulomb, asymmetric
    Coulomb, Stribeck, LuGre), or any object with per-joint fv, fc_pos, fc_neg (`PerJointFriction.coerce`)."""
    if isinstance(friction, str) and friction == "table":
        laws = table
    elif isinstance(friction, PerJointFriction):
        laws = friction
    elif isinstance(friction, (tuple, list)) and friction and all(isinstance(f, PlantFriction) for f in friction):
        laws = PerJointFriction(tuple(friction))
    else:
        return PerJointFriction.coerce(friction, n, table=table, robot=robot)
    require(laws.n_joints == n, f"friction has {laws.n_joints} joints, {robot} has {n}; give one per joint")
    for i, law in enumerate(laws.laws):
        require(type(law) in REPRESENTABLE, f"joint {i}: MuJoCo cannot represent plant friction "
                f"{type(law).__name__}; it models {', '.join(c.__name__ for c in REPRESENTABLE)}")
    return laws


class MujocoPlant:
    """A serial robot of n joints in MuJoCo with the `Plant` protocol of the n-joint core: the one MuJoCo plant
    class (`MujocoJoint`, the paper's joint from `assets/robot_joint.xml`, is its one-link case).

    `MujocoPlant(robot)` compiles the MJCF generated from the `Robot` (`mjcf_text`: links, drives, tool) and
    writes each joint's friction law, cogging and motor delay into it (`mjilc.plants.mujoco.edit_spec`, the one
    MjSpec editor); `MujocoPlant.from_mjcf(path, robot)` loads another MJCF file with the robot's joints
    (joint1..joint<n>, each driven by a gear-1 motor, and a site "tool") and edits it alike;
    `MujocoPlant.bundled(name)` is the bundled asset of "puma560" or "two_link".
    friction: "table" (the robot's own laws, the default), "none" (no damping, no Coulomb: the rigid body with
    armature only), a `PerJointFriction` or one law per joint (Coulomb, AsymmetricCoulomb, Stribeck, LuGre), or
    any object with per-joint fv, fc_pos, fc_neg. Per joint (docs/architecture.md): asymmetric Coulomb is the
    symmetric frictionloss plus a constant torque in `qfrc_applied`; Stribeck raises the joint's frictionloss to
    the level at its current velocity before every substep (the substeps then run one `mj_step` at a time);
    LuGre is MuJoCo's element (a dcmotor with a bristle state z in `d.act`). cogging: a
    `mjilc.plants.disturbances.Cogging` per joint (or None; one Cogging for a one-link robot); delay: the
    motors' delay in samples of T [s] (`mujoco_delay`). settings: timestep, integrator and friction-solver
    options; the friction time constant is 2 x timestep unless given.

    `step(torque, duration)` holds `torque` (shape (n,), N m) for duration / timestep substeps through
    `mujoco.mj_step(m, d, nstep)` and returns copies of (q, qd), carrying the solver's warm start from sample to
    sample (as `mj_step` does). `state()` is (q, qd, z) concatenated, z the LuGre joints' bristles in joint
    order. A one-link `MujocoPlant(single_joint(J, law))` compiles to the model of `MujocoJoint`
    (tests/test_mujoco_plant.py).
    """

    def __init__(self, robot: Robot, *, settings: MujocoSettings | None = None,
                 friction: FrictionName | PerJointFriction = "table", cogging=None, delay: int = 0,
                 T: float | None = None) -> None:
        self._setup(robot, settings, friction, None, cogging=cogging, delay=delay, T=T)

    @classmethod
    def from_mjcf(cls, path: str | Path, robot: Robot, *, settings: MujocoSettings | None = None,
                  friction: FrictionName | PerJointFriction = "table", cogging=None, delay: int = 0,
                  T: float | None = None) -> "MujocoPlant":
        """The MJCF file `path` (its masses and geometry) with `robot`'s friction written in."""
        self = cls.__new__(cls)
        self._setup(robot, settings, friction, Path(path), cogging=cogging, delay=delay, T=T)
        return self

    @classmethod
    def bundled(cls, name: str, *, settings: MujocoSettings | None = None,
                friction: FrictionName | PerJointFriction = "table") -> "MujocoPlant":
        """The bundled asset of the arm `name` ("puma560" or "two_link", `asset_path`) with its table."""
        require(name in ROBOTS, f"unknown robot {name!r}; choose one of {list(ROBOTS)}")
        return cls.from_mjcf(asset_path(name), arm_params(name), settings=settings, friction=friction)

    def _setup(self, robot: Robot, settings: MujocoSettings | None, friction, mjcf: Path | None, *,
               cogging=None, delay: int = 0, T: float | None = None) -> None:
        require(isinstance(robot, Robot), f"robot must be a Robot (single_joint(), puma560(), two_link()), got "
                                          f"{type(robot).__name__}")
        require(settings is None or isinstance(settings, MujocoSettings),
                f"settings must be a MujocoSettings, got {type(settings).__name__}")
        require(isinstance(delay, (int, np.integer)) and not isinstance(delay, bool) and delay >= 0,
                f"delay must be an integer >= 0 samples, got {delay!r}")
        require(delay == 0 or T is not None, "a delay in samples needs T= (the sample time) [s]")
        self.robot = robot.name
        self.params: Robot = robot
        self.n_joints = robot.n_joints
        self.friction = plant_laws(friction, self.n_joints, table=robot.friction, robot=robot.name)
        if settings is None and any(isinstance(law, LuGre) for law in self.friction):
            settings = LUGRE_SETTINGS  # the LuGre element's integrator (docs/lugre.md)
        self.settings = settings if settings is not None else MujocoSettings()
        self.mjcf = mjcf
        self.cogging, self.delay = cogging, int(delay)
        self._delay = mujoco_delay(delay, T, self.settings.timestep) if delay else (0.0, 0)
        self.model = self._build()
        self.data = mujoco.MjData(self.model)
        self._bind()
        self._site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)
        self._scratch = mujoco.MjData(self.model)
        self.reset()

    def _bind(self) -> None:
        """The per-joint quantities the stepper applies (model addresses, with motor k on joint k): asymmetric
        Coulomb's constant torques, Stribeck's (joint, f_c, f_s - f_c, 1/v_s), the LuGre bristles' act addresses."""
        laws = self.friction.laws
        self._offset = -np.array([law.offset if isinstance(law, STATIC_COULOMB) else 0.0 for law in laws])
        self._nstep_cache: tuple[float, int] = (math.nan, 0)
        self._stribecks = tuple((i, law.fc, law.fs - law.fc, 1.0 / law.vs) for i, law in enumerate(laws)
                                if isinstance(law, Stribeck))
        for i, _, _, _ in self._stribecks:
            self.model.dof_frictionloss[i] = laws[i].fs  # at rest: the breakaway level
        names = actuator_names(self.n_joints, "lugre")
        self._zadrs = tuple(int(self.model.actuator_actadr[mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, names[i])]) for i, law in enumerate(laws)
            if isinstance(law, LuGre))
        self._lugre_joints = tuple(i for i, law in enumerate(laws) if isinstance(law, LuGre))

    def _build(self) -> mujoco.MjModel:
        path, n = self.mjcf, self.n_joints
        if path is not None:
            from ..model import limits  # before MuJoCo prints "XML contains a 'NaN'" (docs/faults.md, Bounds)
            limits.check_mjcf_text(path)
        try:
            if path is None:
                path = f"<{self.robot} from params>"
                spec = mujoco.MjSpec.from_string(mjcf_text(self.params, timestep=self.settings.timestep))
            else:
                spec = mujoco.MjSpec.from_file(str(path))
        except Exception as exc:
            raise ConfigError(f"MJCF {str(path)!r} does not load: {_first_line(exc)}") from None
        names = [j.name for j in spec.joints]
        want = [f"joint{i + 1}" for i in range(n)]
        require(names == want and all(j.type == mujoco.mjtJoint.mjJNT_HINGE for j in spec.joints),
                f"MJCF {str(path)!r} must have exactly the hinge joints {want} of {self.robot}, it has {names}")
        motors = {a.target: a for a in spec.actuators}
        missing = [j for j in want if j not in motors]
        require(not missing, f"MJCF {str(path)!r} needs a motor on each joint; add "
                f"<motor joint=\"{missing[0] if missing else ''}\" gear=\"1\"/>")
        require(any(s.name == TOOL_SITE for s in spec.sites),
                f"MJCF {str(path)!r} needs a site named {TOOL_SITE!r} at the tool frame")
        edit_spec(spec, spec.joints, [motors[j] for j in want], self.friction, self.settings,
                  cogging=self.cogging, delay=self._delay)
        try:
            model = spec.compile()
        except Exception as exc:
            raise ConfigError(f"MJCF {str(path)!r} does not compile: {_first_line(exc)}") from None
        from ..model import limits  # NaN or a tool site 1e30 m away compiles in MuJoCo (docs/faults.md, Bounds)
        limits.check_model(model, f"MJCF {str(path)!r}")
        require(model.nv == n and model.nq == n, f"MJCF {str(path)!r} must have {n} degrees of freedom, it has {model.nv}")
        for i in range(n):
            act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor{i + 1}")
            require(act == i and model.actuator_trnid[i, 0] == i
                    and model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_NONE
                    and model.actuator_gainprm[i, 0] == 1.0 and model.actuator_gear[i, 0] == 1.0,
                    f"MJCF {str(path)!r}: actuator {i} must be motor{i + 1}, gear 1, no bias, on {want[i]}")
        model.actuator_ctrllimited[:n] = 0
        model.actuator_forcelimited[:n] = 0
        return model

    # --- the plant protocol ----------------------------------------------------------------------------

    @property
    def timestep(self) -> float:
        """MuJoCo's timestep [s] (`settings.timestep`)."""
        return self.settings.timestep

    def _vector(self, name: str, value, unit: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
        if arr is not None and arr.ndim == 0:  # a float: one joint's value (mjilc.core; any other n is refused below)
            arr = arr.reshape(1)
        if arr is None or arr.shape != (self.n_joints,):
            raise ConfigError(f"{name} must have shape ({self.n_joints},) for {self.robot}, got {value!r}")
        if not np.all(np.isfinite(arr)):
            raise ConfigError(f"{name} must be finite, got {arr.tolist()!r} {unit}")
        return arr

    def reset(self, q=None, qd=None, z=None) -> None:
        """Place the robot at q [rad] (default zeros) with velocity qd [rad/s] (default zeros); z [rad]: the LuGre
        joints' bristle deflections in joint order (default zeros, unloaded; only with LuGre friction)."""
        q = np.zeros(self.n_joints) if q is None else self._vector("q", q, "rad")
        qd = np.zeros(self.n_joints) if qd is None else self._vector("qd", qd, "rad/s")
        from ..model import limits  # MuJoCo resets a pose past 1e10 and goes on (docs/faults.md, Bounds)
        limits.check_vector("q", q, "angle", "rad")
        limits.check_vector("qd", qd, "speed", "rad/s")
        nz = len(self._zadrs)
        if z is not None:
            zs = np.asarray(z, dtype=float).reshape(-1)
            require(zs.shape == (nz,) and bool(np.all(np.isfinite(zs))),
                    f"z must be {nz} finite bristle deflections [rad] (one per LuGre joint), got {z!r}")
        mujoco.mj_resetData(self.model, self.data)
        self.data.qfrc_applied[:] = self._offset  # mj_resetData zeroes it
        self.data.qpos[:] = q
        self.data.qvel[:] = qd
        if z is not None:
            self.data.act[list(self._zadrs)] = zs
        mujoco.mj_forward(self.model, self.data)

    def substeps(self, duration: float) -> int:
        """duration / timestep as a whole number, or `ConfigError` (`MujocoSettings.substeps`, the one check)."""
        cached_duration, cached_n = self._nstep_cache
        if duration == cached_duration:
            return cached_n
        check_duration(duration)
        n = self.settings.substeps(duration)
        self._nstep_cache = (duration, n)
        return n

    def step(self, torque, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Hold `torque` (n,) [N m] for `duration` [s]; return (q, qd) after it."""
        n = self.substeps(duration)
        self.data.ctrl[:self.n_joints] = self._vector("torque", torque, "N m")
        if self._stribecks:
            self._step_stribeck(n)
        else:
            mujoco.mj_step(self.model, self.data, n)
        return self.data.qpos.copy(), self.data.qvel.copy()

    def _step_stribeck(self, n: int) -> None:
        """n substeps, each after setting every Stribeck joint's frictionloss to f_c + (f_s - f_c) e^{-(v/v_s)^2}
        at its current velocity v (eq. 6)."""
        m, d = self.model, self.data
        limit, qvel, step, exp = m.dof_frictionloss, d.qvel, mujoco.mj_step, math.exp
        for _ in range(n):
            for i, fc, dfs, k in self._stribecks:
                w = qvel[i] * k
                limit[i] = fc + dfs * exp(-w * w)
            step(m, d, 1)

    def lockstep(self) -> MujocoLanes | None:
        """The lanes the lock-step batch steps this plant through (`mjilc.core.MujocoLanes`: motor k drives joint
        k, checked when the model is built; q = qpos, qd = qvel; the warm start carried, as `mj_step` does), or
        None with Stribeck friction (its per-substep update runs in `step`) and for a subclass that overrides
        `step`."""
        if type(self).step is not MujocoPlant.step or self._stribecks:
            return None
        lanes = tuple(range(self.n_joints))
        return MujocoLanes(self.model, self.data, lanes, lanes, lanes)

    def state(self) -> np.ndarray:
        """(q, qd, z) as one flat vector of length 2n + (the number of LuGre joints)."""
        if self._zadrs:
            return np.concatenate([self.data.qpos, self.data.qvel, self.data.act[list(self._zadrs)]])
        return np.concatenate([self.data.qpos, self.data.qvel])

    def set_state(self, s) -> None:
        s = np.asarray(s, dtype=float)
        n, nz = self.n_joints, len(self._zadrs)
        require(s.shape == (2 * n + nz,), f"state must have shape ({2 * n + nz},), got {s.shape}")
        self.reset(s[:n], s[n:2 * n], s[2 * n:] if nz else None)

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel.copy()

    @property
    def friction_torque(self) -> np.ndarray:
        """Friction of the last substep per joint [N m]: qfrc_constraint plus the constant offset; a LuGre joint's
        -(sigma0 z + sigma1 z') at the current state (it opposes the motion; viscous friction not included)."""
        out = self.data.qfrc_constraint.copy() + self._offset
        for i, adr in zip(self._lugre_joints, self._zadrs):
            fr, v, z = self.friction[i], float(self.data.qvel[i]), float(self.data.act[adr])
            out[i] = -(lugre_torque(fr, v, z) - fr.sigma2 * v)
        return out

    # --- rigid-body quantities (a scratch MjData; the simulation state is untouched) --------------------

    def _at(self, q, qd=None) -> mujoco.MjData:
        d = self._scratch
        d.qpos[:] = self._vector("q", q, "rad")
        d.qvel[:] = 0.0 if qd is None else self._vector("qd", qd, "rad/s")
        d.qacc[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, d)
        return d

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) [kg m^2], armature included (mj_fullM)."""
        d = self._at(q)
        M = np.zeros((self.n_joints, self.n_joints))
        mujoco.mj_fullM(self.model, d, M)  # MuJoCo 4 argument order: (m, d, dst)
        return M

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The joint torque [N m] that gives acceleration qdd at (q, qd): M qdd + c + g + damping qd
        (mj_inverse; no Coulomb friction, no constraint forces)."""
        d = self._at(q, qd)
        d.qacc[:] = self._vector("qdd", qdd, "rad/s^2")
        saved = self.model.opt.disableflags
        self.model.opt.disableflags = saved | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
        try:
            mujoco.mj_inverse(self.model, d)
        finally:
            self.model.opt.disableflags = saved
        return d.qfrc_inverse.copy()

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) [N m]: the torque that holds the arm still against gravity (mj_inverse at qd = qdd = 0)."""
        zero = np.zeros(self.n_joints)
        return self.inverse_dynamics(q, zero, zero)

    def bias(self, q, qd) -> np.ndarray:
        """C(q, qd) qd + g(q) [N m] (MuJoCo's qfrc_bias; no damping)."""
        return self._at(q, qd).qfrc_bias.copy()

    def tool_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame (position [m], rotation matrix) in the world at q (the model's site "tool")."""
        require(self._site >= 0, f"{self.robot}'s MJCF has no site {TOOL_SITE!r}; tool_pose needs one at the tool")
        d = self._at(q)
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy()

    def describe(self) -> dict:
        return {
            "plant": "mujoco_arm",
            "robot": self.robot,
            "mujoco_version": mujoco.__version__,
            "mjcf": str(self.mjcf) if self.mjcf is not None else "generated from params",
            **self.settings.as_dict(),
            "friction": ({"fv": list(self.friction.fv), "fc_pos": list(self.friction.fc_pos),
                          "fc_neg": list(self.friction.fc_neg)}
                         if all(isinstance(law, STATIC_COULOMB) for law in self.friction)
                         else [law.describe() for law in self.friction]),
            **({"cogging": self.cogging.describe() if not isinstance(self.cogging, (tuple, list))
                else [c.describe() if c is not None else None for c in self.cogging]}
               if self.cogging is not None else {}),
            **({"delay_samples": self.delay} if self.delay else {}),
        }



class MujocoJoint(MujocoPlant):
    """The paper's joint in MuJoCo: the one-link case of `MujocoPlant`.

    Built from `assets/robot_joint.xml` (or `mjcf`) with J, the friction law, cogging and delay written in by the
    same MjSpec editor (`edit_spec`).

    Kept with its former constructor, `MujocoJoint(params, timestep, *, settings, mjcf, friction, cogging, delay,
    T)`, and the (N,) edge of one joint: `position`, `velocity` and `friction_torque` are floats, `step(torque,
    duration)` takes and returns floats (the scalar hot loop; `lockstep()` offers the batch's scalar stepper),
    `reset(position, velocity, bristle)` and `state()` (x, x'[, z]) as before. `params` is the `JointParams`
    and `friction` the one law (a `MujocoPlant`'s are the `Robot` and the `PerJointFriction`). It compiles to
    the model of `MujocoPlant(single_joint(J, law))` (tests/test_mujoco_plant.py).

    `step(torque, duration)` sets the motor's control to `torque` and calls `mujoco.mj_step` for
    duration / timestep substeps (it must be a whole number), from a zero solver warm start (the substeps
    within the sample warm-start each other): the policy of `mujoco.rollout`, so that `mjilc.control.batch` gives
    this plant's results to the bit (docs/batch.md). `friction_torque` is the friction MuJoCo
    applied in the last substep (`qfrc_constraint` of the dof; it opposes the motion).

    `friction` (a `PlantFriction`) replaces params.fc and params.fv when given; None is Coulomb friction
    from `params`, exactly the behaviour without the argument. Then `params` is `friction.joint_params(J)`
    (J and the Coulomb-viscous summary) and `friction` the model. Stribeck friction updates frictionloss
    before every substep; asymmetric Coulomb adds a constant offset torque (see the module docstring).
    LuGre friction adds MuJoCo's LuGre element; without `settings` it then runs `LUGRE_SETTINGS` (explicit
    Euler at 5e-5 s, or at `timestep` when given), and `state()` is (x, x', z).

    Parameters
    ----------
    params : JointParams, default JointParams()
        The joint's J [kg m^2], f_c [N m] and f_v [N m s/rad].
    timestep : float or None, default None
        MuJoCo's timestep [s] (None: 1e-4 s, T/100 at the paper's T; 5e-5 s for LuGre); T / timestep must be
        a whole number.
    settings : MujocoSettings or None, default None
        MuJoCo's options (integrator, friction constraint's solref/solimp); None: the defaults above.
    mjcf : str, pathlib.Path or None, default None
        An MJCF file of the joint instead of the built-in model.
    friction : PlantFriction or None, default None
        The plant friction (`Coulomb`, `Stribeck`, `AsymmetricCoulomb` or `LuGre`); None: Coulomb from `params`.
    cogging : mjilc.plants.disturbances.Cogging or None, default None
        A cogging torque added as MuJoCo's cogging element.
    delay : int, default 0
        An actuator delay [samples of T], >= 0; needs `T`.
    T : float or None, default None
        The sample time [s], needed for a delay.

    Raises
    ------
    mjilc.ConfigError
        If `params` is not a `JointParams`, the friction cannot be represented in MuJoCo, `timestep` disagrees
        with `settings`, or a delay is given without T.

    Examples
    --------
    >>> from mjilc import AnalyticJoint, MujocoJoint
    >>> plant = MujocoJoint()  # the paper's joint, timestep 1e-4 s
    >>> plant.reset(0.0, 0.0)
    >>> x, v = plant.step(0.1, 0.01)  # inside the breakaway band: MuJoCo's soft friction creeps (1e-9 rad)
    >>> abs(x) < 1e-6
    True
    >>> exact = AnalyticJoint()
    >>> exact.reset(x, v)
    >>> x1, v1 = plant.step(0.3, 0.01)
    >>> x2, v2 = exact.step(0.3, 0.01)
    >>> round(v1, 4), round(v2, 4)  # breakaway: MuJoCo and the closed form
    (0.1058, 0.1058)
    """

    n_joints = 1

    def __init__(
        self,
        params: JointParams = JointParams(),
        timestep: float | None = None,
        *,
        settings: MujocoSettings | None = None,
        mjcf: str | Path | None = None,
        friction: PlantFriction | None = None,
        cogging=None,
        delay: int = 0,
        T: float | None = None,
    ) -> None:
        if not isinstance(params, JointParams):
            raise ConfigError(f"params must be a JointParams, got {type(params).__name__}")
        require(delay == 0 or T is not None, "a delay in samples needs T= (the sample time) [s]")
        self.friction = as_plant_friction(friction, params)
        if type(self.friction) not in REPRESENTABLE:
            raise ConfigError(f"MujocoJoint cannot represent plant friction {type(self.friction).__name__}; it models "
                              f"{', '.join(c.__name__ for c in REPRESENTABLE)} (use analytic_plant for others)")
        if friction is not None:
            params = self.friction.joint_params(params.J)
        if settings is None:
            if isinstance(self.friction, LuGre):  # the LuGre element's integrator (docs/lugre.md)
                settings = replace(LUGRE_SETTINGS, timestep=LUGRE_SETTINGS.timestep if timestep is None else timestep)
            else:
                settings = MujocoSettings(timestep=DEFAULT_TIMESTEP if timestep is None else timestep)
        elif timestep is not None and timestep != DEFAULT_TIMESTEP and timestep != settings.timestep:
            raise ConfigError(f"timestep={timestep!r} s disagrees with settings.timestep={settings.timestep!r} s")
        self.params = params
        self.settings = settings
        self.mjcf = mjcf
        lugre = self.friction if isinstance(self.friction, LuGre) else None
        from .disturbances import mujoco_delay

        self.cogging, self.delay = cogging, int(delay)
        # what `__deepcopy__` rebuilds from (the MjData views bound below would not follow a plain deep copy)
        self._init = (params, settings, mjcf, friction, cogging, int(delay), T)
        self.model, self._qadr, self._dadr, self._act = build_model(
            params, settings, mjcf, lugre=lugre, cogging=cogging,
            delay=mujoco_delay(delay, T, settings.timestep) if delay else (0.0, 0))
        # LuGre: the address of the bristle state z in d.act (the element's only state), else None
        self._zadr = None if lugre is None else int(
            self.model.actuator_actadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR,
                                                         actuator_names(1, "lugre")[0])])
        self.data = mujoco.MjData(self.model)
        self._ctrl, self._qpos, self._qvel = self.data.ctrl, self.data.qpos, self.data.qvel  # never reassigned
        self._warm = self.data.qacc_warmstart
        self._nstep_cache: tuple[float, int] = (math.nan, 0)
        # Stribeck: (f_c, f_s - f_c, 1/v_s) of the frictionloss update; asymmetric: the constant offset torque
        fr = self.friction
        self._stribeck = (fr.fc, fr.fs - fr.fc, 1.0 / fr.vs) if isinstance(fr, Stribeck) else None
        self._offset = -fr.offset if isinstance(fr, AsymmetricCoulomb) else 0.0
        if self._stribeck is not None:
            self.model.dof_frictionloss[self._dadr] = fr.fs  # at rest: the breakaway level
        self.data.qfrc_applied[self._dadr] = self._offset
        # what the inherited rigid-body methods (`mass_matrix`, `inverse_dynamics`, `bias`) read
        self.robot, self._site, self._scratch = "single_joint", -1, mujoco.MjData(self.model)

    def __deepcopy__(self, memo: dict) -> "MujocoJoint":
        """A new joint built from the same arguments, in the state of this one (e.g. the twin plant of a model-free
        learner, `mjilc.learning.driver.Learner`): a plain deep copy would keep the ctrl/qpos/qvel views of the old MjData."""
        params, settings, mjcf, friction, cogging, delay, T = self._init
        twin = type(self)(params, settings=settings, mjcf=mjcf, friction=friction, cogging=cogging, delay=delay, T=T)
        twin.set_state(self.state())
        memo[id(self)] = twin
        return twin

    def reset(self, position: float = 0.0, velocity: float = 0.0, bristle: float = 0.0) -> None:
        """Place the joint at `position` [rad] with `velocity` [rad/s]; `bristle`: the LuGre deflection z [rad]
        (only with LuGre friction; 0 is unloaded)."""
        position, velocity = check_state(position, velocity)
        bristle = finite("bristle", bristle, "rad")
        require(bristle == 0.0 or self._zadr is not None,
                f"bristle = {bristle!r} rad needs LuGre friction; this joint has {self.friction.kind} friction")
        mujoco.mj_resetData(self.model, self.data)
        self.data.qfrc_applied[self._dadr] = self._offset  # mj_resetData zeroes it
        self.data.qpos[self._qadr] = position
        self.data.qvel[self._dadr] = velocity
        if self._zadr is not None:
            self.data.act[self._zadr] = bristle
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> np.ndarray:
        """(x [rad], x' [rad/s]), then z [rad] with LuGre friction: a new flat array."""
        d = self.data
        s = [d.qpos[self._qadr], d.qvel[self._dadr]]
        if self._zadr is not None:
            s.append(d.act[self._zadr])
        return np.array(s, dtype=float)

    def set_state(self, s) -> None:
        """Set the state from `state()`'s layout (the time and the solver's warm start are reset)."""
        a = np.asarray(s, dtype=float).reshape(-1)
        n = 2 if self._zadr is None else 3
        require(a.shape == (n,) and bool(np.all(np.isfinite(a))),
                f"state must be {n} finite numbers (x, velocity{', z' if n == 3 else ''}), got "
                f"{np.asarray(s).tolist()!r}")
        self.reset(*a.tolist())

    @property
    def position(self) -> float:
        """Joint angle x [rad]."""
        return float(self.data.qpos[self._qadr])

    @property
    def velocity(self) -> float:
        """Joint velocity x' [rad/s]."""
        return float(self.data.qvel[self._dadr])

    @property
    def friction_torque(self) -> float:
        """Friction torque [N m] of the last substep (`qfrc_constraint`; the dof's only constraint), plus the
        constant offset torque of asymmetric Coulomb friction. Viscous friction is not included.
        LuGre: -(sigma0 z + sigma1 z') at the current state (it opposes the motion; sigma2 v not included)."""
        if self._zadr is not None:
            fr, v, z = self.friction, self.velocity, float(self.data.act[self._zadr])
            return -(lugre_torque(fr, v, z) - fr.sigma2 * v)
        return float(self.data.qfrc_constraint[self._dadr]) + self._offset

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        """Hold `torque` [N m] for `duration` [s] (a whole number of timesteps); return (position, velocity).

        The hot path of every MuJoCo experiment: the array views of MjData are bound once in __init__
        (each `d.qpos` access builds a new view, ~0.2 us) and read with `.item`."""
        cached, n = self._nstep_cache
        if duration != cached:
            n = self.substeps(duration)
        check_torque(torque)
        self._ctrl[self._act] = torque
        self._warm.fill(0.0)  # every sample starts from a zero solver warm start, as `mujoco.rollout` does
        if self._stribeck is None:
            if self._offset:
                self.data.qfrc_applied[self._dadr] = self._offset
            mujoco.mj_step(self.model, self.data, n)
        else:
            self._step_stribeck(n)
        return self._qpos.item(self._qadr), self._qvel.item(self._dadr)

    def lockstep(self) -> MujocoLanes | None:
        """The lanes the lock-step batch steps this joint through (`mjilc.core.MujocoLanes`: motor, qpos and qvel
        addresses, the asymmetric offset, a zero warm start per sample), or None for Stribeck friction (its
        per-substep update runs in `step`) and for a subclass that overrides `step`."""
        if self._stribeck is not None or type(self).step is not MujocoJoint.step:
            return None
        offsets = ((self._dadr, self._offset),) if self._offset else ()
        return MujocoLanes(self.model, self.data, (self._act,), (self._qadr,), (self._dadr,), offsets,
                           zero_warmstart=True, scalar=True)

    def _step_stribeck(self, n: int) -> None:
        """n substeps, each after setting frictionloss to f_c + (f_s - f_c) e^{-(v/v_s)^2} at the current v."""
        fc, dfs, k = self._stribeck
        m, d, i = self.model, self.data, self._dadr
        limit, qvel, step, exp = m.dof_frictionloss, d.qvel, mujoco.mj_step, math.exp
        for _ in range(n):
            w = qvel[i] * k
            limit[i] = fc + dfs * exp(-w * w)
            step(m, d, 1)

    def describe(self) -> dict:
        """JSON-able: the plant, MuJoCo's version, the MJCF, the settings, the friction (and cogging, delay)."""
        return {
            "plant": "mujoco",
            "mujoco_version": mujoco.__version__,
            "mjcf": str(self.mjcf) if self.mjcf is not None else "bundled:robot_joint.xml",
            **self.settings.as_dict(),
            "friction": self.friction.describe(),
            **({"cogging": self.cogging.describe()} if self.cogging is not None else {}),
            **({"delay_samples": self.delay} if self.delay else {}),
        }


__all__ = ["DEFAULT_TIMESTEP", "FrictionName", "LUGRE_SETTINGS", "MujocoJoint", "MujocoPlant", "MujocoSettings",
           "REPRESENTABLE", "ROBOT_ASSETS", "TOOL_SITE", "actuator_names", "add_cogging", "add_lugre", "asset_path",
           "JOINT_NAMES", "build_model", "edit_spec", "mjcf_text", "joint_inertia", "plant_laws", "write_friction", "write_options"]
