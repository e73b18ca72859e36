"""The iteration driver: repeated trials of one reference, learning between them.

Approaches (paper Section 6 and beyond):

- ``conventional`` (paper I): u_{k+1} = Q(u_k + L e_k) after every trial (`ConventionalILC`).
- ``parametric`` (paper II): model correction only. After each of the first `estimations` trials the friction
  model theta is re-estimated by eq. 19 from that trial's data; afterwards the feed-forward is frozen.
- ``combined`` (paper III): parametric for `estimations` trials, then conventional ILC on top of the frozen
  friction feed-forward.
- ``norm-optimal``: u_{k+1} from eq. 15 on the learner's lifted model of the friction-free loop.
- ``two-step``: parametric for `estimations` trials, then norm-optimal ILC on top.

Friction from operational data (Section 3): the torque that went to friction in trial k is
Y_k = u_p = u_c - u_I, the controller output less its integral part; with a PD there is none, so
Y_k = u_fb + u_fric (the PD output plus the friction feed-forward applied in trial k; the inertia
feed-forward cancels J x''). The regressors are evaluated at the velocity estimated from the measured y
(`friction.estimate_velocity`, a 0.4 s Savitzky-Golay derivative); the learned model is applied at the
reference velocity r' (the model-inversion step): u_fric = phi(r')' theta.

The measurement noise of trial k depends only on (seed, k): `numpy.random.default_rng((seed, k))`. So every
approach sees the same noise realisations, and a longer run extends a shorter one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import friction as fr
from .errors import ConfigError, finite, require
from .ilc import ConventionalILC, NormOptimalILC
from .loop import INJECTIONS, PAPER_NOISE_VARIANCE, Episode, run_episode
from .params import ControllerParams, JointParams
from .plants import Plant
from .reference import Reference

KINDS = ("conventional", "parametric", "combined", "norm-optimal", "two-step")
_FRICTION_KINDS = ("parametric", "combined", "two-step")
_ILC_KINDS = {"conventional": "conventional", "combined": "conventional", "norm-optimal": "norm-optimal",
              "two-step": "norm-optimal"}


def _int(name: str, value: Any, low: int) -> int:
    require(isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= low,
            f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Approach:
    """One learner and its options. `name` labels it in outputs (default: the kind, e.g. "parametric-2").

    Friction (parametric, combined, two-step): `estimations` trials of model correction with `basis`
    (default Coulomb, eq. 34) and weights V, W1, W2 of eq. 19; `velocity_window` [s] of the differentiator.
    Conventional ILC (conventional, combined): Q cut-off [rad/s] (None: Q = 1), order, gamma, delta.
    Norm-optimal (norm-optimal, two-step): weights q, r1, r2 of eq. 15 (scalars times identity). The default
    r2 = 10 trades speed for noise: on the model the slowest directions contract by r2/(r2 + q sigma_i^2)
    (~0.91 per iteration at low frequency, where sigma ~ 1); with the paper's noise, r2 = 0.1 and 1 end at
    ||r - x|| ~ 0.117 and 0.095, r2 = 10 at ~0.080 (analytic plant, 3 seeds, mean of iterations 40-49).
    `injection`: where the ILC input enters, "reference" (a position added to r at the PD) or "torque".
    """

    kind: str
    name: str | None = None
    estimations: int = 1
    basis: Any = field(default_factory=fr.CoulombBasis)
    V: float = 1.0
    W1: float = 0.0
    W2: float = 0.0
    velocity_window: float = 0.4
    cutoff: float | None = 15.0
    order: int = 2
    gamma: float = 0.5
    delta: int = 2
    q: float = 1.0
    r1: float = 0.0
    r2: float = 10.0
    injection: str = "reference"

    def __post_init__(self) -> None:
        require(self.kind in KINDS, f"approach kind must be one of {KINDS}, got {self.kind!r}")
        require(self.injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {self.injection!r}")
        _int("estimations", self.estimations, 1)
        for key in ("V", "W1", "W2", "q", "r1", "r2"):
            value = finite(key, getattr(self, key))
            require(value >= 0, f"{key} must be >= 0, got {value!r}")
            object.__setattr__(self, key, value)
        w = finite("velocity_window", self.velocity_window, "s")
        require(w > 0, f"velocity_window must be > 0, got {w!r} s")
        if self.name is None:
            default = f"{self.kind}-{self.estimations}" if self.kind in _FRICTION_KINDS else self.kind
            object.__setattr__(self, "name", default)
        require(isinstance(self.name, str) and self.name != "", f"approach name must be a non-empty string, got {self.name!r}")

    @property
    def learns_friction(self) -> bool:
        return self.kind in _FRICTION_KINDS

    @property
    def ilc_kind(self) -> str | None:
        return _ILC_KINDS.get(self.kind)

    def conventional(self, T: float) -> ConventionalILC:
        return ConventionalILC(T=T, cutoff=self.cutoff, order=self.order, gamma=self.gamma, delta=self.delta)

    def describe(self) -> dict:
        out: dict[str, Any] = {"name": self.name, "kind": self.kind, "injection": self.injection}
        if self.learns_friction:
            out.update(estimations=self.estimations, basis=self.basis.describe(), V=self.V, W1=self.W1, W2=self.W2,
                       velocity_window=self.velocity_window)
        if self.ilc_kind == "conventional":
            out.update(cutoff=self.cutoff, order=self.order, gamma=self.gamma, delta=self.delta)
        if self.ilc_kind == "norm-optimal":
            out.update(q=self.q, r1=self.r1, r2=self.r2)
        return out


@dataclass(frozen=True)
class LearningResult:
    """What `learn` did. Per iteration k = 0 .. iterations_done - 1: `episodes[k]`, `error_norms[k]` =
    ||r - x_k||_2 on the noise-free output [rad], `thetas[k]` (the friction parameters in effect in trial k,
    or None). `estimates` holds theta after each estimation. `u_ilc`, `u_fric`: the inputs learned for
    the next trial. `status`: "completed", "diverged" or "interrupted"; `message` says why it stopped."""

    approach: Approach
    episodes: tuple[Episode, ...]
    error_norms: np.ndarray
    thetas: tuple[np.ndarray | None, ...]
    estimates: tuple[np.ndarray, ...]
    u_ilc: np.ndarray
    u_fric: np.ndarray
    status: str
    message: str = ""

    @property
    def iterations_done(self) -> int:
        return len(self.episodes)

    @property
    def friction_model(self) -> fr.FrictionModel | None:
        if not self.estimates:
            return None
        return fr.FrictionModel(self.approach.basis, self.estimates[-1])


def _as_approach(approach: Approach | str) -> Approach:
    if isinstance(approach, Approach):
        return approach
    if isinstance(approach, str):
        return Approach(approach)
    raise ConfigError(f"approach must be an Approach or one of {KINDS}, got {type(approach).__name__}")


class Learner:
    """One approach learning on one plant, a trial at a time: `run_iteration()` runs trial k, then learns.

    `learn` loops it; the experiment runner interleaves several learners so that after every iteration
    all approaches have the same number of trials (outputs on disk stay consistent if a run is stopped).
    Arguments as for `learn`.
    """

    def __init__(self, approach: Approach | str, *, plant: Plant, reference: Reference, seed: int = 0,
                 controller: ControllerParams = ControllerParams(), noise_variance: float = PAPER_NOISE_VARIANCE,
                 model: JointParams | None = None, divergence_factor: float = 10.0) -> None:
        approach = _as_approach(approach)
        self.seed = _int("seed", seed, 0)
        self.factor = finite("divergence_factor", divergence_factor)
        require(self.factor > 1, f"divergence_factor must be > 1, got {self.factor!r}")
        N, T = reference.N, controller.T
        require(approach.delta < N, f"delta = {approach.delta} must be < N = {N} samples of the reference")
        self.approach, self.plant, self.reference, self.controller = approach, plant, reference, controller
        self.noise_variance = noise_variance
        model = model if model is not None else getattr(plant, "params", JointParams())
        self._conventional = approach.conventional(T) if approach.ilc_kind == "conventional" else None
        self._norm_optimal = (NormOptimalILC.from_loop(N, params=model, controller=controller,
                                                       injection=approach.injection, Q=approach.q, R1=approach.r1,
                                                       R2=approach.r2)
                              if approach.ilc_kind == "norm-optimal" else None)
        self._phi_ref = approach.basis.regressors(reference.velocity) if approach.learns_friction else None
        self.u_ilc, self.u_fric = np.zeros(N), np.zeros(N)
        self.theta: np.ndarray | None = None
        self.episodes: list[Episode] = []
        self.norms: list[float] = []
        self.thetas: list[np.ndarray | None] = []
        self.estimates: list[np.ndarray] = []
        self.status, self.message = "running", ""

    @property
    def k(self) -> int:
        """The number of trials run so far (the next trial's index)."""
        return len(self.episodes)

    def run_iteration(self) -> Episode:
        """Run trial k with the current inputs, record it, and learn the inputs of trial k + 1.

        Sets `status` to "diverged" (and learns nothing more) when ||r - x_k|| is non-finite or exceeds
        `divergence_factor` x its iteration-0 value."""
        require(self.status == "running", f"learner {self.approach.name!r} has stopped ({self.status})")
        a, k, T = self.approach, self.k, self.controller.T
        ep = run_episode(self.plant, self.reference, controller=self.controller, ilc_input=self.u_ilc,
                         injection=a.injection, friction_torque=self.u_fric, noise_variance=self.noise_variance,
                         seed=(self.seed, k))
        self.episodes.append(ep)
        self.norms.append(ep.error_norm)
        self.thetas.append(self.theta)
        norm = self.norms[-1]
        if not math.isfinite(norm) or norm > self.factor * self.norms[0]:
            self.status = "diverged"
            self.message = (f"{a.name}: stopped at iteration {k}: ||r - x|| = {norm:.4g} rad exceeds "
                            f"{self.factor:g} x iteration 0 ({self.norms[0]:.4g} rad)")
            return ep
        if a.learns_friction and k < a.estimations:
            v_hat = fr.estimate_velocity(ep.y, T, window=a.velocity_window)
            prev = self.theta if self.theta is not None else np.zeros(a.basis.n)
            self.theta = fr.estimate(a.basis.regressors(v_hat), ep.u_fb + ep.u_fric, prev, V=a.V, W1=a.W1, W2=a.W2)
            self.estimates.append(self.theta)
            self.u_fric = self._phi_ref @ self.theta
        elif self._conventional is not None:
            self.u_ilc = self._conventional.update(self.u_ilc, ep.e)
        elif self._norm_optimal is not None:
            self.u_ilc = self._norm_optimal.update(self.u_ilc, ep.e)
        return ep

    def result(self, iterations: int | None = None) -> LearningResult:
        """The record of the first `iterations` trials (default: all); status "completed" unless the learner
        diverged or was interrupted. Truncating keeps the estimates made from the kept trials only."""
        n = self.k if iterations is None else min(iterations, self.k)
        status = "completed" if self.status == "running" else self.status
        message = self.message or f"{n} iterations"
        kept = min(len(self.estimates), n, self.approach.estimations if self.approach.learns_friction else 0)
        return LearningResult(self.approach, tuple(self.episodes[:n]), np.array(self.norms[:n]),
                              tuple(self.thetas[:n]), tuple(self.estimates[:kept]), self.u_ilc.copy(),
                              self.u_fric.copy(), status, message)


def learn(
    approach: Approach | str,
    *,
    plant: Plant,
    reference: Reference,
    iterations: int,
    seed: int = 0,
    controller: ControllerParams = ControllerParams(),
    noise_variance: float = PAPER_NOISE_VARIANCE,
    model: JointParams | None = None,
    divergence_factor: float = 10.0,
    on_iteration: Callable[[int, Episode], None] | None = None,
) -> LearningResult:
    """Run `iterations` trials of `approach` on `plant` (see the module docstring).

    model: the learner's model of the joint (for norm-optimal G and nothing else); default the plant's
    own parameters, so plant-model mismatch is one argument. A run stops early, with status "diverged",
    when ||r - x_k|| exceeds `divergence_factor` times its iteration-0 value or becomes non-finite, and with
    status "interrupted" on KeyboardInterrupt; the iterations done are kept. `on_iteration(k, episode)` is
    called after each trial.
    """
    iterations = _int("iterations", iterations, 1)
    learner = Learner(approach, plant=plant, reference=reference, seed=seed, controller=controller,
                      noise_variance=noise_variance, model=model, divergence_factor=divergence_factor)
    try:
        while learner.k < iterations and learner.status == "running":
            ep = learner.run_iteration()
            if on_iteration is not None:
                on_iteration(learner.k - 1, ep)
    except KeyboardInterrupt:
        learner.status, learner.message = "interrupted", f"interrupted after {learner.k} iterations"
    return learner.result()
