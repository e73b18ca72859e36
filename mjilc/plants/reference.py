"""The reference arm as a runnable plant: Pinocchio's rigid body with the table's exact stick-slip friction.

`ReferenceArm("puma560" | "two_link")` is a `StickSlipArm` (exact per-joint Coulomb stick-slip, events located
by DOP853, docs/stickslip.md) whose mass matrix M(q) (CRBA, armature included) and bias C(q, qd) qd + g(q)
(RNEA with qdd = 0) come from `PinocchioArm`, built from the parameter table and not from the MJCF, and whose
friction is the table's viscous and asymmetric Coulomb friction referred to the joint (or "none", or any
per-joint fv, fc_pos, fc_neg). It shares no code with `MujocoArm`, so the two plants check each other.

Pinocchio is an extra: without it the constructor raises `ConfigError` naming `pip install 'mjilc[reference]'`.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, require
from ..model.robot import ROBOTS, ArmParams, arm_params
from .pinocchio import PinocchioArm
from ..model.friction import PerJointFriction
from .stickslip import StickSlipArm

__all__ = ["ReferenceArm"]


class ReferenceArm(StickSlipArm):
    """The independent reference arm, an `mjilc.core.Plant` with n_joints = 6 (PUMA 560) or 2 (two-link).

    robot: "puma560" or "two_link"; params: another table of that robot (e.g. with a payload); friction:
    "table" (default), "none" (the rigid body with armature only), a `PerJointFriction` (or one Coulomb or
    AsymmetricCoulomb law per joint, or an object with per-joint fv, fc_pos, fc_neg); rtol, atol: the DOP853
    tolerances between events.

    `params` is the `ArmParams` (as for `MujocoArm`), `friction` the `PerJointFriction` in effect, `rigid` the
    `PinocchioArm` (M, g, bias, FK). `step(torque, duration)` holds the torque (n,) [N m] for duration [s].
    """

    def __init__(self, robot: str = "puma560", *, params: ArmParams | None = None, friction="table",
                 rtol: float = 1e-10, atol: float = 1e-12, max_events: int = 200) -> None:
        if robot not in ROBOTS:
            raise ConfigError(f"unknown robot {robot!r}; choose one of {list(ROBOTS)}")
        if params is not None:
            require(isinstance(params, ArmParams) and params.name == robot,
                    f"params must be an ArmParams of {robot}, got {getattr(params, 'name', type(params).__name__)!r}")
        table = params if params is not None else arm_params(robot)
        fr = PerJointFriction.coerce(friction, table.n_joints, table=table.friction, robot=robot)
        self.rigid = PinocchioArm(robot, params=table)  # ConfigError with the install line without pinocchio
        super().__init__(self.rigid.mass_matrix, self.rigid.bias, fr.fv, fr.fc_pos, fr.fc_neg, rtol=rtol, atol=atol,
                         max_events=max_events)
        self.friction = fr
        self.params = table
        self.robot = robot

    def tool_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame (position [m], rotation matrix) in the world at q (Pinocchio's frame)."""
        return self.rigid.tool_pose(q)

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) [N m], the torque that holds the arm still."""
        return self.rigid.gravity_torque(q)

    def mass_matrix(self, q) -> np.ndarray:
        return self.rigid.mass_matrix(q)

    def describe(self) -> dict:
        return {"plant": "reference_arm", "robot": self.robot, "pinocchio_version": self.rigid.version,
                "method": "Pinocchio CRBA/RNEA; DOP853 between stick/slip events, stick set by a box QP",
                "rtol": self.rtol, "atol": self.atol, "n_joints": self.n_joints, "friction": self.friction.describe()}
