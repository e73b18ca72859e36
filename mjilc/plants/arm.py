"""Serial arms in MuJoCo: the former constructor by arm name (`MujocoArm`) and the names kept for old callers.
`MujocoPlant`, the one MuJoCo plant for n joints, and `mjcf_text`, the MJCF of a `Robot`, live in
`mjilc.plants.mujoco` and are re-exported here. The bundled arms are the PUMA 560 (`assets/puma560.xml`) and a
two-link planar arm (`assets/two_link.xml`).

Both MJCF files are generated from the parameter tables of `mjilc.model.robot` by `mjcf_text` (run
`scripts/make_puma560_xml.py` after changing a table; a test holds the committed files equal to the tables).
Each DH link i is a body whose frame is DH frame i-1 turned by q_i about its z axis, so the hinge angle is the
DH joint variable (q = 0 is `qz`); the next body sits at Tz(d_i) Tx(a_i) Rx(alpha_i). Mass properties are
explicit `inertial` elements; geoms are display only (massless, colliding with nothing).

Friction per joint (docs/arm.md): viscous f_v as `damping` (integrated implicitly by implicitfast), the
asymmetric Coulomb band [-f_c-, f_c+] as a symmetric `frictionloss` (f_c+ + f_c-)/2 plus the constant torque
-(f_c+ - f_c-)/2 in `qfrc_applied` (the model's custom numeric `coulomb_offset` carries it). This is exact:
moving positive the friction is (f_c+ + f_c-)/2 + (f_c+ - f_c-)/2 = f_c+, moving negative -f_c-, and the joint
sticks while the other torques lie in the band. The friction constraints use the single joint's stiff
settings (time constant 2 timesteps, impedance 0.9999), which give a creep (1 - d)/d * tau (M^-1)_ii * d *
timeconst / 2 of order 1e-8 rad/s for these inertias.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError, require
from ..model.friction import PerJointFriction
from ..model.robot import ROBOTS, Robot, arm_params
from .mujoco import DEFAULT_TIMESTEP, JOINT_NAMES, TOOL_SITE, FrictionName, MujocoPlant, MujocoSettings, mjcf_text
from .mujoco import asset_path  # the one asset lookup ("single_joint", "puma560", "two_link"), kept importable here

class FrictionTable(PerJointFriction):
    """Former name: `FrictionTable(fv, fc_pos, fc_neg)` is `PerJointFriction.from_levels(fv, fc_pos, fc_neg)`
    (`mjilc.model.friction`); `FrictionTable.of`, `.none` and `.viscous_only` are `PerJointFriction`'s."""

    def __new__(cls, fv, fc_pos, fc_neg):  # type: ignore[misc]
        return PerJointFriction.from_levels(fv, fc_pos, fc_neg)


class MujocoArm(MujocoPlant):
    """The former constructor of `MujocoPlant` by arm name, kept: `MujocoArm(robot, *, params, mjcf, friction,
    settings, timestep)`.

    robot: "puma560" or "two_link". params: another table of that robot (e.g. a learner's nominal model,
    `Robot.with_model_error`), compiled from `mjcf_text(params)` (= `MujocoPlant(params)`); mjcf: another MJCF
    file with the same joints (= `MujocoPlant.from_mjcf(mjcf, table)`); default the bundled asset
    (= `MujocoPlant.bundled(robot)`). timestep: shorthand for settings=MujocoSettings(timestep=...).
    """

    def __init__(
        self,
        robot: str = "puma560",
        *,
        params: Robot | None = None,
        mjcf: str | Path | None = None,
        friction: FrictionName | PerJointFriction = "table",
        settings: MujocoSettings | None = None,
        timestep: float | None = None,
    ) -> None:
        if robot not in ROBOTS:
            raise ConfigError(f"unknown robot {robot!r}; choose one of {list(ROBOTS)}")
        if params is not None:
            require(isinstance(params, Robot) and params.name == robot,
                    f"params must be an ArmParams of {robot}, got {getattr(params, 'name', type(params).__name__)!r}")
            require(mjcf is None, "give params or mjcf, not both (params are compiled to their own MJCF)")
        if settings is None:
            settings = MujocoSettings(timestep=DEFAULT_TIMESTEP if timestep is None else timestep)
        elif timestep is not None and timestep != settings.timestep:
            raise ConfigError(f"timestep={timestep!r} s disagrees with settings.timestep={settings.timestep!r} s")
        table = params if params is not None else arm_params(robot)
        path = Path(mjcf) if mjcf is not None else (None if params is not None else asset_path(robot))
        self._setup(table, settings, friction, path)


__all__ = ["FrictionTable", "JOINT_NAMES", "MujocoArm", "MujocoPlant", "TOOL_SITE", "asset_path", "mjcf_text"]
