"""Feedback laws and feed-forwards: the discrete PD of eq. 31, a PID with its integral part recorded, the
inverse-dynamics feed-forward of a robot and its one-link case, the inertia feed-forward of eq. 32 (`mjilc.core`
states the contracts; `mjilc.control.feedback.ControllerDesign` holds the gains and makes the controller).

The PD (eq. 31) and the PID, with their equations, are `mjilc.control.feedback`'s (re-exported here).

Inertia feed-forward (eq. 32), F_f(z) = J*(z - 1)^2/(T^2 z^2) on the reference, with r[-1] = r[-2] = r[0]:

    u_ff[n] = J*/T^2 (r[n] - 2 r[n-1] + r[n-2]).

The default feed-forward (`model_feedforward`, what `resolve` gives a controller object without one) is the
plant's own rigid-body model inverted along the reference with eq. 32's backward second difference: eq. 32's
generalisation M(r) r'' + c(r, r') + g(r) for a plant described by a `Robot`, whose one-link case with J is
eq. 32 (docs/arm.md, "The default feed-forward").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError, require
from .feedback import PD, PID  # noqa: F401 (re-exported: the feedback laws live in mjilc.control.feedback)
from .feedback import ControllerDesign
from .reference import Reference
from ..model.robot import Robot, arm_params

__all__ = ["ACCELERATIONS", "PD", "PID", "InertiaFeedForward", "InverseDynamicsFeedForward", "NoFeedForward",
           "inertia_feedforward", "model_feedforward", "resolve", "second_difference"]

ACCELERATIONS = ("reference", "backward")  # r'' of the inverse-dynamics feed-forward


def second_difference(r: np.ndarray, T: float) -> np.ndarray:
    """(r[n] - 2 r[n-1] + r[n-2])/T^2 along axis 0 with r[-1] = r[-2] = r[0]: eq. 32's (z - 1)^2/(T^2 z^2)."""
    ext = np.concatenate(([r[0], r[0]], r))
    return (ext[2:] - 2 * ext[1:-1] + ext[:-2]) / (T * T)


def inertia_feedforward(r: np.ndarray, T: float, J_ff: float) -> np.ndarray:
    """Eq. 32 on r (along axis 0) with r[-1] = r[-2] = r[0]: J*/T^2 (r[n] - 2 r[n-1] + r[n-2])."""
    ext = np.concatenate(([r[0], r[0]], r))
    return J_ff * (ext[2:] - 2 * ext[1:-1] + ext[:-2]) / (T * T)


class InverseDynamicsFeedForward:
    """M̂(r) r'' + ĉ(r, r') (+ ĝ(r) with `gravity_in_feedforward`) of the nominal robot (docs/arm.md), an
    `mjilc.core.FeedForward`, evaluated by `mujoco.mj_inverse` on a model compiled without friction or damping.

    nominal: the learner's `Robot` (e.g. `puma560().with_model_error(1.1, 0.5)`), or a robot name for the exact
    table. acceleration: r'' as "reference", the reference's own acceleration (`ArmReference.acceleration`,
    else the central difference of its velocity), or "backward", eq. 32's (z - 1)^2/(T^2 z^2) on r:
    (r[n] - 2 r[n-1] + r[n-2])/T^2 with r[-1] = r[-2] = r[0].
    `integral_preload` is ĝ(r[0]) when gravity is left to the integral part, else None (the feed-forward then
    holds the arm at r[0] itself).

    Eq. 32 is the one-link case: for `single_joint(J)` (a vertical axis, no gravity) M̂ = J and ĉ = ĝ = 0, so
    with acceleration="backward" the torque is J/T^2 (r[n] - 2 r[n-1] + r[n-2]), which `InertiaFeedForward`
    computes in closed form (tests/test_controller_design.py holds the two equal to rounding)."""

    def __init__(self, nominal: Robot | str, *, gravity_in_feedforward: bool = False,
                 acceleration: str = "reference") -> None:
        import mujoco

        from ..plants.arm import MujocoPlant

        params = arm_params(nominal) if isinstance(nominal, str) else nominal
        require(isinstance(params, Robot), f"nominal must be a Robot or a robot name, got {nominal!r}")
        require(isinstance(gravity_in_feedforward, bool), f"gravity_in_feedforward must be true or false, got "
                                                           f"{gravity_in_feedforward!r}")
        require(acceleration in ACCELERATIONS, f"acceleration must be one of {ACCELERATIONS}, got {acceleration!r}")
        self.params = params
        self.gravity_in_feedforward = gravity_in_feedforward
        self.acceleration = acceleration
        self.model = MujocoPlant(params, friction="none").model
        self.data = mujoco.MjData(self.model)
        self.n_joints = params.n_joints

    def _inverse(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, gravity: bool) -> np.ndarray:
        import mujoco

        m, d = self.model, self.data
        saved = m.opt.disableflags
        m.opt.disableflags = saved | (0 if gravity else mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        try:
            out = np.empty_like(q)
            for i in range(q.shape[0]):
                d.qpos[:], d.qvel[:], d.qacc[:] = q[i], qd[i], qdd[i]
                mujoco.mj_inverse(m, d)
                out[i] = d.qfrc_inverse
        finally:
            m.opt.disableflags = saved
        return out

    def _check(self, reference: Reference) -> None:
        require(isinstance(reference, Reference) and reference.n_joints == self.n_joints,
                f"the inverse-dynamics feed-forward of {self.params.name} needs a reference with {self.n_joints} "
                f"joints, got {getattr(reference, 'n_joints', type(reference).__name__)}")

    def torque(self, reference: Reference, plant: Any = None) -> np.ndarray:
        """[N m] along the reference, of its shape ((N,) for one joint, (N, n))."""
        self._check(reference)
        acc = getattr(reference, "acceleration", None)
        if self.acceleration == "backward":
            acc = second_difference(reference.r, reference.T)
        elif acc is None:
            acc = np.gradient(reference.velocity, reference.T, axis=0)
        r = reference.r
        two_d = lambda a: np.asarray(a, dtype=float).reshape(r.shape[0], -1)  # noqa: E731 (one joint's (N,) as (N, 1))
        u = self._inverse(two_d(r), two_d(reference.velocity), two_d(acc), self.gravity_in_feedforward)
        return u.reshape(r.shape)

    def gravity_torque(self, q) -> np.ndarray:
        """ĝ(q) [N m] of the nominal model."""
        q = np.asarray(q, dtype=float).reshape(1, -1)
        z = np.zeros_like(q)
        return self._inverse(q, z, z, True)[0]

    def integral_preload(self, reference: Reference, plant: Any = None) -> np.ndarray | None:
        self._check(reference)
        return None if self.gravity_in_feedforward else self.gravity_torque(reference.r[0])

    def describe(self) -> dict:
        out = {"kind": "inverse_dynamics", "robot": self.params.name,
               "gravity_in_feedforward": self.gravity_in_feedforward,
               "link_masses": [lk.mass for lk in self.params.links]}
        if self.acceleration != "reference":
            out["acceleration"] = self.acceleration
        return out


@dataclass(frozen=True)
class InertiaFeedForward(InverseDynamicsFeedForward):
    """Eq. 32, the one-link case of `InverseDynamicsFeedForward` in closed form.

    M̂ = J* [kg m^2] (a float, or one per joint), ĉ = ĝ = 0, r'' the backward second difference, so
    u_ff = J*/T^2 (r[n] - 2 r[n-1] + r[n-2]). No MuJoCo model is compiled; the integral starts at 0.

    Parameters
    ----------
    J : float, sequence of float or None, default None
        The feed-forward inertia J* [kg m^2], >= 0, one number or one per joint; None takes the plant's J
        (`plant.params.J`) when `torque` is called.

    Raises
    ------
    mjilc.ConfigError
        From `torque`: if J is None and the plant has no `params.J`, or J* is not finite and >= 0.

    Examples
    --------
    >>> from mjilc import InertiaFeedForward
    >>> from mjilc.control.reference import paper
    >>> ref = paper(0.01, duration=0.5)
    >>> u_ff = InertiaFeedForward(J=0.0094).torque(ref, None)
    >>> u_ff.shape
    (50,)
    >>> r = ref.r  # the closed form at n = 10, to rounding (|u_ff| < 1 N m, so 1e-12 is ~1e4 eps)
    >>> bool(abs(u_ff[10] - 0.0094 / 0.01**2 * (r[10] - 2 * r[9] + r[8])) < 1e-12)
    True
    """

    J: Any = None
    gravity_in_feedforward = False
    acceleration = "backward"

    def torque(self, reference, plant) -> np.ndarray:
        J = self.J
        if J is None:
            params = getattr(plant, "params", None)
            if not hasattr(params, "J"):
                raise ConfigError("InertiaFeedForward(J=None) takes J from plant.params.J, which this plant lacks; "
                                  "give J explicitly")
            J = params.J
        J = np.asarray(J, dtype=float)
        if not (np.all(np.isfinite(J)) and np.all(J >= 0)):  # the message only when needed: repr costs ~70 us
            raise ConfigError(f"feed-forward J* must be finite and >= 0, got {J!r}")
        return inertia_feedforward(reference.r, reference.T, float(J) if J.ndim == 0 else J)

    def gravity_torque(self, q) -> np.ndarray:
        return np.zeros_like(np.asarray(q, dtype=float))

    def integral_preload(self, reference, plant) -> None:
        """None: the integral starts at 0 (there is no gravity in eq. 32)."""
        return None

    def describe(self) -> dict:
        """JSON-able: {"kind": "inertia", "J": J* [kg m^2] or None}."""
        return {"kind": "inertia", "J": self.J if self.J is None or np.ndim(self.J) == 0 else list(self.J)}


@dataclass(frozen=True)
class NoFeedForward:
    """No model-based feed-forward: u_ff = 0."""

    def torque(self, reference, plant) -> np.ndarray:
        return np.zeros_like(reference.r)

    def integral_preload(self, reference, plant) -> None:
        return None

    def describe(self) -> dict:
        return {"kind": "none"}


def model_feedforward(plant: Any) -> InverseDynamicsFeedForward:
    """The default feed-forward of `plant`: its own rigid-body model inverted along the reference, r'' being
    eq. 32's backward second difference (r[n] - 2 r[n-1] + r[n-2])/T^2 with r[-1] = r[-2] = r[0].

    The plant's description says how that model is evaluated, for any number of joints:

    * `plant.params` a `Robot` (`MujocoPlant`, `MujocoArm`, `ReferenceArm`, `PinocchioArm`, and wrappers of
      them): `InverseDynamicsFeedForward(plant.params, gravity_in_feedforward=True, acceleration="backward")`,
      u_ff = M(r) r'' + c(r, r') + g(r) by `mujoco.mj_inverse` on the robot without friction or damping; the
      integral starts at 0, as with eq. 32 (ĝ is in the feed-forward, so a PD without an integral holds the arm
      too). For `single_joint(J)` (M = J, c = g = 0) this is eq. 32 to rounding;
    * anything else with an inertia `plant.params.J` (the single joint's plants, whose `params` is a
      `JointParams`; a plug-in plant's J, one number or one per joint): eq. 32 in closed form,
      `InertiaFeedForward()` with J* = that J, u_ff = J/T^2 (r[n] - 2 r[n-1] + r[n-2]).

    Raises
    ------
    mjilc.ConfigError
        If `plant` says neither (no `params`, or one that is not a `Robot` and has no `J`): there is no model
        to invert; give the feed-forward explicitly (`NoFeedForward()` for none).
    """
    params = getattr(plant, "params", None)
    if isinstance(params, Robot):  # the robot's model by inverse dynamics (a one-link robot's too)
        return InverseDynamicsFeedForward(params, gravity_in_feedforward=True, acceleration="backward")
    if not hasattr(params, "J"):
        raise ConfigError(f"the default feed-forward inverts the plant's model, and {type(plant).__name__} has "
                          "none (params.J or a Robot as params); give feedforward=NoFeedForward() for none, or a "
                          "FeedForward")
    return InertiaFeedForward()


def resolve(controller: Any, feedforward: Any, plant: Any = None):
    """(Controller, FeedForward) from what `run_episode` was given.

    A `ControllerDesign` (`ControllerParams`) gives its `controller()` (the paper's PD when ki = 0, a PID
    otherwise) and, unless a feed-forward is given, eq. 32 with J* = `J_ff` (None: the plant's J). A controller
    object is used as it is, with the given feed-forward or, when None, `model_feedforward(plant)`: the plant's
    own model inverted with eq. 32's backward difference (eq. 32 with the plant's J for the single joint's
    plants, the inverse dynamics M r'' + c + g of the plant's `Robot` for a robot's)."""
    if isinstance(controller, ControllerDesign):
        return controller.controller(), feedforward if feedforward is not None else InertiaFeedForward(controller.J_ff)
    for attr in ("T", "reset", "step"):
        if not hasattr(controller, attr):
            raise ConfigError(f"controller must be a ControllerDesign or implement mjilc.core.Controller "
                              f"(T, reset, step); {type(controller).__name__} has no {attr!r}")
    if feedforward is None:
        feedforward = model_feedforward(plant)
    for attr in ("torque", "integral_preload"):
        if not hasattr(feedforward, attr):
            raise ConfigError(f"feedforward must implement mjilc.core.FeedForward (torque, integral_preload); "
                              f"{type(feedforward).__name__} has no {attr!r}")
    return controller, feedforward
