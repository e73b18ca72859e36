"""ILC convergence criteria on the friction-free loop (its model: `mjilc.analysis.lifted`).

Convergence of u_{k+1} = Q(u_k + L e_k) on e_k = e_0' - T_u u_k (docs/convergence.md):
asymptotic iff rho(Q(I - L T_u)) < 1; monotone in the 2-norm if sigma_max(Q(I - L T_u)) < 1; the frequency
condition of eq. 4, max_w |Q(e^{iwT})| |1 - L(e^{iwT}) T_u(e^{iwT})| < 1, is sufficient (and approximate for
a finite trial). The dense figures here are O(N^3); `mjilc.analysis.guard` decides at any N, matrix-free, after
removing the samples whose input is never updated.

`loop_model`, `lifted_tu`, `lifted_tr`, `LoopModel` and `plant_zoh` are re-exported from `mjilc.analysis.lifted`,
`frequency_criterion` from `mjilc.analysis.guard`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .guard import conventional_map, frequency_criterion
from .lifted import LoopModel, lifted_tr, lifted_tu, loop_model, plant_zoh
from ..control.feedback import ControllerParams
from ..model.joint import JointParams


@dataclass(frozen=True)
class Convergence:
    """Convergence figures of a conventional ILC design on the friction-free loop."""

    spectral_radius: float  # of the whole M = Q(I - L T_u), structural samples included
    max_singular_value: float
    spectral_radius_deflated: float  # of M on the learnable inputs (`mjilc.analysis.guard`: structural samples removed)
    spectral_radius_deflated_perturbed: float  # of that matrix + E, ||E||_F = 1e-12: its conditioning
    max_singular_value_deflated: float
    structural_samples: list  # inputs never updated (the last delta samples for Q = 1)
    frequency_criterion_max: float
    frequency_criterion_argmax: float  # [rad/s]
    predicted_final_error_norm: float
    predicted_rate: float  # the predicted contraction ||e_{k+1}||/||e_k|| of the first iterations
    N: int
    injection: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def analyze_conventional(ilc, reference, *, params: JointParams = JointParams(),
                         controller: ControllerParams = ControllerParams(), injection: str = "reference",
                         iterations: int = 5, n_frequencies: int = 2000) -> Convergence:
    """Lifted and frequency-domain figures of `ilc` (a `ConventionalILC`) for `reference` (eq. 4-5)."""
    N = reference.N
    Tu = lifted_tu(N, params=params, controller=controller, injection=injection)
    Tr = lifted_tr(N, params=params, controller=controller, injection=injection)
    Q, L = ilc.q_matrix(N), ilc.l_matrix(N)
    I = np.eye(N)
    M = Q @ (I - L @ Tu)
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    sigma = float(np.linalg.norm(M, 2))
    keep = ~conventional_map(ilc, loop_model(params, controller, injection), N).frozen
    Ma = M[np.ix_(keep, keep)]
    rho_a = float(np.max(np.abs(np.linalg.eigvals(Ma))))
    E = np.random.default_rng(0).standard_normal(Ma.shape)
    rho_p = float(np.max(np.abs(np.linalg.eigvals(Ma + E * (1e-12 / np.linalg.norm(E))))))
    sigma_a = float(np.linalg.norm(Ma, 2))
    w = np.linspace(np.pi / controller.T / n_frequencies, np.pi / controller.T, n_frequencies)
    _, _, crit = frequency_criterion(ilc, loop_model(params, controller, injection), w)
    e0 = reference.r - Tr @ reference.r
    # fixed point: u = Q(u + L(e0 - Tu u))  =>  (I - Q + Q L Tu) u = Q L e0  (eq. 5 in lifted form); the
    # structural inputs keep their initial value 0 (their rows of the system are zero), the rest solve it
    u_inf = np.zeros(N)
    u_inf[keep] = np.linalg.solve((I - Q + Q @ L @ Tu)[np.ix_(keep, keep)], (Q @ L @ e0)[keep])
    e_inf = e0 - Tu @ u_inf
    e, u, norms = e0, np.zeros(N), [np.linalg.norm(e0)]
    for _ in range(iterations):
        u = Q @ (u + L @ e)
        e = e0 - Tu @ u
        norms.append(np.linalg.norm(e))
    rate = float(np.exp(np.mean(np.diff(np.log(norms[1:]))))) if iterations >= 2 else norms[1] / norms[0]
    return Convergence(rho, sigma, rho_a, rho_p, sigma_a, [int(i) for i in np.flatnonzero(~keep)], float(crit.max()), float(w[np.argmax(crit)]), float(np.linalg.norm(e_inf)),
                       rate, N, injection)


def spectral_radius(ilc, N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
                    injection: str = "reference") -> float:
    """rho(Q(I - L T_u)) of a `ConventionalILC` on the friction-free loop over N samples."""
    Tu = lifted_tu(N, params=params, controller=controller, injection=injection)
    M = ilc.q_matrix(N) @ (np.eye(N) - ilc.l_matrix(N) @ Tu)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def measured_rate(norms: np.ndarray, first: int = 1, last: int = 5) -> float:
    """Geometric mean of ||e_{k+1}|| / ||e_k|| over k = first .. last - 1 (iterations first..last)."""
    n = np.asarray(norms, dtype=float)[first : last + 1]
    return float(np.exp(np.mean(np.diff(np.log(n)))))


FINAL_WINDOW = 10  # iterations that "final" averages over (fewer when the run is shorter): the noise's spread
FINAL_DEFINITION = ("mean of ||r - x_k||_2 over the last min(10, K - 1) iterations k = max(1, K - 10) .. K - 1 of a "
                    "run of K iterations; iteration 0 (no learning yet) only when K = 1")


def final_window(iterations: int) -> tuple[int, int]:
    """The first and last iteration (inclusive) that `final_norm` averages for a run of `iterations` = K trials:
    (max(1, K - 10), K - 1), and (0, 0) when K = 1.

    Parameters
    ----------
    iterations : int
        K >= 1, the trials of the run, iteration 0 included.

    Returns
    -------
    tuple of int
        (first, last), both inclusive.

    Examples
    --------
    >>> from mjilc.analysis.criteria import final_window
    >>> final_window(50), final_window(3), final_window(1)
    ((40, 49), (1, 2), (0, 0))
    """
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 1:
        raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
    K = int(iterations)
    return (0, 0) if K == 1 else (max(1, K - FINAL_WINDOW), K - 1)


def final_norm(norms) -> float:
    """The run's "final" error norm, the one definition every command uses (docs/experiments.md): the mean of
    ||r - x_k||_2 over the last min(10, K - 1) iterations of K, i.e. k = max(1, K - 10) .. K - 1
    (`final_window`). Iteration 0 is the loop without learning and is never averaged in, unless it is the only
    one (K = 1). The mean over 10 iterations damps the trial-to-trial spread that the measurement noise gives a
    single iteration: in `mjilc paper` (seed 0) ||r - x_k||_2 over k = 20 .. 49 has a standard deviation of
    0.005 rad (about 6 % of its value) for every approach, the mean of 10 about 0.0016 rad.

    Parameters
    ----------
    norms : array_like, shape (K,)
        ||r - x_k||_2 [rad] for k = 0 .. K - 1, K >= 1 (a non-finite norm in the window, as a diverged
        simulation may leave, makes the mean non-finite: it is reported, not hidden).

    Returns
    -------
    float
        The mean [rad].

    Raises
    ------
    ValueError
        `norms` is empty or not one-dimensional.

    Examples
    --------
    >>> from mjilc.analysis.criteria import final_norm
    >>> final_norm([0.3, 0.2, 0.1])     # iterations 1 and 2: (0.2 + 0.1) / 2
    0.15000000000000002
    >>> final_norm([0.32])              # one trial: iteration 0 is all there is
    0.32
    >>> final_norm([1.0] * 40 + [0.5] * 10)  # K = 50: iterations 40 .. 49
    0.5
    """
    n = np.asarray(norms, dtype=float)
    if n.ndim != 1 or n.size == 0:
        raise ValueError(f"norms must be a non-empty 1-D sequence of error norms, got shape {n.shape}")
    first, last = final_window(n.size)
    return float(n[first : last + 1].mean())


__all__ = ["Convergence", "FINAL_DEFINITION", "FINAL_WINDOW", "LoopModel", "analyze_conventional", "final_norm",
           "final_window", "frequency_criterion", "lifted_tr", "lifted_tu", "loop_model", "measured_rate", "plant_zoh",
           "spectral_radius"]
