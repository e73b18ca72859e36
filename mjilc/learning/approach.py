"""Approaches composed from parts: an optional friction learner, an optional ILC update, and a schedule.

An `Approach` is

    friction   a `FrictionLearner` (a basis, the eq. 19 estimator with V, W1, W2, the velocity estimate, and the
               trials it estimates after), or None;
    ilc        an ILC update: an object with `update(u_k, e_k)` (`mjilc.core.ILCUpdate`), or a spec that builds
               one for the loop at hand (`ILCSpec`: built-in kinds and classes imported by path), or None;
    ilc_start  the first trial after which the ILC updates (default: after the friction learner's last
               estimation, so ILC learns on top of a frozen friction feed-forward; 0 without one);
    injection  where the ILC input enters: "reference" (a position added to r at the controller) or "torque".

After trial k the learner first re-estimates friction if `friction.estimates_after(k)`, then updates the ILC
input if k >= ilc_start.

The paper's approaches (Section 6) and two more are presets of these parts (`PRESETS`, one table):

    conventional (I)       ilc = ConventionalILC                      u_{k+1} = Q(u_k + L e_k)
    parametric (II-1/2)    friction = FrictionLearner(estimations)    model correction, then frozen
    combined (III-1/2)     both, ILC after the estimations
    norm-optimal           ilc = NormOptimalILC (eq. 15) on the learner's model of the friction-free loop
    two-step               friction, then norm-optimal on top
    constrained            ilc = ConstrainedILC: eq. 15 under box bounds on a, u and du/dt, a QP per iteration
    gradient               ilc = GradientILC: a <- a + beta T^T e on the learner's lifted model
    model-free             ilc = ModelFreeILC (Huo et al.): three trials per iteration in two batched rounds
                           (`mjilc.learning.driver.Learner`)

On an arm the four model-based kinds run per axis, each joint on its own loop model
(`mjilc.learning.per_axis.per_axis_learner`, `NormOptimalILC.per_axis`). `loops_of(context)` makes that choice
once (`PerAxisLoops` for an arm under a PID per axis, else `JointLoop`, the PD loop of the learner's joint). The
learners' factories and the runner's divergence guard both read it (docs/arm-learning.md).

`Approach("conventional", cutoff=None)` builds a preset with options; an option its parts do not use is an error.
`Approach(name="mine", ilc=MyUpdate(...))` composes one of your own. From TOML, `kind = "package.module:Class"`
(imported from sys.path) or `kind = "file.py:Class"` (relative to the experiment file) builds
`Class(**options, T=..., N=..., n_joints=..., model=...)`.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import friction_model as fr
from .. import plugin  # the plug-in guard
from ..errors import ConfigError, PluginError, finite, require
from .ilc import ConventionalILC, NormOptimalILC
from ..control.loop import INJECTIONS, Episode
from ..control.feedback import ControllerParams

__all__ = ["Approach", "FrictionLearner", "ILCSpec", "JointLoop", "LearningContext", "NormOptimalSpec", "PRESETS",
           "PerAxisLoops", "KINDS", "import_ilc_class", "is_import_path", "loops_of"]


def _int(name: str, value: Any, low: int) -> int:
    require(isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low,
            f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class LearningContext:
    """What an ILC spec needs to build its update for one loop: sample time T [s], trial length N, the number of
    joints, the learner's model of the plant (a `JointParams` for the single joint), the controller and the
    injection point."""

    T: float
    N: int
    n_joints: int
    model: Any
    controller: Any
    injection: str
    start: Any = None  # the reference's first sample r[0] (the start pose of an arm) [rad], None if unknown
    reference: Any = None  # the trial's Reference (the constrained ILC checks its torque bound against it)


def _per_joint(theta: Any) -> tuple:
    """theta as one parameter array per joint: the arm's tuple as it is, the single joint's (p,) array as (theta,)."""
    return tuple(theta) if isinstance(theta, tuple) else (theta,)


def _joint_form(thetas: tuple) -> Any:
    """The inverse of `_per_joint`: the single joint's parameters are one (p,) array, an arm's a tuple of n."""
    return thetas if len(thetas) > 1 else thetas[0]


@dataclass(frozen=True)
class FrictionLearner:
    """The paper's friction learner (Sections 3-5), applied joint by joint.

    After each trial k < `estimations` (its schedule), theta is re-estimated by eq. 19,

        theta = argmin ||Y - Phi theta||_V^2 + ||theta||_W1^2 + ||theta - theta_prev||_W2^2   (`friction.estimate`),

    from that trial's operational data: Y = u_p = u_fb - u_I + u_fric (the friction measurement of Section 3) and
    Phi = basis regressors at the velocity estimated from the measured y (`friction.estimate_velocity`, a
    Savitzky-Golay derivative over `velocity_window` [s]). The model is inverted at the reference velocity:
    u_fric = phi(r')' theta. For n joints every joint has its own theta (a tuple of n arrays), with `basis` the
    same for all joints or a tuple of n bases. `measurement` "u_c" replaces Y by the whole controller output
    u_c = u_fb + u_fric (integral part included): the ablation of Section 3, biased wherever u_I carries gravity.

    Tracking (`W2_scale` given, typically with `estimations` as large as the run): W2 of each estimate is
    W2_scale x trace(Phi' V Phi)/p, Phi that trial's regressors and p the number of parameters, so that one
    number weighs the previous estimate the same for every basis and trial length (W2_scale = 1: the previous
    estimate counts like one average parameter's worth of the trial's data); the first estimate uses W2 = 0.
    W2_scale = 0 is each trial's own estimate, W2_scale -> inf the first (frozen) one. `W2` must then be 0.

    Parameters
    ----------
    basis : friction basis or tuple of them, default `mjilc.learning.friction_model.CoulombBasis()`
        The regressors phi(v) (anything with `regressors` and `n`), one for all joints or one per joint; theta
        is in the units the basis gives it ([N m] for a Coulomb level, [N m s/rad] for a viscous one).
    estimations : int, default 1
        The number of trials after which theta is re-estimated, >= 1.
    V : float, default 1.0
        Weight of the data term of eq. 19, >= 0 [1/(N m)^2].
    W1 : float, default 0.0
        Weight of ||theta||^2 (regularisation towards zero), >= 0.
    W2 : float, default 0.0
        Weight of ||theta - theta_prev||^2 (regularisation towards the previous estimate), >= 0.
    velocity_window : float, default 0.4
        The Savitzky-Golay velocity estimate's window [s], > 0.
    W2_scale : float or None, default None
        Tracking: W2 per trial as W2_scale x trace(Phi' V Phi)/p, >= 0; None for a fixed `W2`.
    measurement : {"u_p", "u_c"}, default "u_p"
        Y of eq. 19: u_p = u_fb - u_I + u_fric (Section 3) or u_c = u_fb + u_fric [N m].

    Raises
    ------
    mjilc.ConfigError
        If estimations < 1, a weight is negative or not finite, velocity_window <= 0, both W2 and W2_scale are
        given, `measurement` is unknown, or `basis` is not a friction basis.

    Examples
    --------
    >>> from mjilc import AnalyticJoint, Approach, FrictionLearner, learn
    >>> from mjilc.control.reference import paper
    >>> learner = FrictionLearner(estimations=1)  # the Coulomb basis: theta = (f_c,) [N m]
    >>> result = learn(Approach(name="friction-only", friction=learner), plant=AnalyticJoint(),
    ...                reference=paper(0.01, duration=0.5), iterations=2, seed=0)
    >>> round(float(result.estimates[0][0]), 3)  # the plant's f_c is 0.2 N m
    0.187
    >>> FrictionLearner(estimations=0)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: estimations must be an integer >= 1, got 0
    """

    basis: Any = field(default_factory=fr.CoulombBasis)
    estimations: int = 1
    V: float = 1.0
    W1: float = 0.0
    W2: float = 0.0
    velocity_window: float = 0.4  # [s]
    W2_scale: float | None = None
    measurement: str = "u_p"  # "u_p" = u_fb - u_I + u_fric (Section 3) or "u_c" = u_fb + u_fric

    def __post_init__(self) -> None:
        _int("estimations", self.estimations, 1)
        require(self.measurement in ("u_p", "u_c"),
                f'measurement must be "u_p" (u_fb - u_I + u_fric) or "u_c" (u_fb + u_fric), got {self.measurement!r}')
        if self.W2_scale is not None:
            scale = finite("W2_scale", self.W2_scale)
            require(scale >= 0, f"W2_scale must be >= 0, got {scale!r}")
            require(self.W2 == 0, f"give W2 = {self.W2!r} or W2_scale = {scale!r}, not both; W2_scale sets W2 "
                                  "per trial")
            object.__setattr__(self, "W2_scale", scale)
        for key in ("V", "W1", "W2"):
            value = finite(key, getattr(self, key))
            require(value >= 0, f"{key} must be >= 0, got {value!r}")
            object.__setattr__(self, key, value)
        w = finite("velocity_window", self.velocity_window, "s")
        require(w > 0, f"velocity_window must be > 0, got {w!r} s")
        object.__setattr__(self, "velocity_window", w)
        for b in (self.basis if isinstance(self.basis, tuple) else (self.basis,)):
            require(hasattr(b, "regressors") and hasattr(b, "n"),
                    f"basis must be a friction basis (regressors, n), got {type(b).__name__}")

    def bases(self, n_joints: int) -> tuple:
        """The basis of each of `n_joints` joints (a tuple of n); `ConfigError` if a tuple of bases is not n long."""
        if isinstance(self.basis, tuple):
            require(len(self.basis) == n_joints, f"{len(self.basis)} friction bases for {n_joints} joints")
            return self.basis
        return (self.basis,) * n_joints

    def estimates_after(self, k: int) -> bool:
        """True when theta is re-estimated after trial k (k < `estimations`)."""
        return k < self.estimations

    def initial_theta(self, n_joints: int):
        """Zeros: no friction feed-forward before the first estimation (None with `W2_scale`: no previous
        estimate, so the first uses W2 = 0)."""
        if self.W2_scale is not None:
            return None
        return _joint_form(tuple(np.zeros(b.n) for b in self.bases(n_joints)))

    def estimate(self, episode: Episode, theta_prev):
        """theta from one trial (class docstring); shape (p,) for one joint, a tuple of n arrays otherwise."""
        n, T = episode.n_joints, episode.T
        Y = episode.u_p if self.measurement == "u_p" else episode.u_fb + episode.u_fric
        y, u_p = episode.as_2d("y"), Y.reshape(episode.N, -1)
        prev = (None,) * n if theta_prev is None else _per_joint(theta_prev)
        out = []
        for j, b in enumerate(self.bases(n)):
            v_hat = fr.estimate_velocity(y[:, j], T, window=self.velocity_window)
            out.append(self._estimate(b.regressors(v_hat), u_p[:, j], prev[j], b))
        return _joint_form(tuple(out))

    def W2_of(self, Phi: np.ndarray, first: bool) -> float:
        """The W2 of one estimate: `W2`, or with `W2_scale` 0 for the first and W2_scale trace(Phi'V Phi)/p."""
        if self.W2_scale is None:
            return self.W2
        if first:
            return 0.0
        return self.W2_scale * self.V * float(np.einsum("ij,ij->", Phi, Phi)) / Phi.shape[1]

    def _estimate(self, Phi: np.ndarray, u_p: np.ndarray, theta_prev, basis=None) -> np.ndarray:
        first = theta_prev is None
        prev = np.zeros(Phi.shape[1]) if first else theta_prev
        W1 = self.W1 if basis is None else fr.penalised(self.W1, basis, Phi, V=self.V)  # B-spline
        return fr.estimate(Phi, u_p, prev, V=self.V, W1=W1, W2=self.W2_of(Phi, first))  # smoothness, docs/recordings.md

    def feedforward(self, reference, theta) -> np.ndarray:
        """u_fric = phi(r')' theta per joint [N m]."""
        v = np.asarray(reference.velocity, dtype=float)
        v2, th = v.reshape(v.shape[0], -1), _per_joint(theta)
        u = np.column_stack([b.regressors(v2[:, j]) @ th[j] for j, b in enumerate(self.bases(v2.shape[1]))])
        return u.reshape(v.shape)

    def model(self, theta) -> fr.FrictionModel | tuple:
        """The learned friction model(s) for theta."""
        if isinstance(theta, tuple):
            return tuple(fr.FrictionModel(b, t) for b, t in zip(self.bases(len(theta)), theta))
        return fr.FrictionModel(self.basis, theta)

    def describe(self) -> dict:
        """JSON-able: estimations, the basis, V, W1, W2, velocity_window (and measurement, W2_scale when set)."""
        basis = [b.describe() for b in self.basis] if isinstance(self.basis, tuple) else self.basis.describe()
        out = {"estimations": self.estimations, "basis": basis, "V": self.V, "W1": self.W1, "W2": self.W2,
               "velocity_window": self.velocity_window}
        if self.measurement != "u_p":
            out["measurement"] = self.measurement
        if self.W2_scale is not None:
            out["W2_scale"] = self.W2_scale
        return out


@dataclass(frozen=True)
class NormOptimalSpec:
    """Weights of eq. 15 (scalars times identity). The default r2 = 10 trades speed for noise: on the model the
    slowest directions contract by r2/(r2 + q sigma_i^2) (~0.91 per iteration at low frequency, where sigma ~ 1);
    with the paper's noise, r2 = 0.1 and 1 end at ||r - x|| ~ 0.117 and 0.095, r2 = 10 at ~0.080 (analytic plant,
    3 seeds, mean of iterations 40-49)."""

    q: float = 1.0
    r1: float = 0.0
    r2: float = 10.0

    def __post_init__(self) -> None:
        for key in ("q", "r1", "r2"):
            value = finite(key, getattr(self, key))
            require(value >= 0, f"{key} must be >= 0, got {value!r}")
            object.__setattr__(self, key, value)


def _conventional(ctx: LearningContext, options: dict) -> ConventionalILC:
    return ConventionalILC(T=ctx.T, **options)  # delta < N: `ConventionalILC.check_length`, by `ILCSpec.build`


def _conventional_key(ctx: LearningContext) -> tuple:
    return (ctx.T,)  # Q and L depend on the sample time only


def _gains(controller: Any) -> Any:
    """What the norm-optimal factories read of a controller: the whole `ControllerParams`, or a PID's gains."""
    if isinstance(controller, ControllerParams):
        return controller
    return tuple(np.asarray(getattr(controller, k, np.nan), dtype=float) for k in ("kp", "kd", "ki", "T"))


def _lifted_key(ctx: LearningContext) -> tuple:
    # the start pose is in the key for every loop (the single joint's model does not depend on it: one reference
    # has one r[0], so its learners are shared as before)
    return (ctx.T, ctx.N, ctx.n_joints, ctx.injection, ctx.model, _gains(ctx.controller), ctx.start)


def _single_joint_pd(ctx: LearningContext, who: str) -> ControllerParams:
    """The single joint's PD (`ControllerParams`) that the lifted loop model of `who` is built from."""
    require(isinstance(ctx.controller, ControllerParams),
            f"kind = \"{who}\" builds its lifted model from the paper PD's loop (ControllerParams) or, on an arm "
            "(plant.robot), per axis from its PID and start pose; for another loop give an ILCUpdate object of "
            "your own")
    return ctx.controller


def _axis_learner(kind: str, ctx: LearningContext, options: dict):
    """The model-based learner `kind` of an arm, per axis: each joint's own single-joint model at the start pose
    (`mjilc.learning.per_axis`, docs/arm-learning.md)."""
    if kind == "norm-optimal":
        from .per_axis import per_axis_norm_optimal

        w = NormOptimalSpec(**options)
        return per_axis_norm_optimal(ctx.model, ctx.start, ctx.controller, ctx.N, injection=ctx.injection,
                                     Q=w.q, R1=w.r1, R2=w.r2)
    from .per_axis import per_axis_learner

    return per_axis_learner(kind, ctx.model, ctx.start, ctx.controller, ctx.N, injection=ctx.injection,
                            reference=ctx.reference, **options)


def _joint_learner(kind: str, ctx: LearningContext, options: dict):
    """The model-based learner `kind` of the single joint, on the lifted model of its PD loop."""
    if kind == "norm-optimal":
        w = NormOptimalSpec(**options)
        return NormOptimalILC.from_loop(ctx.N, params=ctx.model, controller=_single_joint_pd(ctx, "norm-optimal"),
                                        injection=ctx.injection, Q=w.q, R1=w.r1, R2=w.r2)
    from .constrained import ConstrainedILC
    from .gradient import GradientILC, ModelFreeILC

    cls = {"constrained": ConstrainedILC, "gradient": GradientILC, "model-free": ModelFreeILC}[kind]
    extra = {"reference": ctx.reference} if kind == "constrained" else {}
    return cls(ctx.T, ctx.N, ctx.n_joints, ctx.model, controller=_single_joint_pd(ctx, kind),
               injection=ctx.injection, **extra, **options)


@dataclass(frozen=True)
class JointLoop:
    """The loop of a context that is not an arm's under a PID per axis: the learner's model (a `JointParams`)
    under the paper's PD (eq. 31), one lifted loop model. `loops_of` chooses it.

    `models(delay)` is `mjilc.analysis.lifted.delayed_loop_model` of ctx.model, ctx.controller, ctx.injection
    (`loop_model` itself for delay = 0); `learner` the single joint's (`_joint_learner`); a learner's axes are
    the learner itself, and the guard's report of its one model is that model's report."""

    ctx: LearningContext

    def models(self, delay: int = 0) -> tuple[Any, ...]:
        """(the loop model,) from the ILC input to x; with an actuator delay of `delay` samples the delayed loop
        (docs/disturbances.md)."""
        from ..analysis.lifted import delayed_loop_model

        return (delayed_loop_model(self.ctx.model, self.ctx.controller, self.ctx.injection, delay),)

    def learner(self, kind: str, options: dict) -> Any:
        """The model-based learner `kind` on the lifted PD loop (`_joint_learner`)."""
        return _joint_learner(kind, self.ctx, options)

    def axes(self, ilc: Any) -> tuple:
        """The single-axis learners of `ilc`, one per model: (ilc,)."""
        return (ilc,)

    def report(self, reports: Any, law: str) -> Any:
        """The one report of the guard: the report on the one model, as it is."""
        (only,) = reports
        return only


@dataclass(frozen=True)
class PerAxisLoops:
    """The loops of an arm under a PID per axis from a start pose: each joint alone on its own single-joint loop
    model at the start pose (`mjilc.learning.per_axis.per_axis_models` of the learner's nominal model,
    docs/arm-learning.md). `loops_of` chooses it.

    `models(delay)` is one `axis_loop_model` per joint (undelayed: an axis has no delayed loop model, and an arm
    takes no plant.delay, so delay must be 0); `learner` the per-axis learner (`_axis_learner`); a learner's axes
    are its `axes` (`NormOptimalILC.per_axis`); the guard's reports combine into one by
    `mjilc.learning.per_axis.per_axis_guard` (converges only if every axis does, the value the worst axis's)."""

    ctx: LearningContext

    def models(self, delay: int = 0) -> tuple[Any, ...]:
        """One loop model per joint, from joint j's ILC input to its x; `ConfigError` for delay != 0."""
        from .per_axis import per_axis_models

        require(delay == 0, f"an actuator delay of {delay!r} samples has no per-axis loop model (axis_loop_model is "
                            "the undelayed PID loop; an arm takes no plant.delay); remove the delay")
        c = self.ctx
        return tuple(per_axis_models(c.model, c.start, c.controller, injection=c.injection))

    def learner(self, kind: str, options: dict) -> Any:
        """The model-based learner `kind` per axis (`_axis_learner`)."""
        return _axis_learner(kind, self.ctx, options)

    def axes(self, ilc: Any) -> tuple:
        """The single-axis learners of a per-axis `ilc`, joint by joint (`ilc.axes`)."""
        return tuple(ilc.axes)

    def report(self, reports: Any, law: str) -> Any:
        """The axes' reports as one (`mjilc.learning.per_axis.per_axis_guard`)."""
        from .per_axis import per_axis_guard

        return per_axis_guard(list(reports), law)


def loops_of(ctx: LearningContext) -> JointLoop | PerAxisLoops:
    """The loop(s) a context's model-based learner and its divergence guard are built on, the one place that
    chooses: per axis (`PerAxisLoops`) when the loop is an arm's, several joints under a PID per axis (kp, kd,
    ki) from a start pose, each joint then on its own single-joint loop model at the start pose
    (`mjilc.learning.per_axis.per_axis_models`, docs/arm-learning.md); else the PD loop of the learner's model
    (`JointLoop`). The learners' factories (`_lifted_learner`) and the runner's `check_convergence` both read it."""
    per_axis = ctx.n_joints > 1 and ctx.start is not None and all(
        hasattr(ctx.controller, k) for k in ("kp", "kd", "ki"))
    return PerAxisLoops(ctx) if per_axis else JointLoop(ctx)


def _lifted_learner(kind: str) -> Callable[[LearningContext, dict], Any]:
    """The factory of a norm-optimal, constrained, gradient or model-free learner: the learner of the loop(s)
    `loops_of` chooses (per axis on an arm, `_axis_learner`; else the single joint's on the PD loop of the
    learner's model, `_joint_learner`)."""

    def factory(ctx: LearningContext, options: dict):
        return loops_of(ctx).learner(kind, options)

    return factory


_norm_optimal = _lifted_learner("norm-optimal")


_CONSTRAINED_DEFAULTS: dict[str, Any] = {"q": 1.0, "r1": 0.0, "r2": 10.0, "a_min": None, "a_max": None,
                                         "u_min": None, "u_max": None, "du_min": None, "du_max": None,
                                         "base_cutoff": None}  # ConstrainedILC's keyword defaults
_GRADIENT_DEFAULTS: dict[str, Any] = {"beta": None}  # None: 1/sigma_max(T)^2 by the guard's Lanczos
_MODEL_FREE_DEFAULTS: dict[str, Any] = {"alpha": 1.0, "beta": None}

_CONVENTIONAL_DEFAULTS = {f.name: f.default for f in fields(ConventionalILC) if f.init and f.name != "T"}
_NORM_OPTIMAL_DEFAULTS = {f.name: f.default for f in fields(NormOptimalSpec)}
_FRICTION_DEFAULTS = {f.name: (fr.CoulombBasis() if f.name == "basis" else f.default) for f in fields(FrictionLearner)}


def _same(a: Any, b: Any) -> bool:
    """a and b hold the same values: arrays element for element, dataclasses, tuples, lists and dicts entry for
    entry, anything else by ==."""
    if a is b:
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and bool(np.array_equal(a, b))
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if is_dataclass(a):
        return all(_same(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))
    try:
        return bool(a == b)
    except Exception:  # a comparison that cannot decide: treat as different (the update is then built again)
        return False


_CACHED = 8  # built updates an ILCSpec keeps (one per distinct loop; a sweep's grid point has one or two)


@dataclass(frozen=True)
class ILCSpec:
    """How to build an ILC update for a loop: `factory(context, options)`. `kind` names it in outputs
    ("conventional", "norm-optimal", or the import path of a user's class).

    With `key` (the built-in kinds), the update is built once per loop: `key(context)` says what of the context
    the factory reads, and `build` returns the update already built for the same key. Config validation, the
    divergence guard and every learner on that loop then share one object (the built-in updates are stateless:
    `update` is a function of its arguments). Without `key` (a user's class, which may keep state), each
    `build` constructs a new one."""

    kind: str
    options: dict
    factory: Callable[[LearningContext, dict], Any] = field(repr=False, compare=False)
    key: Callable[[LearningContext], tuple] | None = field(default=None, repr=False, compare=False)
    built: list = field(default_factory=list, init=False, repr=False, compare=False)

    def build(self, ctx: LearningContext):
        ilc = self.built_for(self.key(ctx), lambda: self.factory(ctx, dict(self.options))) if self.key is not None \
            else self.factory(ctx, dict(self.options))
        experiments = callable(getattr(ilc, "inputs_for_round", None)) and callable(getattr(ilc, "take", None))
        if not callable(getattr(ilc, "update", None)) and not experiments:  # model-free: its experiments instead
            raise ConfigError(f"ILC {self.kind!r} built a {type(ilc).__name__} without an update(u_k, e_k) method")
        check_length = getattr(ilc, "check_length", None)
        if check_length is not None:
            check_length(ctx.N)
        return ilc

    def built_for(self, key: tuple, make: Callable[[], Any]):
        """The update built for `key`, or `make()` (then kept for `key`)."""
        for k, ilc in self.built:
            if _same(k, key):
                return ilc
        ilc = make()
        self.built.append((key, ilc))
        del self.built[:-_CACHED]
        return ilc

    def describe(self) -> dict:
        return {"kind": self.kind, **{k: _plain(v) for k, v in self.options.items()}}


def _plain(v: Any) -> Any:
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return v.tolist()
    return repr(v)


ILC_KINDS: dict[str, tuple[Callable, dict, Callable]] = {  # kind -> (factory, option defaults, cache key)
    "conventional": (_conventional, _CONVENTIONAL_DEFAULTS, _conventional_key),
    "norm-optimal": (_norm_optimal, _NORM_OPTIMAL_DEFAULTS, _lifted_key),
    # the constrained QP keeps its solver (warm start) and the model-free ILC its experiments: one per learner
    "constrained": (_lifted_learner("constrained"), _CONSTRAINED_DEFAULTS, None),
    "gradient": (_lifted_learner("gradient"), _GRADIENT_DEFAULTS, _lifted_key),  # stateless: shared per loop
    "model-free": (_lifted_learner("model-free"), _MODEL_FREE_DEFAULTS, None),
}

# The presets, one table: preset name -> (learns friction, ILC kind or None)
PRESETS: dict[str, tuple[bool, str | None]] = {
    "conventional": (False, "conventional"),
    "parametric": (True, None),
    "combined": (True, "conventional"),
    "norm-optimal": (False, "norm-optimal"),
    "two-step": (True, "norm-optimal"),
    "constrained": (False, "constrained"),
    "gradient": (False, "gradient"),
    "model-free": (False, "model-free"),
}
KINDS = tuple(PRESETS)


def preset_options(kind: str) -> dict[str, Any]:
    """The options a preset uses, with their defaults (the one place defaults are read from)."""
    friction, ilc = PRESETS[kind]
    out: dict[str, Any] = {}
    if friction:
        out.update(_FRICTION_DEFAULTS)
    if ilc is not None:
        out.update(ILC_KINDS[ilc][1])
    return out


def is_import_path(kind: str) -> bool:
    return isinstance(kind, str) and ":" in kind


def import_ilc_class(path: str, *, base: Path | None = None, key: str = "approach.kind") -> type:
    """The class named by "package.module:Class" (imported from sys.path) or "file.py:Class" (a path, relative
    to `base`). The module of a file is registered in sys.modules under a name derived from its absolute path,
    so its objects pickle within the process; other processes import it again by the same path."""
    module_name, sep, cls_name = path.rpartition(":")
    require(sep == ":" and module_name and cls_name.isidentifier(),
            f'{key} = "{path}" must be "package.module:ClassName" or "file.py:ClassName"')
    if module_name.endswith(".py"):
        file = Path(module_name).expanduser()
        if not file.is_absolute() and base is not None:
            file = base / file
        file = file.resolve()
        require(file.is_file(), f'{key} = "{path}": no such file {str(file)!r}; the path is relative to the '
                                "experiment file")
        name = "mjilc_user_" + file.stem + "_" + hashlib.sha1(str(file).encode()).hexdigest()[:10]
        module = sys.modules.get(name)
        if module is None:
            spec = importlib.util.spec_from_file_location(name, file)
            if spec is None or spec.loader is None:
                raise ConfigError(f'{key} = "{path}": {str(file)!r} cannot be loaded as a Python module')
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            except plugin.CAUGHT as exc:  # the user's module failed to import (also sys.exit): one line naming it
                del sys.modules[name]
                raise PluginError(f'{key} = "{path}": importing {file.name} failed: {plugin.describe(exc)}') from None
    else:
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ConfigError(f'{key} = "{path}": cannot import module {module_name!r} ({exc}); put it on '
                              'sys.path (PYTHONPATH) or use "file.py:ClassName"') from None
        except plugin.CAUGHT as exc:  # mjilc.plugin: sys.exit on import too
            raise PluginError(f'{key} = "{path}": importing {module_name!r} failed: {plugin.describe(exc)}') from None
    cls = getattr(module, cls_name, None)
    require(cls is not None, f'{key} = "{path}": {module_name!r} has no attribute {cls_name!r}')
    require(inspect.isclass(cls), f'{key} = "{path}": {cls_name!r} is a {type(cls).__name__}, not a class')
    require(callable(getattr(cls, "update", None)),
            f'{key} = "{path}": class {cls_name!r} has no update(u_k, e_k) method; an ILC update must implement it')
    return cls


def imported_spec(path: str, options: dict, *, base: Path | None = None, key: str = "approach.kind") -> ILCSpec:
    """An `ILCSpec` constructing the class at `path` as `Class(**options, T=, N=, n_joints=, model=)`."""
    cls = import_ilc_class(path, base=base, key=key)
    resolved = str((base / path.rpartition(":")[0]).resolve()) + ":" + path.rpartition(":")[2] \
        if path.rpartition(":")[0].endswith(".py") and base is not None else path

    def factory(ctx: LearningContext, opts: dict):  # through the plug-in guard (mjilc.plugin)
        return plugin.construct(cls, key, path, {**opts, "T": ctx.T, "N": ctx.N, "n_joints": ctx.n_joints,
                                                 "model": ctx.model})

    return ILCSpec(resolved, dict(options), factory)


def _check_new_options(kind: str, opts: dict) -> None:
    """The options of a constrained, gradient or model-free preset checked before anything is built: finite
    numbers, the bound pairs ordered (`mjilc.learning.constrained.InputBounds`), alpha and beta > 0."""
    if kind == "constrained":
        from .constrained import InputBounds

        for key in ("q", "r1", "r2"):
            value = finite(key, opts[key])
            require(value >= 0, f"{key} must be >= 0, got {value!r}")
        InputBounds(*(opts[k] for k in ("a_min", "a_max", "u_min", "u_max", "du_min", "du_max")))
        if opts["base_cutoff"] is not None:
            c = finite("base_cutoff", opts["base_cutoff"], "rad/s")
            require(c > 0, f"base_cutoff must be > 0, got {c!r} rad/s")
        return
    for key in ("alpha", "beta"):
        if opts.get(key) is not None:
            value = finite(key, opts[key])
            require(value > 0, f"{key} must be > 0, got {value!r}")


class Approach:
    """One learner: an optional friction learner, an optional ILC update and a schedule (module docstring).

    `Approach(kind, name=None, **options)` builds a preset (`PRESETS`); Approach(name=..., ilc=..., friction=...,
    ilc_start=..., injection=...) composes parts. Immutable; `name` labels it in outputs (default: the kind,
    e.g. "parametric-2" for a preset that learns friction over 2 trials). Options of a preset are readable as
    attributes (`a.gamma`, `a.estimations`, `a.basis`, ...). After trial k the learner re-estimates friction if
    `friction.estimates_after(k)`, then updates the ILC input if k >= `ilc_start`.

    Parameters
    ----------
    kind : str or None, default None
        A preset: "conventional", "parametric", "combined", "norm-optimal", "two-step", "constrained",
        "gradient" or "model-free"; None composes one from `ilc=` and `friction=`.
    name : str or None, default None
        The label in outputs, non-empty; None derives it from the kind (or from the parts' class).
    ilc : object or None, default None
        An ILC update (`update(u_k, e_k)`, `mjilc.core.ILCUpdate`) or an `ILCSpec`; only without a kind.
    friction : FrictionLearner or None, default None
        A friction learner (`mjilc.core.FrictionLearnerProtocol`); only without a kind.
    ilc_start : int or None, default None
        The first trial after which the ILC updates, >= 0; None is after the friction learner's last estimation
        (0 without one).
    injection : {"reference", "torque"}, default "reference"
        Where the ILC input enters: added to r at the controller [rad], or to the torque [N m].
    **options
        A preset's options, with the units of its parts: `FrictionLearner`'s (basis, estimations, V, W1, W2,
        velocity_window [s], W2_scale, measurement), `ConventionalILC`'s (cutoff [rad/s], order, gamma, delta
        [samples]), norm-optimal's q, r1, r2, and those of the constrained, gradient and model-free kinds.

    Raises
    ------
    mjilc.ConfigError
        If the kind is unknown, an option is not used by the preset or is invalid, a preset is given `ilc=` or
        `friction=`, a composed approach has neither, a part lacks its methods, or `injection` is unknown.

    Examples
    --------
    >>> from mjilc import Approach, ConventionalILC
    >>> a = Approach("parametric", estimations=2)
    >>> a.name, a.ilc_start, a.estimations
    ('parametric-2', 2, 2)
    >>> Approach("conventional", gamma=0.25).gamma
    0.25
    >>> Approach(name="mine", ilc=ConventionalILC(T=0.01, cutoff=None)).name
    'mine'
    >>> Approach("ilc")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ConfigError: approach kind must be one of ('conventional', 'parametric', ...), got 'ilc' (or compose one: ...)
    """

    __slots__ = ("kind", "name", "friction", "ilc", "ilc_start", "injection", "options")

    def __init__(self, kind: str | None = None, name: str | None = None, *, ilc: Any = None,
                 friction: FrictionLearner | None = None, ilc_start: int | None = None,
                 injection: str = "reference", **options: Any) -> None:
        require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
        if kind is not None:
            require(kind in PRESETS, f"approach kind must be one of {KINDS}, got {kind!r} (or compose one: "
                                     "Approach(name=..., ilc=..., friction=...))")
            require(ilc is None and friction is None,
                    f"a preset ({kind!r}) builds its own parts; give ilc=/friction= without a kind")
            uses = preset_options(kind)
            unused = sorted(set(options) - set(uses))
            if unused:
                raise ConfigError(f"option {unused[0]!r} is not used by a {kind!r} approach; it uses "
                                  f"{', '.join(uses) or 'no options'}")
            learns, ilc_kind = PRESETS[kind]
            if learns:
                friction = FrictionLearner(**{k: options.get(k, d) for k, d in _FRICTION_DEFAULTS.items()})
            if ilc_kind is not None:
                factory, defaults, key = ILC_KINDS[ilc_kind]
                ilc_opts = {k: options.get(k, d) for k, d in defaults.items()}
                if ilc_kind == "conventional":
                    # checked now, nothing built; the cut-off against Nyquist (pi/T) once built at the loop's T
                    ConventionalILC.check_options(**ilc_opts)
                elif ilc_kind == "norm-optimal":
                    NormOptimalSpec(**ilc_opts)
                else:
                    _check_new_options(ilc_kind, ilc_opts)
                ilc = ILCSpec(ilc_kind, ilc_opts, factory, key)
            if name is None:
                name = f"{kind}-{friction.estimations}" if learns else kind
        else:
            require(not options, f"options {sorted(options)} need a preset kind; a composed approach takes its "
                                 "options in its parts")
            require(ilc is not None or friction is not None,
                    "an approach needs a kind (one of " + ", ".join(KINDS) + ") or at least one of ilc=, friction=")
            if ilc is not None and not isinstance(ilc, ILCSpec):
                require(callable(getattr(ilc, "update", None)),
                        f"ilc must have an update(u_k, e_k) method (mjilc.core.ILCUpdate), got {type(ilc).__name__}")
            if friction is not None:
                for attr in ("estimates_after", "estimate", "feedforward"):
                    require(callable(getattr(friction, attr, None)),
                            f"friction must implement mjilc.core.FrictionLearnerProtocol; "
                            f"{type(friction).__name__} has no {attr!r}")
            if name is None:
                name = (type(ilc).__name__ if ilc is not None and not isinstance(ilc, ILCSpec) else
                        ilc.kind if ilc is not None else "friction")
        require(isinstance(name, str) and name != "", f"approach name must be a non-empty string, got {name!r}")
        if ilc_start is None:
            ilc_start = getattr(friction, "estimations", 0) if friction is not None else 0
        ilc_start = _int("ilc_start", ilc_start, 0)
        for slot, value in (("kind", kind), ("name", name), ("friction", friction), ("ilc", ilc),
                            ("ilc_start", ilc_start), ("injection", injection), ("options", dict(options))):
            object.__setattr__(self, slot, value)

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError(f"Approach is immutable; build a new one instead of setting {key!r}")

    def __getattr__(self, key: str) -> Any:
        # the options of a preset's parts, e.g. a.gamma, a.estimations, a.basis
        friction = object.__getattribute__(self, "friction")
        ilc = object.__getattribute__(self, "ilc")
        if isinstance(friction, FrictionLearner) and key in _FRICTION_DEFAULTS:
            return getattr(friction, key)
        if isinstance(ilc, ILCSpec) and key in ilc.options:
            return ilc.options[key]
        raise AttributeError(f"approach {object.__getattribute__(self, 'name')!r} has no option {key!r}")

    def __repr__(self) -> str:
        return f"Approach({self.describe()!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Approach) and self.describe() == other.describe() and \
            self.friction == other.friction and (self.ilc is other.ilc or self.ilc == other.ilc)

    __hash__ = None  # type: ignore[assignment]

    @property
    def learns_friction(self) -> bool:
        """True when the approach has a friction learner."""
        return self.friction is not None

    @property
    def ilc_kind(self) -> str | None:
        """"conventional", "norm-optimal", a user class's import path or type name, or None."""
        if self.ilc is None:
            return None
        return self.ilc.kind if isinstance(self.ilc, ILCSpec) else type(self.ilc).__name__

    def conventional(self, T: float) -> ConventionalILC:
        """The `ConventionalILC` of a preset with conventional ILC, at sample time T (the one `build_ilc` gives
        every loop at T)."""
        require(isinstance(self.ilc, ILCSpec) and self.ilc.kind == "conventional",
                f"approach {self.name!r} has no conventional ILC")
        return self.ilc.built_for((T,), lambda: ConventionalILC(T=T, **self.ilc.options))  # `_conventional_key`

    def build_ilc(self, ctx: LearningContext):
        """The ILC update for the loop `ctx` (an object given directly is used as it is), or None."""
        if self.ilc is None:
            return None
        return self.ilc.build(ctx) if isinstance(self.ilc, ILCSpec) else plugin.contain_ilc(self.ilc)  # the plug-in guard

    def with_options(self, **changes: Any) -> "Approach":
        """A copy of a preset with some options changed."""
        require(self.kind is not None, f"approach {self.name!r} is composed, not a preset; build a new one")
        opts = {**self.options, **changes}
        return Approach(self.kind, self.name, injection=self.injection, **opts)

    def describe(self) -> dict:
        """JSON-able: the name, kind ("composed" without a preset), injection and the parts' options."""
        out: dict[str, Any] = {"name": self.name, "kind": self.kind or "composed", "injection": self.injection}
        if self.friction is not None:
            out.update(self.friction.describe() if hasattr(self.friction, "describe") else
                       {"friction": type(self.friction).__name__})
        if self.ilc is not None:
            if isinstance(self.ilc, ILCSpec):
                d = self.ilc.describe()
                if self.kind is None:
                    out["ilc"] = d
                else:
                    d.pop("kind")
                    out.update(d)
            else:
                out["ilc"] = self.ilc.describe() if hasattr(self.ilc, "describe") else {"kind": type(self.ilc).__name__}
            if self.friction is not None:
                out["ilc_start"] = self.ilc_start
        return out
