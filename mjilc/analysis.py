"""The friction-free loop as a linear system: state space, lifted matrices, and ILC convergence criteria.

With f_c = 0 and no noise the loop of `mjilc.loop` is linear: x = T_r r + T_u u (paper eq. 1, lifted), with
x sampled at t = nT before u[n] acts, so T_u is strictly lower triangular. It is built from the loop's own
discrete dynamics: the ZOH discretisation (A_p, B_p) of 1/(J s^2 + f_v s) with state p = (x, x'), the PD
(eq. 31) with its memory q[n] = e_c[n-1], and for T_r the feed-forward (eq. 32) with memory r[n-1], r[n-2].

Reference injection (e_c = u - x):  u_tot = (K_P + K_D/T)(u - x) - (K_D/T) q,   q' = u - x
Torque injection    (e_c = -x):     u_tot = -(K_P + K_D/T) x - (K_D/T) q + u,   q' = -x
p' = A_p p + B_p u_tot. State z = (x, x', q); x = C z with C = (1, 0, 0); z[0] = 0.

Convergence of u_{k+1} = Q(u_k + L e_k) on e_k = e_0' - T_u u_k (docs/lifted-model.md):
asymptotic iff rho(Q(I - L T_u)) < 1; monotone in the 2-norm if sigma_max(Q(I - L T_u)) < 1; the frequency
condition of eq. 4, max_w |Q(e^{iwT})| |1 - L(e^{iwT}) T_u(e^{iwT})| < 1, is sufficient (and approximate for
a finite trial).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, toeplitz

from .errors import require
from .loop import INJECTIONS
from .params import ControllerParams, JointParams


def plant_zoh(params: JointParams, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation of J x'' = u - f_v x' over T: (A_p 2x2, B_p 2,) via the matrix exponential."""
    M = np.zeros((3, 3))
    M[0, 1] = 1.0
    M[1, 1] = -params.fv / params.J
    M[1, 2] = 1.0 / params.J
    E = expm(M * T)
    return E[:2, :2], E[:2, 2]


@dataclass(frozen=True)
class LoopModel:
    """z[n+1] = A z[n] + B u[n], x[n] = C z[n]: the map from the ILC input u to x (friction-free)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    T: float
    injection: str

    def markov(self, N: int) -> np.ndarray:
        """h[0..N-1] with h[0] = 0 and h[k] = C A^{k-1} B: the first column of T_u."""
        h = np.zeros(N)
        z = self.B.copy()
        for k in range(1, N):
            h[k] = self.C @ z
            z = self.A @ z
        return h

    def frequency_response(self, w: np.ndarray) -> np.ndarray:
        """T_u(e^{i w T}) = C (e^{i w T} I - A)^{-1} B at angular frequencies w [rad/s]."""
        n = self.A.shape[0]
        zs = np.exp(1j * np.asarray(w, dtype=float) * self.T)
        return np.array([self.C @ np.linalg.solve(z * np.eye(n) - self.A, self.B) for z in zs])


def loop_model(params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
               injection: str = "reference") -> LoopModel:
    """State-space model of the friction-free closed loop from the ILC input to x (module docstring)."""
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    T = controller.T
    Ap, Bp = plant_zoh(params, T)
    g0, g1 = controller.kp + controller.kd / T, controller.kd / T
    A = np.zeros((3, 3))
    A[:2, :2] = Ap - np.outer(Bp, [g0, 0.0])
    A[:2, 2] = -Bp * g1
    A[2, 0] = -1.0
    if injection == "reference":
        B = np.concatenate((Bp * g0, [1.0]))
    else:
        B = np.concatenate((Bp, [0.0]))
    return LoopModel(A, B, np.array([1.0, 0.0, 0.0]), T, injection)


def lifted_tu(N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
              injection: str = "reference") -> np.ndarray:
    """T_u (N x N): lower-triangular Toeplitz of the Markov parameters, zero diagonal."""
    h = loop_model(params, controller, injection).markov(N)
    return toeplitz(h, np.zeros(N))


def lifted_tr(N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
              injection: str = "reference") -> np.ndarray:
    """T_r (N x N) with x = T_r r + T_u u, including the loop's initial conditions (x[0] = r[0] at rest,
    e_c[-1] = 0, r[-1] = r[-2] = r[0]); the injection point does not change T_r."""
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    T = controller.T
    Ap, Bp = plant_zoh(params, T)
    g0, g1 = controller.kp + controller.kd / T, controller.kd / T
    jf = controller.feedforward_inertia(params) / T**2
    # state (x, x', q, r[n-1], r[n-2]); input r[n]
    A = np.zeros((5, 5))
    A[:2, :2] = Ap - np.outer(Bp, [g0, 0.0])
    A[:2, 2] = -Bp * g1
    A[:2, 3] = -2 * jf * Bp
    A[:2, 4] = jf * Bp
    A[2, 0] = -1.0
    A[4, 3] = 1.0
    B = np.concatenate((Bp * (g0 + jf), [1.0, 1.0, 0.0]))
    C = np.array([1.0, 0, 0, 0, 0])
    h = np.zeros(N)
    free = np.zeros(N)
    zb, z0 = B.copy(), np.array([1.0, 0, 0, 1.0, 1.0])  # initial state per unit r[0]
    free[0] = 1.0
    for k in range(1, N):
        h[k] = C @ zb
        zb = A @ zb
        z0 = A @ z0
        free[k] = C @ z0
    Tr = toeplitz(h, np.zeros(N))
    Tr[:, 0] += free
    return Tr


@dataclass(frozen=True)
class Convergence:
    """Convergence figures of a conventional ILC design on the friction-free loop."""

    spectral_radius: float
    max_singular_value: float
    frequency_criterion_max: float
    frequency_criterion_argmax: float  # [rad/s]
    predicted_final_error_norm: float
    predicted_rate: float  # the predicted contraction ||e_{k+1}||/||e_k|| of the first iterations
    N: int
    injection: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def frequency_criterion(ilc, model: LoopModel, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(|Q|, |1 - L T_u|, |Q||1 - L T_u|) at w [rad/s] (eq. 4). Q = |H|^2 for forward-backward filtering."""
    Qm = ilc.q_response(w)
    Lw = ilc.gamma * np.exp(1j * w * model.T * ilc.delta)
    one_minus = np.abs(1 - Lw * model.frequency_response(w))
    return Qm, one_minus, Qm * one_minus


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
    w = np.linspace(np.pi / controller.T / n_frequencies, np.pi / controller.T, n_frequencies)
    _, _, crit = frequency_criterion(ilc, loop_model(params, controller, injection), w)
    e0 = reference.r - Tr @ reference.r
    # fixed point: u = Q(u + L(e0 - Tu u))  =>  (I - Q + Q L Tu) u = Q L e0  (eq. 5 in lifted form)
    u_inf = np.linalg.solve(I - Q + Q @ L @ Tu, Q @ L @ e0)
    e_inf = e0 - Tu @ u_inf
    e, u, norms = e0, np.zeros(N), [np.linalg.norm(e0)]
    for _ in range(iterations):
        u = Q @ (u + L @ e)
        e = e0 - Tu @ u
        norms.append(np.linalg.norm(e))
    rate = float(np.exp(np.mean(np.diff(np.log(norms[1:]))))) if iterations >= 2 else norms[1] / norms[0]
    return Convergence(rho, sigma, float(crit.max()), float(w[np.argmax(crit)]), float(np.linalg.norm(e_inf)),
                       rate, N, injection)


def spectral_radius(ilc, N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
                    injection: str = "reference") -> float:
    """rho(Q(I - L T_u)) of a `ConventionalILC` on the friction-free loop over N samples."""
    Tu = lifted_tu(N, params=params, controller=controller, injection=injection)
    M = ilc.q_matrix(N) @ (np.eye(N) - ilc.l_matrix(N) @ Tu)
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def norm_optimal_contraction(reference, *, params: JointParams = JointParams(),
                             controller: ControllerParams = ControllerParams(), injection: str = "reference",
                             q: float = 1.0, r1: float = 0.0, r2: float = 10.0, iterations: int = 5) -> dict:
    """Predicted contraction of `NormOptimalILC` on its own (friction-free) model, R1 = 0 case.

    e_{k+1} = E e_k with E = I - G M^{-1} G'Q; along the right singular vectors of G (singular values s_i)
    E contracts by r2/(r2 + q s_i^2). Returns the worst case (largest singular value of E on the reachable
    errors: e[0] is never reachable and is left out; it is ~1 because G barely reaches the highest
    frequencies), the best case r2/(r2 + q s_max^2), and the rate over iterations 1..`iterations` for
    `reference` (geometric mean of ||e_{k+1}||/||e_k|| from e_0 = r - T_r r)."""
    from .ilc import NormOptimalILC

    N = reference.N
    no = NormOptimalILC.from_loop(N, params=params, controller=controller, injection=injection, Q=q, R1=r1, R2=r2)
    E = no.error_map()
    s_max = float(np.linalg.norm(no.G, 2))
    e = reference.r - lifted_tr(N, params=params, controller=controller, injection=injection) @ reference.r
    u, norms = np.zeros(N), [np.linalg.norm(e)]
    e0 = e
    for _ in range(iterations):
        u = no.update(u, e)
        e = e0 - no.G @ u
        norms.append(np.linalg.norm(e))
    return {"worst": float(np.linalg.norm(E[1:, 1:], 2)), "best": r2 / (r2 + q * s_max**2),
            "predicted_rate": measured_rate(np.array(norms), 1, iterations)}


def measured_rate(norms: np.ndarray, first: int = 1, last: int = 5) -> float:
    """Geometric mean of ||e_{k+1}|| / ||e_k|| over k = first .. last - 1 (iterations first..last)."""
    n = np.asarray(norms, dtype=float)[first : last + 1]
    return float(np.exp(np.mean(np.diff(np.log(n)))))
