"""An independent rigid-body model of the arms, built with Pinocchio from the parameter table (not the MJCF).

Each joint is a revolute joint about z (`JointModelRZ`) placed at the previous link's fixed DH transform
Tz(d) Tx(a) Rx(alpha) (the first at the base tilt); link i's `Inertia(mass, com, I)` is appended to joint i at
DH frame i; the tool frame is an operational frame on the last joint. Pinocchio computes M(q) by CRBA, g(q)
by `computeGeneralizedGravity`, C(q, qd) qd + g(q) by `nonLinearEffects` (RNEA), inverse dynamics by `rnea`,
forward dynamics by `aba`; the reflected motor inertia (armature) is Pinocchio's `model.armature`, which its
CRBA, RNEA and ABA include (checked against a hand-added diagonal in tests/test_arm_models.py). Viscous
damping is added here as -damping qd where a method says so; Coulomb friction is not part of this model.

Pinocchio is imported lazily: without it, constructing `PinocchioArm` raises `ConfigError` with the install line.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..model.robot import ROBOTS, ArmParams, arm_params, dh_fixed, rot_x

INSTALL_HINT = "pip install 'mjilc[reference]'"


def import_pinocchio():
    """The `pinocchio` module, or `ConfigError` naming the extra that installs it."""
    try:
        import pinocchio
    except ImportError:
        raise ConfigError(f"the reference arm needs Pinocchio: {INSTALL_HINT}") from None
    return pinocchio


def build_model(params: ArmParams):
    """A `pinocchio.Model` of `params`: joints RZ in a chain, link inertias, armature, gravity, frame "tool"."""
    pin = import_pinocchio()
    model = pin.Model()
    model.name = params.name
    placement = pin.SE3(rot_x(params.base_tilt), np.zeros(3))
    parent = 0
    for i, link in enumerate(params.links):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        R, p = dh_fixed(link)
        inertia = pin.Inertia(link.mass, np.array(link.com), np.diag(link.inertia))
        model.appendBodyToJoint(jid, inertia, pin.SE3(R, p))
        placement = pin.SE3(R, p)
        parent = jid
    R, p = dh_fixed(params.links[-1])
    tool = pin.SE3(R, p + R @ np.array(params.tool))
    model.addFrame(pin.Frame("tool", parent, tool, pin.FrameType.OP_FRAME))
    model.armature = params.armature.copy()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    return model


class PinocchioArm:
    """The reference rigid-body arm: M, g, bias, inverse and forward dynamics and the tool frame by Pinocchio.

    robot: "puma560" or "two_link", or params: an `ArmParams` (e.g. with a different link mass).
    Units: q [rad], qd [rad/s], qdd [rad/s^2], torques [N m], M [kg m^2].
    """

    def __init__(self, robot: str = "puma560", *, params: ArmParams | None = None) -> None:
        if params is None:
            if robot not in ROBOTS:
                raise ConfigError(f"unknown robot {robot!r}; choose one of {list(ROBOTS)}")
            params = arm_params(robot)
        self.pin = import_pinocchio()
        self.params = params
        self.robot = params.name
        self.n_joints = params.n_joints
        self.model = build_model(params)
        self.data = self.model.createData()
        self._tool = self.model.getFrameId("tool")
        self._damping = params.damping

    def __deepcopy__(self, memo: dict) -> "PinocchioArm":
        """A new arm built from the same table: it holds no state (its `data` is scratch for each call), and the
        module it keeps (`pin`) cannot be deep-copied. A plant that holds one (`ReferenceArm`) is then copied
        whole, e.g. as the twin plant of a model-free learner (`mjilc.learning.driver.Learner`)."""
        twin = type(self)(params=self.params)
        memo[id(self)] = twin
        return twin

    @property
    def version(self) -> str:
        return self.pin.__version__

    def _q(self, name: str, value) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n_joints,) or not np.isfinite(arr).all():  # not require: no repr on the hot path
            raise ConfigError(f"{name} must be finite with shape ({self.n_joints},), got {value!r}")
        return arr

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) by CRBA (armature included), symmetrised from its upper triangle."""
        M = self.pin.crba(self.model, self.data, self._q("q", q)).copy()
        return np.triu(M) + np.triu(M, 1).T

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) [N m] by computeGeneralizedGravity: the torque that holds the arm still."""
        return self.pin.computeGeneralizedGravity(self.model, self.data, self._q("q", q)).copy()

    def bias(self, q, qd) -> np.ndarray:
        """C(q, qd) qd + g(q) [N m] by nonLinearEffects (RNEA with qdd = 0)."""
        return self.pin.nonLinearEffects(self.model, self.data, self._q("q", q), self._q("qd", qd)).copy()

    def inverse_dynamics(self, q, qd, qdd, *, damping: bool = True) -> np.ndarray:
        """M qdd + C qd + g (RNEA, armature included) plus the viscous damping torque if `damping`."""
        tau = self.pin.rnea(self.model, self.data, self._q("q", q), self._q("qd", qd), self._q("qdd", qdd)).copy()
        return tau + self._damping * np.asarray(qd, dtype=float) if damping else tau

    def forward_dynamics(self, q, qd, tau, *, damping: bool = True) -> np.ndarray:
        """qdd [rad/s^2] by ABA from the joint torque `tau`, less the viscous damping torque if `damping`."""
        qd = self._q("qd", qd)
        tau = self._q("tau", tau) - (self._damping * qd if damping else 0.0)
        return self.pin.aba(self.model, self.data, self._q("q", q), qd, tau).copy()

    def tool_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame (position [m], rotation matrix) in the world."""
        pin = self.pin
        pin.framesForwardKinematics(self.model, self.data, self._q("q", q))
        placement = self.data.oMf[self._tool]
        return placement.translation.copy(), placement.rotation.copy()

    def describe(self) -> dict:
        return {"plant": "pinocchio_arm", "robot": self.robot, "pinocchio_version": self.version,
                "algorithms": {"M": "crba", "g": "computeGeneralizedGravity", "bias": "nonLinearEffects",
                               "inverse": "rnea", "forward": "aba"}}


__all__ = ["INSTALL_HINT", "PinocchioArm", "build_model", "import_pinocchio"]
