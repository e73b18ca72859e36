"""The contracts of mjilc, in one place: what a plant, a controller, a feed-forward, an ILC update and a friction
learner must provide. Everything else (the loop, the learners, the outputs) is written against these.

Shapes. A plant has `n_joints` = n. Signals of an episode have shape (N, n); for the single joint (n = 1) they
keep shape (N,) (the SISO convention of python-control), and `Episode.as_2d(name)` gives (N, n) for generic code.
A per-sample quantity (a torque, an error, a state) is an array of shape (n,); for n = 1 plants and controllers
may take and return plain floats instead (the fast path of the single joint).

Units: angles [rad], velocities [rad/s], torques [N m], durations [s].

Nothing here assumes one episode per process: a plant is an object holding its own state (so B plants can be
stepped in lock-step), a controller holds only its own filter memory, and learners hold only their own inputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Controller", "ExactJointLanes", "FeedForward", "FrictionLearnerProtocol", "ILCUpdate", "MujocoLanes",
           "Plant"]


@dataclass(frozen=True)
class MujocoLanes:
    """What a MuJoCo plant offers the lock-step batch through `Plant.lockstep()`: its `model` and `data` and, per
    joint j, the actuator `ctrl[j]` that drives it and its `qpos[j]`, `qvel[j]` addresses; `offsets`, (dof,
    torque) pairs written into `qfrc_applied` before every sample (asymmetric Coulomb's constant part); and
    `zero_warmstart`: every sample starts from a zero solver warm start (as `mujoco.rollout` does) rather than
    carrying it. The batch then steps the plant as its own `step` does (docs/batch.md)."""

    model: Any
    data: Any
    ctrl: tuple[int, ...]
    qpos: tuple[int, ...]
    qvel: tuple[int, ...]
    offsets: tuple[tuple[int, float], ...] = ()
    zero_warmstart: bool = False
    scalar: bool = False  # one joint whose `step(float, T)` returns floats and has `position`, `velocity`: a batch of
    # one such member runs the batch's operations in Python floats (the scalar stepper), the same bits


@dataclass(frozen=True)
class ExactJointLanes:
    """What an exact Coulomb-viscous joint offers the lock-step batch through `Plant.lockstep()`: J [kg m^2], f_c
    [N m], f_v [N m s/rad] of eq. 28-29, whose closed form the batch evaluates over arrays; the state is read
    and written through the plant's public `position`, `velocity` and `reset`."""

    J: float
    fc: float
    fv: float


@runtime_checkable
class Plant(Protocol):
    """What produces the data: n joints driven by torques held constant (zero-order hold) over each `step`.

    A protocol (`typing.Protocol`, checkable with `isinstance`): it takes no parameters itself; a plant class
    provides these members.

    - `n_joints`: n.
    - `reset(q, qd)`: place the plant at joint angles q [rad] and velocities qd [rad/s] (shape (n,); floats for
      n = 1), with any internal state (a LuGre bristle, a temperature) at its rest value.
    - `step(torque, duration) -> (q, qd)`: hold `torque` [N m] (n,) for `duration` [s] and return the new state.
    - `state() -> np.ndarray` / `set_state(s)`: the whole state as a flat vector (q, qd, then any internal
      state), for plants whose state is more than (q, qd); `set_state(state())` is a no-op.
    - `begin_trial(k)` (optional): called by the driver (`Learner.run_iteration`) before trial k, for a plant
      whose parameters change between trials (`mjilc.plants.drift.DriftingPlant`: friction that drifts); such a
      plant's `reset` places the joint and keeps the state it carries across trials (a temperature).
    - `params`: the plant's own parameters (a `JointParams` for the single joint). The learner's *model* is a
      separate argument of `learn(..., model=)`, so plant-model mismatch is one argument.
    - `lockstep()` (optional): the plant's fast stepper for `run_episodes`, a `MujocoLanes` or an
      `ExactJointLanes`, or None to be stepped one at a time through `step` (the default for a plant without
      the method). A plant offers it only when its `step` is the one the lanes describe (a subclass that
      overrides `step` gets None).

    Raises
    ------
    mjilc.ConfigError
        A plant friction that a plant cannot represent raises it at the plant's construction.

    Examples
    --------
    >>> from mjilc import AnalyticJoint, MujocoJoint, Plant
    >>> isinstance(AnalyticJoint(), Plant), isinstance(MujocoJoint(), Plant)
    (True, True)
    >>> plant = AnalyticJoint()
    >>> plant.reset(0.0, 0.0)
    >>> plant.step(0.1, 0.01)  # |u| <= f_c = 0.2 N m: the joint stays at rest
    (0.0, 0.0)
    """

    n_joints: int
    params: Any

    def reset(self, q: Any = 0.0, qd: Any = 0.0) -> None: ...

    def step(self, torque: Any, duration: float) -> tuple[Any, Any]: ...

    def state(self) -> np.ndarray: ...

    def set_state(self, s: np.ndarray) -> None: ...


@runtime_checkable
class Controller(Protocol):
    """The feedback law at sample time T, as an object with its own filter memory.

    A protocol (`typing.Protocol`, checkable with `isinstance`): it takes no parameters itself; a controller class
    provides these members.

    - `T`: the sample time [s].
    - `reset(n_joints, integral=None)`: clear the memory before a trial; `integral` (shape (n,)) preloads the
      integral part (e.g. with the learner's gravity torque at the start pose), None = zero.
    - `step(e_c) -> (u_fb, u_I)`: the control error e_c[n] = r_c[n] - y[n] [rad] in, the whole feedback output
      u_fb[n] [N m] (integral part included) and its integral part u_I[n] [N m] out. A controller without integral
      action returns u_I = 0. Floats for n = 1, arrays (n,) otherwise.

    The loop measures friction as u_p = u_fb - u_I + u_fric (paper Section 3: u_c - u_I with the friction
    feed-forward applied added back; the inertia feed-forward excluded).

    Examples
    --------
    >>> from mjilc import PD, Controller, run_episode, AnalyticJoint
    >>> from mjilc.control.reference import paper
    >>> isinstance(PD(), Controller)
    True
    >>> class Proportional:  # a user's controller: u_fb = 5 e_c, no integral part
    ...     T = 0.01
    ...     def reset(self, n_joints, integral=None):
    ...         pass
    ...     def step(self, e_c):
    ...         return 5.0 * e_c, 0.0
    >>> isinstance(Proportional(), Controller)
    True
    >>> ep = run_episode(AnalyticJoint(), paper(0.01, duration=0.5), controller=Proportional(), seed=0)
    >>> ep.u_fb.shape
    (50,)
    """

    T: float

    def reset(self, n_joints: int, integral: Any = None) -> None: ...

    def step(self, e_c: Any) -> tuple[Any, Any]: ...


@runtime_checkable
class FeedForward(Protocol):
    """A model-based feed-forward computed from the reference before the trial.

    A protocol (`typing.Protocol`, checkable with `isinstance`): it takes no parameters itself; a feed-forward
    class provides these methods.

    - `torque(reference, plant) -> u_ff`: shape (N,) for one joint, (N, n) otherwise [N m]. `plant` is given
      for defaults only (eq. 32's J* = the plant's J when none is set); a feed-forward must not read the
      plant's state.
    - `integral_preload(reference, plant) -> (n,) | None`: what to load into a PID's integral at the start of
      every trial [N m] (e.g. the learner's gravity torque at r[0]), None for nothing.

    Examples
    --------
    >>> from mjilc import FeedForward, InertiaFeedForward
    >>> isinstance(InertiaFeedForward(J=0.0094), FeedForward)
    True
    >>> import numpy as np
    >>> class NoFeedForward:  # a user's feed-forward: none at all
    ...     def torque(self, reference, plant):
    ...         return np.zeros(reference.r.shape)
    ...     def integral_preload(self, reference, plant):
    ...         return None
    >>> isinstance(NoFeedForward(), FeedForward)
    True
    """

    def torque(self, reference: Any, plant: Any) -> np.ndarray: ...

    def integral_preload(self, reference: Any, plant: Any) -> np.ndarray | None: ...


@runtime_checkable
class ILCUpdate(Protocol):
    """An ILC law: u_{k+1} = update(u_k, e_k).

    A protocol (`typing.Protocol`, checkable with `isinstance`): it takes no parameters itself; an ILC class
    provides `update(u_k, e_k)`, arrays of shape (N,) or (N, n), u in the units of the approach's injection point
    ([rad] at the reference, [N m] at the torque), e = r - y [rad]. From TOML a class is constructed as
    `ClassName(**options, T=..., N=..., n_joints=..., model=...)`.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import ConventionalILC, ILCUpdate
    >>> isinstance(ConventionalILC(), ILCUpdate)
    True
    >>> class PType:  # a user's ILC: u_{k+1} = u_k + 0.5 e_k
    ...     def update(self, u_k, e_k):
    ...         return u_k + 0.5 * e_k
    >>> PType().update(np.zeros(3), np.ones(3))
    array([0.5, 0.5, 0.5])
    """

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class FrictionLearnerProtocol(Protocol):
    """A friction learner (the eq. 19 model-correction step and the model-inversion feed-forward):

    - `estimates_after(k) -> bool`: whether it estimates after trial k (its schedule);
    - `estimate(episode, theta_prev) -> theta`: new parameters from one trial's operational data;
    - `feedforward(reference, theta) -> u_fric`: the friction feed-forward of the next trial [N m].

    `mjilc.learners.FrictionLearner` is the paper's: a basis, eq. 19 with V, W1, W2, and the velocity estimate.
    """

    def estimates_after(self, k: int) -> bool: ...

    def estimate(self, episode: Any, theta_prev: Any) -> Any: ...

    def feedforward(self, reference: Any, theta: Any) -> np.ndarray: ...
