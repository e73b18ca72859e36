"""ILC updates: conventional (paper eq. 2, 33) and norm-optimal (eq. 15).

Conventional:  u_{k+1} = Q(u_k + L e_k),  L = gamma q^delta,  Q a zero-phase Butterworth low-pass.
Norm-optimal:  u_{k+1} = argmin_u ||e_{k+1}||_Q^2 + ||u||_R1^2 + ||u - u_k||_R2^2  with e_{k+1} = e_k - G(u - u_k)
               = (G'QG + R1 + R2)^{-1} ((G'QG + R2) u_k + G'Q e_k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve, lstsq
from scipy.signal import butter, sosfilt

from .errors import finite, require
from .loop import signal
from .params import ControllerParams, JointParams


def _pair(u: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u = np.asarray(u, dtype=float)
    require(u.ndim == 1 and u.size >= 1, f"u_k must be a 1-D array, got shape {u.shape}")
    return signal("u_k", u, u.size), signal("e_k", e, u.size)


@dataclass(frozen=True)
class ConventionalILC:
    """u_{k+1} = Q(u_k + L e_k) (eq. 2) with L = gamma q^delta (eq. 33) and Q a zero-phase low-pass.

    L: (L e)(n) = gamma e(n + delta) for n + delta <= N - 1; the last delta samples get L e = 0 (no error is
    known beyond the trial). As a matrix, L = gamma times the delta-th superdiagonal shift.
    Q: a Butterworth low-pass of `order` and cut-off `cutoff` [rad/s] (digital, at sample time T) applied
    forward, then backward, each pass starting from a zero state (`sosfilt`, second-order sections). As a
    matrix Q = H' H with H the causal lower-triangular Toeplitz of the filter, so Q is symmetric, zero
    phase, and ||Q||_2 <= max|H|^2 = 1 (no padding: the padded `sosfiltfilt`/`filtfilt` is not H'H and has
    ||Q||_2 ~ 2, NOTES §4). Its frequency response is |H(e^{iwT})|^2. `cutoff=None` means Q = 1.
    Convergence (friction-free): rho(Q(I - L T_u)) < 1; eq. 4: |Q||1 - L T_u| < 1 for all w.
    """

    T: float = 0.01  # sample time [s]
    cutoff: float | None = 15.0  # Q's cut-off [rad/s]; None = no filter (Q = 1)
    order: int = 2  # Butterworth order
    gamma: float = 0.5  # learning gain (unit: [u]/[e]; 1 for reference injection)
    delta: int = 2  # lead [samples]
    sos: np.ndarray | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        T = finite("T", self.T, "s")
        require(T > 0, f"T must be > 0, got {T!r} s")
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "gamma", finite("gamma", self.gamma))
        require(
            isinstance(self.delta, int) and not isinstance(self.delta, bool) and self.delta >= 0,
            f"delta must be an integer >= 0 (samples of lead), got {self.delta!r}",
        )
        require(
            isinstance(self.order, int) and not isinstance(self.order, bool) and 1 <= self.order <= 12,
            f"order must be an integer in 1..12, got {self.order!r}",
        )
        if self.cutoff is not None:
            c = finite("cutoff", self.cutoff, "rad/s")
            nyquist = math.pi / T
            require(0 < c < nyquist, f"cutoff must be in (0, pi/T = {nyquist:.6g}) rad/s, got {c!r} rad/s; "
                                     "or None (\"none\" in the CLI and TOML) for Q = 1")
            object.__setattr__(self, "cutoff", c)
            object.__setattr__(self, "sos", butter(self.order, c / nyquist, output="sos"))

    def q_filter(self, x: np.ndarray) -> np.ndarray:
        """Q x along axis 0: forward then backward pass of the Butterworth filter, zero initial states."""
        x = np.asarray(x, dtype=float)
        if self.sos is None:
            return x.copy()
        y = sosfilt(self.sos, x, axis=0)
        return sosfilt(self.sos, y[::-1], axis=0)[::-1]

    def l_apply(self, e: np.ndarray) -> np.ndarray:
        """L e: gamma e(n + delta), zero for the last delta samples (along axis 0)."""
        e = np.asarray(e, dtype=float)
        out = np.zeros_like(e)
        d = self.delta
        out[: e.shape[0] - d] = self.gamma * e[d:]
        return out

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray:
        """u_{k+1} = Q(u_k + L e_k) for arrays of shape (N,)."""
        u, e = _pair(u_k, e_k)
        require(self.delta < u.size, f"delta = {self.delta} must be < N = {u.size} samples")
        return self.q_filter(u + self.l_apply(e))

    def q_matrix(self, N: int) -> np.ndarray:
        """Q as an N x N matrix, exactly as `update` applies it (H'H)."""
        return self.q_filter(np.eye(N))

    def l_matrix(self, N: int) -> np.ndarray:
        """L as an N x N matrix: gamma on the delta-th superdiagonal."""
        return self.l_apply(np.eye(N))

    def q_response(self, w: np.ndarray) -> np.ndarray:
        """|Q(e^{iwT})| = |H(e^{iwT})|^2 at w [rad/s] (1 for Q = 1)."""
        w = np.asarray(w, dtype=float)
        if self.sos is None:
            return np.ones_like(w)
        from scipy.signal import sosfreqz

        _, H = sosfreqz(self.sos, worN=w * self.T)
        return np.abs(H) ** 2

    def describe(self) -> dict:
        return {"kind": "conventional", "T": self.T, "cutoff": self.cutoff, "order": self.order,
                "gamma": self.gamma, "delta": self.delta}


def _weight(name: str, W, N: int) -> np.ndarray | float:
    """A weight as a float (times identity) or an (N, N) symmetric PSD matrix."""
    if np.ndim(W) == 0:
        w = finite(name, W)
        require(w >= 0, f"{name} must be >= 0, got {w!r}")
        return w
    W = np.asarray(W, dtype=float)
    require(W.shape == (N, N), f"{name} must be a scalar or an ({N}, {N}) matrix, got shape {W.shape}")
    require(bool(np.all(np.isfinite(W))), f"{name} has non-finite entries")
    require(np.allclose(W, W.T, rtol=1e-12, atol=1e-14), f"{name} must be symmetric")
    return W


class NormOptimalILC:
    """Norm-optimal ILC (eq. 15) on a lifted model G (N x N) of the map from the ILC input to the output.

    u_{k+1} = (G'QG + R1 + R2)^{-1} ((G'QG + R2) u_k + G'Q e_k); Q, R1, R2 each a scalar (times identity) or
    an (N, N) matrix. R1 = 0 means no forgetting; R2 > 0 slows learning and gives monotone decrease of
    ||e||_Q on the model. The normal matrix is factored once (Cholesky); if it is singular (R1 = R2 = 0 with a
    strictly proper G: the last input reaches no output) the minimum-norm least-squares solution is used.
    On the model e_{k+1} = (I - G M^{-1} G'Q) e_k - G M^{-1} R1 u_k with M the normal matrix.
    """

    def __init__(self, G: np.ndarray, Q=1.0, R1=0.0, R2=0.0) -> None:
        G = np.asarray(G, dtype=float)
        require(G.ndim == 2 and G.shape[0] == G.shape[1] and G.shape[0] >= 1,
                f"G must be a square (N, N) matrix, got shape {G.shape}")
        require(bool(np.all(np.isfinite(G))), "G has non-finite entries")
        N = G.shape[0]
        self.G, self.N = G, N
        self.Q, self.R1, self.R2 = _weight("Q", Q, N), _weight("R1", R1, N), _weight("R2", R2, N)
        GtQ = G.T * self.Q if np.ndim(self.Q) == 0 else G.T @ self.Q
        self._GtQ = GtQ
        self._GtQG_R2 = GtQ @ G + self._as_matrix(self.R2)
        M = self._GtQG_R2 + self._as_matrix(self.R1)
        self._M = M
        try:
            self._chol = cho_factor(M, lower=True)
            self._chol_ok = bool(np.all(np.isfinite(self._chol[0]))) and np.min(np.abs(np.diag(self._chol[0]))) > \
                1e-7 * math.sqrt(np.max(np.abs(np.diag(M))))
        except np.linalg.LinAlgError:
            self._chol_ok = False

    def _as_matrix(self, W) -> np.ndarray:
        return W * np.eye(self.N) if np.ndim(W) == 0 else W

    @classmethod
    def from_loop(cls, N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
                  injection: str = "reference", Q=1.0, R1=0.0, R2=0.0) -> "NormOptimalILC":
        """G = lifted T_u of the friction-free PD + FF loop with the learner's model `params`."""
        from .analysis import lifted_tu

        return cls(lifted_tu(N, params=params, controller=controller, injection=injection), Q=Q, R1=R1, R2=R2)

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray:
        """u_{k+1} for arrays of shape (N,)."""
        u, e = _pair(u_k, e_k)
        require(u.size == self.N, f"u_k must have shape ({self.N},) to match G, got ({u.size},)")
        rhs = self._GtQG_R2 @ u + self._GtQ @ e
        if self._chol_ok:
            return cho_solve(self._chol, rhs)
        return lstsq(self._M, rhs, cond=1e-12)[0]

    def error_map(self) -> np.ndarray:
        """The model's error transition I - G M^{-1} G'Q (for R1 = 0: e_{k+1} = this @ e_k)."""
        X = cho_solve(self._chol, self._GtQ) if self._chol_ok else lstsq(self._M, self._GtQ, cond=1e-12)[0]
        return np.eye(self.N) - self.G @ X

    def describe(self) -> dict:
        def w(W):
            return W if np.ndim(W) == 0 else "matrix"

        return {"kind": "norm-optimal", "N": self.N, "Q": w(self.Q), "R1": w(self.R1), "R2": w(self.R2)}
