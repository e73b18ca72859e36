"""The divergence guard: does a conventional ILC design converge on the friction-free loop? Cheap at any N.

One iteration maps u_k to u_{k+1} = M u_k + Q L e_0' with M = Q(I - L T_u) (paper eq. 2 on the lifted loop
x = T_r r + T_u u). The guard works on a *matrix-free* description of M (`IterationMap`): functions that apply
T_u, T_u', Q (symmetric, Q' = Q) and L, L' to a vector along the time axis, each O(N) for a state-space loop
and a filter Q. Vectors have shape (N,) for one joint or (N, n) for n joints (per-joint Q and L), flattened
in C order for the linear algebra.

**Deflation.** An input that is never updated (its row of M is the identity row and Q L puts nothing there)
is a structural eigenvalue 1 of M that does not grow: the input simply keeps its initial value. For the
conventional update with Q = 1 these are the last delta samples, where L = gamma q^delta is zero. Ordering
the inputs (learnable a, structural b), M = [[M_aa, M_ab], [0, I]]: the eigenvalues of M are those of M_aa
and delta ones, and u_a converges iff rho(M_aa) < 1. Every criterion below is taken on M_aa, applied as
M_aa x = P M P' x (P selects the learnable inputs). With Q != 1 no input is structural: Q spreads u + L e
over every sample, so the tail's inputs change too, and M has no structural unit eigenvalue (docs/convergence.md).

**Decision** (`decide`), cheapest and most robust first:

1. sigma_max(M_aa) < 1 (Lanczos on M_aa' M_aa, O(N) per step): the learnable
   inputs converge monotonically in the 2-norm. Sufficient. Singular values are well conditioned.
2. At most `DENSE_MAX` learnable inputs: the dense eigenvalues of M_aa, and of M_aa + E with a seeded random
   E of Frobenius norm `PERTURBATION` (so ||E||_2 <= 1e-12), because M_aa is far from normal and its
   eigenvalues are ill-conditioned. Both rho < 1: converges; both > 1: diverges; else inconclusive.
3. Above that: the frequency criterion of eq. 4, max_w |Q||1 - L T_u| < 1 (sufficient for long trials);
   else a growing mode: an Arnoldi Ritz pair (lambda, v) of M_aa with
   |lambda| > 1 + 1e-6 and residual ||M_aa v - lambda v|| <= 1e-8 |lambda| ||v|| (lambda is then an exact
   eigenvalue of a matrix within that residual of M_aa): diverges.

Anything else is "inconclusive": the caller warns and runs (the run stops itself at 10x its initial error).
Only "diverges" is refused. Every figure computed on the way is kept in the report, with the wall time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..errors import require
from .lifted import LoopModel, require_dense_size

Operator = Callable[[np.ndarray], np.ndarray]
Decision = Literal["converges", "inconclusive", "diverges"]

DENSE_MAX = 600  # learnable inputs up to which dense eigenvalues are taken (O(n^3): ~0.25 s at 400 here)
PERTURBATION = 1e-12  # Frobenius norm of the random perturbation that probes the eigenvalues' conditioning
SIGMA_TOL = 1e-12  # Lanczos: relative Ritz residual bound on sigma_max^2 for convergence
GROWTH_MARGIN = 1e-6  # |lambda| must exceed 1 by this for a growing mode
RESIDUAL_TOL = 1e-8  # relative residual of a growing mode's Ritz pair
N_FREQUENCIES = 2000  # grid of eq. 4 on (0, pi/T]
LANCZOS_STEPS = 150  # products with M'M at most (a bounded cost when the top of the spectrum clusters)
ARNOLDI_STEPS = 80  # products with M at most
# entries of the largest matrix-vector product issued: OpenBLAS runs products up to ~2^18 on one thread, and its
# threaded kernels stall when the cores are busy (measured with ARPACK's eigsh, whose products cannot be chunked:
# 471 products at N = 40,000 took 42 s threaded, 2.7 s on one thread; docs/convergence.md)
_GEMV_SIZE = 1 << 18
_SEED = 0


@dataclass(frozen=True)
class IterationMap:
    """M = Q(I - L T_u) on arrays of `shape` ((N,) or (N, n)), given by its factors' actions.

    Each operator maps an array of `shape`, optionally with one trailing batch axis (columns), to one of the
    same shape, acting along axis 0 (time). `frozen` (bool, `shape`) marks the inputs that are never updated
    (their row of M is the identity row); `frequency_criterion`, if given, returns (max_w |Q||1 - L T_u|,
    argmax [rad/s]) of eq. 4.
    """

    shape: tuple[int, ...]
    apply_tu: Operator
    apply_tu_t: Operator
    apply_q: Operator
    apply_l: Operator
    apply_l_t: Operator
    frozen: np.ndarray
    frozen_reason: str = ""
    frequency_criterion: Callable[[], tuple[float, float]] | None = None
    free: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        shape = tuple(int(s) for s in self.shape)
        require(len(shape) in (1, 2) and all(s >= 1 for s in shape),
                f"shape must be (N,) or (N, n) with N, n >= 1, got {self.shape!r}")
        frozen = np.asarray(self.frozen, dtype=bool)
        require(frozen.shape == shape, f"frozen must have shape {shape}, got {frozen.shape}")
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "frozen", frozen)
        object.__setattr__(self, "free", np.flatnonzero(~frozen.reshape(-1)))

    @property
    def size(self) -> int:
        """N n: all inputs."""
        return int(np.prod(self.shape))

    @property
    def learnable(self) -> int:
        """Inputs the criteria are taken on (all but the frozen ones)."""
        return int(self.free.size)

    def _embed(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        batch = x.shape[1:]
        full = np.zeros((self.size, *batch))
        full[self.free] = x
        return full.reshape(*self.shape, *batch)

    def _restrict(self, y: np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
        return y.reshape(self.size, *batch)[self.free]

    def full(self, u: np.ndarray) -> np.ndarray:
        """M u for u of `shape` (+ batch): Q(u - L T_u u), no deflation."""
        return self.apply_q(u - self.apply_l(self.apply_tu(u)))

    def apply(self, x: np.ndarray) -> np.ndarray:
        """M_aa x for x of shape (learnable,) or (learnable, k)."""
        x = np.asarray(x, dtype=float)
        return self._restrict(self.full(self._embed(x)), x.shape[1:])

    def apply_transpose(self, y: np.ndarray) -> np.ndarray:
        """M_aa' y = P (I - T_u' L') Q P' y."""
        y = np.asarray(y, dtype=float)
        w = self.apply_q(self._embed(y))
        return self._restrict(w - self.apply_tu_t(self.apply_l_t(w)), y.shape[1:])

    apply_t = apply_transpose  # former name, kept as an alias

    def dense(self) -> np.ndarray:
        """M_aa as a (learnable, learnable) matrix, column blocks through `apply` (O(N) each)."""
        n = self.learnable
        out = np.empty((n, n))
        step = 256
        for c in range(0, n, step):
            cols = np.zeros((n, min(step, n - c)))
            cols[np.arange(c, c + cols.shape[1]), np.arange(cols.shape[1])] = 1.0
            out[:, c:c + cols.shape[1]] = self.apply(cols)
        return out

    def structural_samples(self) -> list:
        """The frozen inputs: sample indices for one joint, [sample, joint] pairs for n joints."""
        idx = np.argwhere(self.frozen)
        return [int(i[0]) for i in idx] if len(self.shape) == 1 else [[int(a), int(b)] for a, b in idx]


def frequency_criterion(ilc, model: LoopModel, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(|Q|, |1 - L T_u|, |Q||1 - L T_u|) at w [rad/s] (eq. 4). Q = |H|^2 for forward-backward filtering."""
    Qm = ilc.q_response(w)
    Lw = ilc.gamma * np.exp(1j * w * model.T * ilc.delta)
    one_minus = np.abs(1 - Lw * model.frequency_response(w))
    return Qm, one_minus, Qm * one_minus


def conventional_map(ilc, model: LoopModel, N: int) -> IterationMap:
    """The `IterationMap` of a `ConventionalILC` on the loop `model` over N samples (one joint).

    T_u by the model's O(N) filter (T_u' = J T_u J); Q by the ILC's own forward-backward filter (Q = H'H, so
    Q' = Q); L = gamma q^delta by `ilc.l_apply` and L' = J L J (a shift is Toeplitz). Frozen: the last delta
    samples when Q = 1 (`cutoff=None`), none otherwise."""
    require(isinstance(N, (int, np.integer)) and N >= 1, f"N must be an integer >= 1, got {N!r}")
    ilc.check_length(N)
    frozen = np.zeros(N, dtype=bool)
    reason = ""
    if ilc.sos is None and ilc.delta > 0:
        frozen[N - ilc.delta:] = True
        reason = (f"L = gamma q^{ilc.delta} is zero on the last {ilc.delta} samples and Q = 1: their inputs are "
                  "never updated and stay at their initial values")

    def frequency() -> tuple[float, float]:
        w = np.linspace(np.pi / model.T / N_FREQUENCIES, np.pi / model.T, N_FREQUENCIES)
        crit = frequency_criterion(ilc, model, w)[2]
        return float(crit.max()), float(w[np.argmax(crit)])

    return IterationMap(
        shape=(int(N),), apply_tu=model.apply, apply_tu_t=model.apply_transpose, apply_q=ilc.q_filter,
        apply_l=ilc.l_apply, apply_l_t=lambda v: ilc.l_apply(np.asarray(v)[::-1])[::-1], frozen=frozen,
        frozen_reason=reason, frequency_criterion=frequency)


def _project(V: np.ndarray, w: np.ndarray) -> np.ndarray:
    """V w for V (k, n) in column chunks of at most `_GEMV_SIZE` entries (see `_GEMV_SIZE`)."""
    k, n = V.shape
    step = max(1, _GEMV_SIZE // max(k, 1))
    out = np.zeros(k, dtype=np.result_type(V, w))
    for c in range(0, n, step):
        out += V[:, c:c + step] @ w[c:c + step]
    return out


def _combine(V: np.ndarray, a: np.ndarray) -> np.ndarray:
    """V' a for V (k, n), in the same column chunks."""
    k, n = V.shape
    step = max(1, _GEMV_SIZE // max(k, 1))
    out = np.empty(n, dtype=np.result_type(V, a))
    for c in range(0, n, step):
        out[c:c + step] = a @ V[:, c:c + step]
    return out


def _orthogonalize(V: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """w minus its projection on the orthonormal rows of V, twice (classical Gram-Schmidt with reorthogonalization);
    returns (w', coefficients)."""
    h = _project(V, w)
    w = w - _combine(V, h)
    h2 = _project(V, w)
    return w - _combine(V, h2), h + h2


def _start(n: int) -> np.ndarray:
    v = np.random.default_rng(_SEED).standard_normal(n)
    return v / np.linalg.norm(v)


def sigma_max(op: IterationMap, *, tol: float = SIGMA_TOL, steps: int = LANCZOS_STEPS) -> tuple[float, bool]:
    """(sigma_max(M_aa), converged) by Lanczos on the symmetric M_aa' M_aa from a seeded start, with full
    reorthogonalization, at most `steps` products. Converged: the Ritz residual bound beta_j |s_j| of the
    largest Ritz value theta is <= tol theta (then theta is within that of an eigenvalue). Not converged: theta,
    a lower bound (Ritz values of a symmetric matrix never exceed its largest eigenvalue)."""
    from scipy.linalg import eigh_tridiagonal

    n = op.learnable
    if n == 0:
        return 0.0, True
    if n <= 64:
        return float(np.linalg.norm(op.dense(), 2)), True
    K = min(steps, n)
    V = np.zeros((K + 1, n))
    V[0] = _start(n)
    alpha, beta = [], []
    theta = 0.0
    for j in range(K):
        w = op.apply_transpose(op.apply(V[j]))
        w, h = _orthogonalize(V[: j + 1], w)
        alpha.append(float(h[j]))
        b = float(np.linalg.norm(w))
        vals, vecs = eigh_tridiagonal(np.array(alpha), np.array(beta), select="i", select_range=(j, j))
        theta = float(vals[0])
        if b * abs(vecs[-1, 0]) <= tol * max(theta, 1e-300) or b == 0.0:
            return float(np.sqrt(max(theta, 0.0))), True
        beta.append(b)
        V[j + 1] = w / b
    return float(np.sqrt(max(theta, 0.0))), False


def growing_mode(op: IterationMap, *, steps: int = ARNOLDI_STEPS) -> tuple[float, float, bool]:
    """(|lambda|, relative residual, found) of the largest-modulus Ritz pair of M_aa after at most `steps`
    Arnoldi steps from a seeded start (full reorthogonalization); found means its residual, recomputed with the
    operator, is <= RESIDUAL_TOL |lambda|."""
    n = op.learnable
    if n <= 64:
        lam = np.linalg.eigvals(op.dense()) if n else np.zeros(1)
        return float(np.max(np.abs(lam))), 0.0, True
    K = min(steps, n - 1)
    V = np.zeros((K + 1, n))
    V[0] = _start(n)
    H = np.zeros((K + 1, K))
    k = K
    for j in range(K):
        w, h = _orthogonalize(V[: j + 1], op.apply(V[j]))
        H[: j + 1, j] = h
        H[j + 1, j] = b = float(np.linalg.norm(w))
        if b == 0.0:  # an invariant subspace: its Ritz values are exact eigenvalues
            k = j + 1
            break
        V[j + 1] = w / b
    vals, vecs = np.linalg.eig(H[:k, :k])
    i = int(np.argmax(np.abs(vals)))
    lam = vals[i]
    v = _combine(V[:k].astype(complex), vecs[:, i])
    Mv = op.apply(v.real) + 1j * op.apply(v.imag)
    res = float(np.linalg.norm(Mv - lam * v) / (np.linalg.norm(v) * max(abs(lam), 1e-300)))
    return float(abs(lam)), res, res <= RESIDUAL_TOL


@dataclass(frozen=True)
class GuardReport:
    """The guard's verdict on one design: decision, the criterion that settled it, its value, the time taken,
    the structural (never-updated) samples and every figure computed on the way."""

    decision: Decision
    criterion: str
    value: float
    wall_time_s: float
    structural_samples: list
    structural_reason: str
    learnable_inputs: int
    inputs: int
    figures: dict[str, Any]
    message: str

    def as_dict(self, *, timing: bool = True) -> dict[str, Any]:
        """The report as JSON-ready data; `timing=False` leaves the wall time out (a machine fact), so that the
        rest is deterministic."""
        out = {"decision": self.decision, "criterion": self.criterion, "value": self.value,
               **({"wall_time_s": self.wall_time_s} if timing else {}),
               "structural_samples": list(self.structural_samples),
               "structural_count": len(self.structural_samples), "structural_reason": self.structural_reason,
               "learnable_inputs": self.learnable_inputs, "inputs": self.inputs, "figures": dict(self.figures),
               "message": self.message}
        return out


_MEANING = {
    "sigma_max": "sigma_max(M) < 1: monotone convergence in the 2-norm (sufficient)",
    "spectral_radius": "rho(M), dense, with rho(M + E), ||E||_F = 1e-12 (M is far from normal)",
    "frequency": "max_w |Q||1 - L T_u| (eq. 4; sufficient for long trials)",
    "growing_mode": "an Arnoldi eigenpair of M with |lambda| > 1 (a growing mode)",
}


def _short(samples: list) -> str:
    """A list of structural samples for a one-line message: in full up to 6, else its ends."""
    if len(samples) <= 6:
        return ", ".join(map(str, samples))
    return f"{', '.join(map(str, samples[:3]))}, ..., {', '.join(map(str, samples[-2:]))}"


def decide(op: IterationMap, *, dense_max: int = DENSE_MAX) -> GuardReport:
    """Converges / inconclusive / diverges for the learnable part of `op` (the rules in the module docstring)."""
    t0 = time.perf_counter()
    figures: dict[str, Any] = {}
    sigma, sigma_ok = sigma_max(op)
    figures["sigma_max"], figures["sigma_max_converged"] = sigma, sigma_ok
    decision: Decision = "inconclusive"
    criterion, value = "sigma_max", sigma
    if sigma_ok and sigma < 1:
        decision = "converges"
    elif op.learnable <= dense_max:
        M = op.dense()
        rho = float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0
        E = np.random.default_rng(_SEED).standard_normal(M.shape)
        E *= PERTURBATION / max(np.linalg.norm(E), 1e-300)
        rho_p = float(np.max(np.abs(np.linalg.eigvals(M + E)))) if M.size else 0.0
        figures["spectral_radius"], figures["spectral_radius_perturbed"] = rho, rho_p
        criterion, value = "spectral_radius", rho
        if max(rho, rho_p) < 1:
            decision = "converges"
        elif min(rho, rho_p) > 1:
            decision = "diverges"
    else:
        if op.frequency_criterion is not None:
            fmax, farg = op.frequency_criterion()
            figures["frequency_criterion_max"], figures["frequency_criterion_argmax"] = fmax, farg
            criterion, value = "frequency", fmax
            if fmax < 1:
                decision = "converges"
        if decision != "converges":
            lam, res, found = growing_mode(op)
            figures["growing_mode_modulus"], figures["growing_mode_residual"] = lam, res
            if found and lam > 1 + GROWTH_MARGIN:
                decision, criterion, value = "diverges", "growing_mode", lam
    wall = time.perf_counter() - t0
    structural = op.structural_samples()
    text = f"{decision}: {criterion} = {value:.6g} ({_MEANING[criterion]}) on {op.learnable} of {op.size} inputs"
    if structural:
        text += f"; {len(structural)} structural samples {_short(structural)}: {op.frozen_reason}"
    return GuardReport(decision, criterion, float(value), wall, structural, op.frozen_reason, op.learnable, op.size,
                       figures, text)


def guard_conventional(ilc, model: LoopModel, N: int, *, dense_max: int = DENSE_MAX) -> GuardReport:
    """`decide` for a `ConventionalILC` on the loop `model` over N samples."""
    return decide(conventional_map(ilc, model, N), dense_max=dense_max)


def norm_optimal_map(ilc, plant: LoopModel) -> IterationMap:
    """The `IterationMap` of a single-axis `mjilc.learning.ilc.NormOptimalILC` (eq. 15, scalar weights q, r1, r2, its
    lifted model G) learning on the friction-free loop `plant` (T_p: the learner's model, or with an actuator
    delay the delayed loop, docs/disturbances.md).

    With W = q G'G + (r1 + r2) I the update is u_{k+1} = W^{-1}((q G'G + r2 I) u_k + q G' e_k), and on the loop
    e_k = e_0' - T_p u_k, so the input iterates by

        M = I - W^{-1}(r1 I + q G'T_p)            (T_p = G: M = r2 W^{-1}, symmetric, eigenvalues
                                                   r2 / (r1 + r2 + q sigma_i(G)^2) <= 1).

    Matrix-free, O(N) per product: M u = ilc.update(u, -T_p u) (the learning-filter recursion itself, its
    Riccati passes); M' w = w - (r1 + q T_p'G) W^{-1} w with W^{-1} w = (w - ilc.update(0, G w)) / (r1 + r2)
    (r1 + r2 > 0; for r1 = r2 = 0, the deadbeat inverse, M' is the transpose of M formed column by column,
    N <= `mjilc.analysis.lifted` dense limit). In the `IterationMap` form Q(I - L T_u) this is Q = I, T_u = I and
    L = I - M. Frozen: with r1 = 0 the last sample (G's last column is zero: u[N-1] reaches no output, its
    change is -r1 u/(r1 + r2) = 0, the deflation of the module docstring). `frequency_criterion`: for long
    trials the stationary M(w) = (q|G|^2 + r2 - q conj(G) T_p) / (q|G|^2 + r1 + r2) on the grid of eq. 4."""
    require(getattr(ilc, "axes", None) is None, "norm_optimal_map is one axis: per axis use each of ilc.axes")
    N = int(ilc.N)
    q, r1, r2 = (float(ilc.Q), float(ilc.R1), float(ilc.R2))
    rho = r1 + r2

    def columns(f: Operator, v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return f(v) if v.ndim == 1 else np.column_stack([f(v[:, j]) for j in range(v.shape[1])]).reshape(v.shape)

    def step(u: np.ndarray) -> np.ndarray:  # M u
        return ilc.update(u, -plant.apply(u))

    def step_t_one(w: np.ndarray) -> np.ndarray:  # M' w
        if rho > 0:
            x = (w - ilc.update(np.zeros(N), ilc.apply_G(w))) / rho  # W^{-1} w
            return w - r1 * x - q * plant.apply_transpose(ilc.apply_G(x))
        if dense_t[0] is None:
            require_dense_size(N, "the deadbeat norm-optimal guard (r1 = r2 = 0)")
            dense_t[0] = np.column_stack([step(c) for c in np.eye(N)]).T
        return dense_t[0] @ w

    dense_t: list = [None]
    frozen = np.zeros(N, dtype=bool)
    reason = ""
    if r1 == 0 and rho > 0:
        frozen[N - 1] = True
        reason = ("norm-optimal with r1 = 0: the last input reaches no output (G's last column is zero), its change "
                  "-r1 u/(r1 + r2) is zero and it keeps its initial value")

    def frequency() -> tuple[float, float]:
        w = np.linspace(np.pi / plant.T / N_FREQUENCIES, np.pi / plant.T, N_FREQUENCIES)
        Gw = _frequency_response(ilc, plant.T, w)
        Pw = plant.frequency_response(w)
        mag = np.abs(q * np.abs(Gw) ** 2 + r2 - q * np.conj(Gw) * Pw) / np.maximum(q * np.abs(Gw) ** 2 + rho, 1e-300)
        return float(mag.max()), float(w[np.argmax(mag)])

    identity: Operator = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    return IterationMap(
        shape=(N,), apply_tu=identity, apply_tu_t=identity, apply_q=identity,
        apply_l=lambda v: np.asarray(v, dtype=float) - columns(step, v),
        apply_l_t=lambda v: np.asarray(v, dtype=float) - columns(step_t_one, v), frozen=frozen,
        frozen_reason=reason, frequency_criterion=frequency)


def _frequency_response(ilc, T: float, w: np.ndarray) -> np.ndarray:
    """G(e^{i w T}) of the norm-optimal learner's state-space model (dense G: from its first column)."""
    model = getattr(ilc, "_state_space_model", None)
    if model is not None:
        A, B, C = model
        return np.array([C @ np.linalg.solve(np.exp(1j * x * T) * np.eye(A.shape[0]) - A, B) for x in w])
    h = ilc.G[:, 0]
    return np.exp(-1j * np.outer(w * T, np.arange(h.size))) @ h


def _norm_optimal_matched(ilc, op: IterationMap) -> GuardReport:
    """The report on the learner's own model: M = r2 W^{-1} is symmetric, so its spectral radius is its 2-norm and
    its eigenvalues are r2 / (r1 + r2 + q s_i^2) for the singular values s_i of G's learnable columns (dense SVD,
    O(N^3), for at most `DENSE_MAX` inputs; well conditioned, no perturbation probe needed). < 1 when r1 > 0,
    and for r1 = 0 because G's learnable block G[1:, :N-1] is lower triangular with diagonal C B != 0."""
    t0 = time.perf_counter()
    q, r1, r2 = float(ilc.Q), float(ilc.R1), float(ilc.R2)
    s = np.linalg.svd(ilc.G[:, op.free], compute_uv=False)
    factors = r2 / (r1 + r2 + q * s**2)
    value = float(factors.max()) if factors.size else 0.0
    decision: Decision = "converges" if value < 1 else "inconclusive"
    structural = op.structural_samples()
    text = (f"{decision}: spectral_radius = {value:.10g} (M = r2 (q G'G + (r1 + r2) I)^-1 on the learner's model, "
            f"symmetric: monotone convergence of the input in the 2-norm and of ||e|| on the model) on "
            f"{op.learnable} of {op.size} inputs")
    if structural:
        text += f"; {len(structural)} structural samples {_short(structural)}: {op.frozen_reason}"
    return GuardReport(decision, "spectral_radius", value, time.perf_counter() - t0, structural, op.frozen_reason,
                       op.learnable, op.size, {"spectral_radius": value, "sigma_max": value, "symmetric": True,
                                               "sigma_min_G": float(s.min()) if s.size else 0.0}, text)


def guard_norm_optimal(ilc, plant: LoopModel, *, dense_max: int = DENSE_MAX) -> GuardReport:
    """`decide` for a single-axis `mjilc.learning.ilc.NormOptimalILC` (`norm_optimal_map`) on the loop `plant` (the
    learner's own model gives M = r2 W^{-1}, symmetric: its spectral radius in closed form up to `dense_max`
    inputs). Per axis (`NormOptimalILC.per_axis`) each of `ilc.axes` on its `ilc.models` entry, combined by
    `mjilc.learning.per_axis.per_axis_guard` (the runner's `check_convergence`)."""
    require(getattr(ilc, "axes", None) is None, "guard_norm_optimal is one axis: per axis take each of ilc.axes on "
                                                "its ilc.models entry and combine them (mjilc.learning.per_axis.per_axis_guard)")
    require(plant is not None, "guard_norm_optimal of one axis needs the loop it learns on (plant=, a LoopModel)")
    op = norm_optimal_map(ilc, plant)
    own = getattr(ilc, "_state_space_model", None)
    q, rho = float(ilc.Q), float(ilc.R1) + float(ilc.R2)
    matched = own is not None and all(np.array_equal(x, y) for x, y in zip(own, (plant.A, plant.B, plant.C)))
    if matched and rho > 0 and op.learnable <= dense_max:
        report = _norm_optimal_matched(ilc, op)
    else:
        report = decide(op, dense_max=dense_max)
    return GuardReport(report.decision, report.criterion, report.value, report.wall_time_s, report.structural_samples,
                       report.structural_reason, report.learnable_inputs, report.inputs,
                       {**report.figures, "law": "norm-optimal", "q": float(ilc.Q), "r1": float(ilc.R1),
                        "r2": float(ilc.R2)}, "norm-optimal: " + report.message)


__all__ = ["DENSE_MAX", "frequency_criterion", "GuardReport", "IterationMap", "conventional_map", "decide", "growing_mode",
           "guard_conventional", "guard_norm_optimal", "norm_optimal_map", "sigma_max"]
