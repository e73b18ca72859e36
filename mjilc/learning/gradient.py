"""Gradient ILC, with a model (T̂ᵀ applied matrix-free) and without one (Huo et al.'s three experiments).

Both descend the tracking cost ½‖e‖² along its gradient in the learned input a, −Tᵀe (e = r − y, y = T_r r + T a
on a linear loop with the lifted Toeplitz T = T_u of `mjilc.analysis.lifted`):

**GradientILC**:  a_{k+1} = a_k + β T̂ᵀ e_k,  T̂ the learner's model, T̂ᵀ e applied in O(N) by running the model's
filter backwards in time (`LoopModel.apply_transpose`: T̂ is Toeplitz, so T̂ᵀ = J T̂ J with J the time reversal).
On the model e_{k+1} = (I − β T̂ T̂ᵀ) e_k: every singular direction of T̂ with σ_i > 0 contracts by
|1 − β σ_i²|, so the iteration converges monotonically in ‖e‖ iff 0 < β σ̄(T̂)² < 2. The default β = 1/σ̄²
removes the top direction in one step (the slowest contract by 1 − σ_min²/σ̄²); σ̄ is the guard's Lanczos
estimate (`mjilc.analysis.guard.sigma_max`, relative Ritz residual ≤ 1e-12 on σ̄²). β σ̄² ≥ 2 is refused.

**ModelFreeILC** (Huo et al., "Model-free gradient iterative learning control for non-linear systems"): the
gradient is measured instead of modelled. Per iteration k:

    experiment 1: run a_k,                       error e_1 = r − y_1   (the iteration's tracking error)
    experiment 2: run â = mean(a_k) (constant),  output y_2
    experiment 3: run â + α J e_1,               output y_3           (J e: e reversed in time)
    update:       a_{k+1} = a_k + (β/α) J (y_3 − y_2) = a_k + (β/α) J (e_2 − e_3).

On a linear loop y_3 − y_2 = α T J e_1 (the reference's and â's responses cancel), and J T J = Tᵀ, so the update
is exactly gradient ILC with the true T: a_{k+1} = a_k + β Tᵀ e_1. Experiments 1 and 2 do not depend on each other
and run together in one lock-step round; experiment 3 needs e_1 and runs in the next: an iteration costs two
batched rounds and three trials. α scales the probing trial (a large α‖e_1‖ lifts y_3 − y_2 above the noise;
on a nonlinear plant a small one keeps it in the linear range); β as for gradient ILC (β σ̄(T)² < 2 with the
plant's own T), taken from the learner's model when not given.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import finite, require
from ..analysis.guard import GuardReport, sigma_max
from ..analysis.lifted import LoopModel, axis_learner_size, pd_loop_model
from ..control.loop import PAPER_NOISE_VARIANCE, signal
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..control.reference import Reference

__all__ = ["GradientILC", "ModelFreeILC", "ModelFreeRun", "RETRY_STEPS", "lifted_sigma_max", "run_model_free"]


@dataclass(frozen=True)
class _LiftedOperator:
    """T̂ over N samples as the guard's Lanczos takes an operator: `learnable`, `apply`, `apply_transpose`, `dense`."""

    model: LoopModel
    N: int

    @property
    def learnable(self) -> int:
        return self.N

    def apply(self, x: np.ndarray) -> np.ndarray:
        return self.model.apply(x)

    def apply_transpose(self, y: np.ndarray) -> np.ndarray:
        return self.model.apply_transpose(y)

    def dense(self) -> np.ndarray:
        return self.model.apply(np.eye(self.N))


RETRY_STEPS = 600  # Lanczos steps of the second attempt when the guard's budget did not converge


def lifted_sigma_max(model: LoopModel, N: int) -> tuple[float, bool]:
    """(σ̄(T̂), converged) of the lifted N x N model by the guard's Lanczos on T̂ᵀT̂ (`mjilc.analysis.guard.sigma_max`):
    its step budget first, then, if the top of the spectrum clusters (torque injection: the loop's resonance
    gives many singular values within 1e-6 of σ̄), once more with `RETRY_STEPS`. Not converged: a lower bound."""
    op = _LiftedOperator(model, int(N))
    sigma, converged = sigma_max(op)
    if not converged:
        sigma, converged = sigma_max(op, steps=min(int(N), RETRY_STEPS))
    return sigma, converged


def _model(model: Any, controller: ControllerParams | None, injection: str, T: float, who: str) -> LoopModel:
    """The learner's loop model: a `LoopModel` as given (its T checked), or the PD loop of a `JointParams` by
    `mjilc.analysis.lifted.pd_loop_model` (the design checks shared with `ConstrainedILC`)."""
    if isinstance(model, LoopModel):
        require(abs(model.T - T) <= 1e-12 * T, f"the model's T = {model.T!r} s differs from T = {T!r} s")
        return model
    require(isinstance(model, JointParams), f"model must be a JointParams (the learner's joint) or a LoopModel, got "
                                            f"{type(model).__name__}")
    return pd_loop_model(model, controller, injection, T, who=who)[1]


def _step(beta: Any, sigma: float, converged: bool, who: str) -> tuple[float, float]:
    """(beta, beta sigma^2), beta defaulting to 1/sigma^2; refuses beta <= 0 and beta sigma^2 >= 2."""
    require(sigma > 0, f"{who}: the model's largest singular value is {sigma!r}; the loop model has no gain")
    b = 1.0 / sigma**2 if beta is None else finite("beta", beta)
    require(b > 0, f"beta must be > 0, got {b!r}")
    bs2 = b * sigma**2
    bound = f"sigma_max(T) = {sigma:.6g} by Lanczos{'' if converged else ' (a lower bound: not converged)'}"
    require(bs2 < 2, f"beta = {b!r} gives beta sigma^2 = {bs2:.6g} >= 2 ({bound}): gradient ILC diverges on the "
                     f"model; choose beta < 2/sigma^2 = {2 / sigma**2:.6g}, e.g. the default 1/sigma^2")
    return b, bs2


def _report(who: str, beta: float, sigma: float, converged: bool, bs2: float, N: int, wall: float) -> GuardReport:
    decision = "converges" if converged else "inconclusive"
    text = (f"{decision}: beta sigma_max^2 = {bs2:.6g} (0 < beta sigma^2 < 2: monotone decrease of ||e|| on the "
            f"model, top direction contracting by |1 - beta sigma^2| = {abs(1 - bs2):.3g}) on {N} of {N} inputs")
    return GuardReport(decision, "beta_sigma2", float(bs2), wall, [], "", N, N,
                       {"sigma_max": sigma, "sigma_max_converged": converged, "beta": beta, "law": who}, text)


class GradientILC:
    """a_{k+1} = a_k + β T̂ᵀ e_k, T̂ᵀ matrix-free (module docstring).

    T [s], N samples, n_joints = 1, model: the learner's `JointParams` (or a `LoopModel`), with `controller`
    (the PD, `ControllerParams`) and `injection` building the loop model; beta: the step (default 1/σ̄(T̂)²).
    Constructed as `GradientILC(**options, T=, N=, n_joints=, model=)` from TOML. `guard` is its divergence
    guard's report (β σ̄² < 2 is required at construction)."""

    def __init__(self, T: float = 0.01, N: int = 400, n_joints: int = 1, model: Any = JointParams(), *,
                 controller: ControllerParams | None = None, injection: str = "reference",
                 beta: float | None = None) -> None:
        self.T, self.N = axis_learner_size(T, N, n_joints, "GradientILC")
        self.n_joints, self.injection = 1, injection
        self.loop = _model(model, controller, injection, self.T, "GradientILC")
        t0 = time.perf_counter()
        self.sigma_max, converged = lifted_sigma_max(self.loop, self.N)
        self.beta, bs2 = _step(beta, self.sigma_max, converged, "GradientILC")
        self.guard = _report("gradient", self.beta, self.sigma_max, converged, bs2, self.N, time.perf_counter() - t0)

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray:
        """a_{k+1} = a_k + β T̂ᵀ e_k for a_k (= u_k, the ILC input) and e_k of shape (N,) or (N, 1)."""
        a, e = _column("u_k", u_k, self.N), _column("e_k", e_k, self.N)
        out = a + self.beta * self.loop.apply_transpose(e)
        return out.reshape(np.shape(u_k))

    def describe(self) -> dict:
        return {"kind": "gradient", "N": self.N, "beta": self.beta, "sigma_max": self.sigma_max,
                "injection": self.injection}


def _column(name: str, x: Any, N: int) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 2 and a.shape[1:] == (1,):
        a = a[:, 0]
    return signal(name, a, N)


class ModelFreeILC:
    """Huo et al.'s model-free gradient ILC as two batched rounds per iteration (module docstring).

    T [s], N samples, n_joints = 1; alpha: the probing scale of experiment 3 (> 0; in the units of a per rad of
    error, 1 for reference injection); beta: the step (> 0; default 1/σ̄(T̂)² of the learner's `model`, which is
    then needed); model: the learner's `JointParams` or `LoopModel`, used only for beta's default and the check
    β σ̄(T̂)² < 2 (None: no check, beta required); a0: the first input (default zeros).

    The driver's protocol, per iteration k (`run_model_free` is one):

        inputs = ilc.inputs_for_round(0)    # [a_k, â 1]: run both in one lock-step round
        ilc.take(0, [e_1, e_2])             # their errors r - y
        inputs = ilc.inputs_for_round(1)    # [â 1 + α J e_1]: run it
        a_next = ilc.take(1, [e_3])         # the update; ilc.input is now a_{k+1}

    `input` is a_k, `error` the last e_1 (the tracking error of the iteration), `iteration` k. The rounds must
    come in order; anything else is a `ConfigError`."""

    rounds = 2

    def __init__(self, T: float = 0.01, N: int = 400, n_joints: int = 1, model: Any = JointParams(), *,
                 controller: ControllerParams | None = None, injection: str = "reference", alpha: float = 1.0,
                 beta: float | None = None, a0: np.ndarray | None = None) -> None:
        self.T, self.N = axis_learner_size(T, N, n_joints, "ModelFreeILC")
        self.n_joints, self.injection = 1, injection
        self.alpha = finite("alpha", alpha)
        require(self.alpha > 0, f"alpha must be > 0, got {self.alpha!r}")
        self.guard: GuardReport | None = None
        self.sigma_max: float | None = None
        if model is None:
            require(beta is not None, "ModelFreeILC without a model needs beta (its step); give beta > 0 below "
                                      "2/sigma_max(T)^2 of the plant's lifted loop")
            self.beta = finite("beta", beta)
            require(self.beta > 0, f"beta must be > 0, got {self.beta!r}")
        else:
            loop = _model(model, controller, injection, self.T, "ModelFreeILC")
            t0 = time.perf_counter()
            self.sigma_max, converged = lifted_sigma_max(loop, self.N)
            self.beta, bs2 = _step(beta, self.sigma_max, converged, "ModelFreeILC")
            self.guard = _report("model-free", self.beta, self.sigma_max, converged, bs2, self.N,
                                 time.perf_counter() - t0)
        self.input = np.zeros(self.N) if a0 is None else _column("a0", a0, self.N)
        self.iteration = 0
        self.error: np.ndarray | None = None
        self._next_round = 0
        self._e1: np.ndarray | None = None
        self._e2: np.ndarray | None = None

    @property
    def a_hat(self) -> float:
        """â = mean(a_k): the constant input of experiment 2."""
        return float(np.mean(self.input))

    def inputs_for_round(self, round: int) -> list[np.ndarray]:
        """The ILC inputs of round 0 ([a_k, â 1]) or round 1 ([â 1 + α J e_1]), each of shape (N,)."""
        require(round == self._next_round, f"round {round!r} out of order: iteration {self.iteration} expects round "
                                           f"{self._next_round} next (0: experiments 1 and 2, 1: experiment 3)")
        const = np.full(self.N, self.a_hat)
        if round == 0:
            return [self.input.copy(), const]
        return [const + self.alpha * self._e1[::-1]]

    def take(self, round: int, errors: Sequence[np.ndarray]) -> np.ndarray | None:
        """The errors r - y of the round's experiments, in the order `inputs_for_round` gave them. After round 1
        returns a_{k+1} (also `input`); after round 0 returns None."""
        require(round == self._next_round, f"take({round!r}) out of order: iteration {self.iteration} expects round "
                                           f"{self._next_round}")
        errors = list(errors)
        expected = 2 if round == 0 else 1
        require(len(errors) == expected, f"round {round} has {expected} experiment(s), got {len(errors)} errors")
        if round == 0:
            self._e1 = _column("e_1", errors[0], self.N)
            self._e2 = _column("e_2", errors[1], self.N)
            self.error = self._e1.copy()
            self._next_round = 1
            return None
        e3 = _column("e_3", errors[0], self.N)
        # y_3 - y_2 = (r - e_3) - (r - e_2) = e_2 - e_3
        self.input = self.input + (self.beta / self.alpha) * (self._e2 - e3)[::-1]
        self.iteration += 1
        self._next_round = 0
        self._e1 = self._e2 = None
        return self.input.copy()

    def describe(self) -> dict:
        return {"kind": "model-free", "N": self.N, "alpha": self.alpha, "beta": self.beta,
                "sigma_max": self.sigma_max, "injection": self.injection, "rounds_per_iteration": self.rounds}


@dataclass(frozen=True)
class ModelFreeRun:
    """A model-free run: `inputs` (K+1, N) a_0 ... a_K, `errors` (K, N) each iteration's experiment-1 error
    e_1 = r - y [rad], `error_norms` (K,) ||r - x|| of experiment 1 (noise-free) [rad], `trials` = 3K."""

    inputs: np.ndarray
    errors: np.ndarray
    error_norms: np.ndarray
    trials: int


def run_model_free(ilc: ModelFreeILC, plants: Sequence[Any], reference: Reference, *, iterations: int,
                   controller: Any = ControllerParams(), noise_variance: Any = PAPER_NOISE_VARIANCE,
                   seed: int = 0) -> ModelFreeRun:
    """Run `iterations` model-free iterations on two plants (`mjilc.core.Plant`, distinct objects of the same
    plant), each iteration as two lock-step rounds of `mjilc.control.batch.run_episodes`: experiments 1 and 2 on
    plants[0] and plants[1], then experiment 3 on plants[0]. Trial j of iteration k draws its noise from the seed
    (seed, k, j)."""
    from ..control.batch import run_episodes

    require(isinstance(ilc, ModelFreeILC), f"ilc must be a ModelFreeILC, got {type(ilc).__name__}")
    require(isinstance(iterations, (int, np.integer)) and not isinstance(iterations, bool) and iterations >= 1,
            f"iterations must be an integer >= 1, got {iterations!r}")
    plants = list(plants)
    require(len(plants) >= 2 and plants[0] is not plants[1],
            "run_model_free needs two distinct plant objects (experiments 1 and 2 run together)")
    require(reference.N == ilc.N, f"the reference has N = {reference.N} samples, the ILC N = {ilc.N}")
    inputs, errors, norms = [ilc.input.copy()], [], []
    for k in range(int(iterations)):
        a01 = ilc.inputs_for_round(0)
        eps = run_episodes(plants[:2], reference, controllers=controller, ilc_inputs=a01,
                           injections=ilc.injection, noise_variances=noise_variance,
                           seeds=[(seed, k, 0), (seed, k, 1)])
        for ep in eps:
            if isinstance(ep, Exception):
                raise ep
        ilc.take(0, [eps[0].e, eps[1].e])
        errors.append(eps[0].e.copy())
        norms.append(eps[0].error_norm)
        (a2,) = ilc.inputs_for_round(1)
        ep3 = run_episodes(plants[:1], reference, controllers=controller, ilc_inputs=[a2],
                           injections=ilc.injection, noise_variances=noise_variance, seeds=[(seed, k, 2)])[0]
        if isinstance(ep3, Exception):
            raise ep3
        inputs.append(ilc.take(1, [ep3.e]))
    return ModelFreeRun(np.array(inputs), np.array(errors), np.array(norms), 3 * int(iterations))
