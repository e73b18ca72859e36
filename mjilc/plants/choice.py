"""`plant_for(robot, kind, ...)`: the plant class chosen by the robot (its number of joints, its friction law)
and the kind of simulation, the one place that knows which class simulates what (docs/architecture.md).

| kind | one joint (`single_joint(J, law)`) | n joints (an arm's table) |
|---|---|---|
| "mujoco" | `MujocoPlant` for every n: its one-link case `MujocoJoint` (`assets/robot_joint.xml`; Coulomb, asymmetric, Stribeck, LuGre; cogging, delay) | `MujocoPlant.from_mjcf` (the bundled asset or `mjcf`) |
| "analytic" / "exact" | `analytic_plant`: `AnalyticJoint` (closed form, Coulomb), `IntegratedJoint` (Stribeck, asymmetric, or with cogging), `LuGreJoint` | `ReferenceArm` (Pinocchio + exact stick-slip) |
| "integrated" | `IntegratedJoint` (DOP853 with stick/slip events) for a static law | refused |
| "lugre" | `LuGreJoint` for a LuGre law | refused |
| "pinocchio" | refused | `ReferenceArm` |

Around the plant: `drift` (a `mjilc.plants.drift` law: `DriftingPlant` rebuilding it with each trial's friction),
`delay` (the exact plants' `DelayedDrive`; MuJoCo's own motor delay), `drive_limit` (`ClippedDrive`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import ConfigError, require
from ..model.friction import Coulomb, LuGre, PlantFriction, as_plant_friction
from ..model.joint import JointParams

PLANT_KINDS = ("mujoco", "analytic", "exact", "integrated", "lugre", "pinocchio")


def coulomb_or_law(robot) -> PlantFriction | None:
    """A one-link robot's friction law as the single-joint plants take it: None for the Coulomb friction of
    its own f_c, f_v (the plants' default, eq. 28), else the law (Stribeck, asymmetric, LuGre, ...)."""
    law = robot.drives[0].friction
    return None if law == Coulomb.from_joint(robot.joint_params) else law


def plant_for(robot, kind: str = "mujoco", *, settings: Any = None, mjcf: str | Path | None = None,
              T: float | None = None, drift: Any = None, cogging: Any = None, delay: int = 0,
              drive_limit: tuple[float, float] | None = None):
    """A fresh plant of `robot` (a `mjilc.model.robot.Robot`) simulated by `kind` (`PLANT_KINDS`, table above).

    settings: the `MujocoSettings` (None: the defaults); mjcf: another MJCF file of the robot; T: the sample
    time [s] (MuJoCo's motor delay in samples); drift, cogging, delay [samples], drive_limit (u_min, u_max)
    [N m]: the single joint's drifting friction, cogging torque and actuator delay, and the drive limit (on an arm
    per joint: each side a number or one per joint)."""
    require(kind in PLANT_KINDS, f"plant must be one of {PLANT_KINDS}, got {kind!r}")
    if robot.n_joints > 1:  # the choice of class: an arm's plants
        if drift is not None or cogging is not None or delay:
            raise ConfigError(f"drift, cogging and delay are the single joint's; {robot.name} takes none of them")
        arm = None
        if kind == "mujoco":  # the one MuJoCo plant: the robot's bundled asset (or `mjcf`) with its laws
            from .mujoco import MujocoPlant, asset_path

            arm = MujocoPlant.from_mjcf(mjcf if mjcf is not None else asset_path(robot.name), robot, settings=settings)
        elif kind in ("analytic", "exact", "pinocchio"):
            from .reference import ReferenceArm

            arm = ReferenceArm(robot.name, params=robot)
        if arm is not None:
            if drive_limit is not None:  # [plant] u_max: the drive clips each joint's torque (mjilc.plants.drive)
                from .drive import ClippedDrive

                return ClippedDrive(arm, *drive_limit)
            return arm
        raise ConfigError(f"plant kind {kind!r} is a single joint's; an arm takes \"mujoco\" or \"analytic\" "
                          "(the Pinocchio reference arm)")
    if kind == "pinocchio":
        raise ConfigError("plant kind \"pinocchio\" is the arms' reference; a single joint takes \"analytic\"")
    J, law = robot.joint_params, coulomb_or_law(robot)
    if drift is not None:  # the friction follows the law trial by trial (cogging, delay refused with drift)
        from .drift import DriftingPlant

        def build(f: PlantFriction):
            return _joint_plant(J, f, kind, settings=settings, mjcf=mjcf, T=None, cogging=None, delay=0)

        plant = DriftingPlant(build, robot.drives[0].friction, drift)
    else:
        plant = _joint_plant(J, law, kind, settings=settings, mjcf=mjcf, T=T, cogging=cogging, delay=delay)
    if drive_limit is not None:  # [plant] u_max: the drive clips the torque (mjilc.plants.drive)
        from .drive import ClippedDrive

        plant = ClippedDrive(plant, *drive_limit)
    return plant


def _joint_plant(J, law: PlantFriction | None, kind: str, *, settings, mjcf, T, cogging, delay: int):
    """The single joint's plant of `kind` with friction `law` (None: Coulomb from J's f_c, f_v)."""
    if kind == "mujoco":  # MuJoCo carries cogging and delay natively (a cogging dcmotor, the motor's delay)
        from .mujoco import MujocoJoint

        return MujocoJoint(J, settings=settings, mjcf=mjcf, friction=law, cogging=cogging, delay=delay, T=T)
    from .integrated import IntegratedJoint
    from .lugre import LuGreJoint

    if kind == "integrated":
        require(not isinstance(law, LuGre), "plant kind \"integrated\" takes a static friction law; LuGre's "
                                            "bristle state needs kind \"lugre\"")
        plant = IntegratedJoint(J, law, cogging=cogging)
    elif kind == "lugre":
        require(isinstance(law, LuGre), f"plant kind \"lugre\" needs a LuGre friction law, got "
                                        f"{type(law).__name__ if law is not None else 'Coulomb'}")
        plant = LuGreJoint(J, law)
    elif cogging is not None:  # no closed form with cogging: the integrated exact plant carries it
        plant = IntegratedJoint(J, law, cogging=cogging)
    else:
        plant = analytic_plant(J, law)
    if delay:  # the exact plants' delay: a queue of torques (mjilc.plants.disturbances.DelayedDrive)
        from .disturbances import DelayedDrive

        plant = DelayedDrive(plant, delay)
    return plant


def analytic_plant(params: JointParams = JointParams(), friction: PlantFriction | None = None):
    """The non-MuJoCo plant for `friction`: `AnalyticJoint` (exact, closed form) for None or Coulomb friction,
    `LuGreJoint` (LSODA, ~1e-11 rad) for LuGre friction, else `IntegratedJoint` (DOP853 with stop events,
    ~1e-11 rad). J comes from `params`; a given `friction` replaces params.fc and params.fv (as in
    `MujocoJoint(..., friction=)`)."""
    from .analytic import AnalyticJoint
    from .integrated import IntegratedJoint
    from .lugre import LuGreJoint

    fr = as_plant_friction(friction, params)
    if friction is None:
        return AnalyticJoint(params)
    if isinstance(fr, Coulomb):
        return AnalyticJoint(fr.joint_params(params.J))
    if isinstance(fr, LuGre):
        return LuGreJoint(params, fr)
    return IntegratedJoint(params, fr)


__all__ = ["PLANT_KINDS", "analytic_plant", "coulomb_or_law", "plant_for"]
