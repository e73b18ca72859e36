"""ILC updates: conventional (paper eq. 2, 33) and norm-optimal (eq. 15).

Conventional:  u_{k+1} = Q(u_k + L e_k),  L = gamma q^delta,  Q a zero-phase Butterworth low-pass.
Norm-optimal:  u_{k+1} = argmin_u ||e_{k+1}||_Q^2 + ||u||_R1^2 + ||u - u_k||_R2^2  with e_{k+1} = e_k - G(u - u_k)

               = (G'QG + R1 + R2)^{-1} ((G'QG + R2) u_k + G'Q e_k),
               solved densely (any weights) or, for G the lifted operator of a state-space model and scalar
               weights, by a finite-horizon Riccati recursion in O(N) (`NormOptimalILC.from_loop`, the default);
               per axis of an arm, each joint on its own model (`NormOptimalILC.per_axis`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from typing import Literal

import numpy as np
from scipy.linalg import cho_factor, cho_solve, lstsq
from scipy.signal import butter, sosfilt

from ..errors import ConfigError, finite, require
from ..analysis.lifted import DENSE_MAX_N, lifted_matrix, loop_model, markov_parameters
from ..analysis.lifted import require_dense_size as _require_dense_size
from ..analysis.lifted import state_space as _state_space
from ..control.loop import signal
from ..control.feedback import ControllerParams
from ..model.joint import JointParams

__all__ = ["ConventionalILC", "DENSE_MAX_N", "NormOptimalILC", "SOLVERS", "Solver", "lifted_matrix", "loop_model",
           "markov_parameters"]


def _pair(u: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u_k, e_k) as float arrays of one shape, (N,) or (N, n) (one column per joint)."""
    u = np.asarray(u, dtype=float)
    require(u.ndim in (1, 2) and u.size >= 1, f"u_k must have shape (N,) or (N, n_joints), got shape {u.shape}")
    n = 1 if u.ndim == 1 else u.shape[1]
    return signal("u_k", u, u.shape[0], n), signal("e_k", e, u.shape[0], n)


@dataclass(frozen=True)
class ConventionalILC:
    """u_{k+1} = Q(u_k + L e_k) (eq. 2) with L = gamma q^delta (eq. 33) and Q a zero-phase low-pass.

    L: (L e)(n) = gamma e(n + delta) for n + delta <= N - 1; the last delta samples get L e = 0 (no error is
    known beyond the trial). As a matrix, L = gamma times the delta-th superdiagonal shift.
    Q: a Butterworth low-pass of `order` and cut-off `cutoff` [rad/s] (digital, at sample time T) applied
    forward, then backward, each pass starting from a zero state (`sosfilt`, second-order sections). As a
    matrix Q = H' H with H the causal lower-triangular Toeplitz of the filter, so Q is symmetric, zero
    phase, and ||Q||_2 <= max|H|^2 = 1 (no padding: the padded `sosfiltfilt`/`filtfilt` is not H'H and has
    ||Q||_2 ~ 2, docs/lifted-model.md). Its frequency response is |H(e^{iwT})|^2. `cutoff=None` means Q = 1.
    Convergence (friction-free): rho(Q(I - L T_u)) < 1; eq. 4: |Q||1 - L T_u| < 1 for all w.

    Parameters
    ----------
    T : float, default 0.01
        Sample time [s], > 0.
    cutoff : float or None, default 15.0
        Q's cut-off [rad/s], 0 < cutoff < pi/T; None means no filter (Q = 1).
    order : int, default 2
        The Butterworth order, 1..12.
    gamma : float, default 0.5
        The learning gain, in [u]/[e] (1 for reference injection, [N m/rad] for torque injection).
    delta : int, default 2
        The lead [samples], >= 0 (and < N, `check_length`).

    Raises
    ------
    mjilc.ConfigError
        If T <= 0, the cut-off is not in (0, pi/T), the order is not an integer in 1..12, gamma is not finite or
        delta is not an integer >= 0.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import ConventionalILC
    >>> ilc = ConventionalILC(T=0.01, cutoff=None, gamma=0.5, delta=2)  # Q = 1: u_{k+1} = u_k + 0.5 e_k(n + 2)
    >>> ilc.update(np.zeros(5), np.arange(5.0))
    array([1. , 1.5, 2. , 0. , 0. ])
    >>> ConventionalILC(T=0.01).update(np.zeros(50), np.ones(50)).shape  # with the 15 rad/s low-pass
    (50,)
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
        for key, value in self.check_options(cutoff=self.cutoff, order=self.order, gamma=self.gamma, delta=self.delta,
                                             T=T).items():
            object.__setattr__(self, key, value)
        if self.cutoff is not None:
            object.__setattr__(self, "sos", butter(self.order, self.cutoff / (math.pi / T), output="sos"))

    @staticmethod
    def check_options(*, cutoff: float | None = 15.0, order: int = 2, gamma: float = 0.5, delta: int = 2,
                      T: float | None = None) -> dict:
        """The options checked (`ConfigError` naming the first bad one) and normalised, without building the
        filter: what `__post_init__` checks, so an approach can check its options before the loop's sample time
        is known (T = None: the cut-off is then checked against Nyquist, pi/T, when the update is built)."""
        gamma = finite("gamma", gamma)
        require(isinstance(delta, int) and not isinstance(delta, bool) and delta >= 0,
                f"delta must be an integer >= 0 (samples of lead), got {delta!r}")
        require(isinstance(order, int) and not isinstance(order, bool) and 1 <= order <= 12,
                f"order must be an integer in 1..12, got {order!r}")
        if cutoff is not None:
            cutoff = finite("cutoff", cutoff, "rad/s")
            if T is None:
                require(cutoff > 0, f"cutoff = {cutoff!r} rad/s must be > 0 (and below the Nyquist frequency pi/T); "
                                    "or None (\"none\" in the CLI and TOML) for Q = 1")
            else:
                nyquist = math.pi / T
                require(0 < cutoff < nyquist, f"cutoff = {cutoff!r} rad/s must be below the Nyquist frequency pi/T = "
                                              f"{nyquist:.6g} rad/s and > 0; or None (\"none\" in the CLI and TOML) "
                                              "for Q = 1")
        return {"cutoff": cutoff, "order": order, "gamma": gamma, "delta": delta}

    def check_length(self, N: int) -> None:
        """`ConfigError` unless delta < N: L needs an error delta samples ahead inside the trial (the one check of
        delta against the trial length; the config layer prefixes the key)."""
        require(self.delta < N, f"delta = {self.delta} must be < N = {N} samples of the reference")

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
        """u_{k+1} = Q(u_k + L e_k) for arrays of shape (N,), or (N, n): Q and L act on each joint's column."""
        u, e = _pair(u_k, e_k)
        self.check_length(u.shape[0])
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
        """JSON-able: {"kind": "conventional", T [s], cutoff [rad/s], order, gamma, delta [samples]}."""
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


Solver = Literal["auto", "dense", "riccati"]
SOLVERS: tuple[Solver, ...] = ("auto", "dense", "riccati")


_GEMM_SIZE = 1 << 18  # m k n of the largest matrix product `_BlockLTI` issues: OpenBLAS runs up to 2^18 on one thread


class _BlockLTI:
    """M steps of a fixed linear system at once: x[m+1] = F x[m] + G v[m], y[m] = H x[m] + D v[m].

    The steps are cut into blocks of b samples. Within a block y = O x_start + T v_block, with O the stacked
    H F^m and T the lower block-Toeplitz matrix of the Markov parameters D, H G, H F G, ..., and the next block
    starts at x_end = F^b x_start + S v_block. All blocks' T v and S v are two matrix products (BLAS); only
    the M/b block-start states are a Python recursion. Cost O(M b) flops and O(M/b) Python steps; the result
    is the plain recursion's up to rounding (no diagonalisation or transfer function is involved, so
    defective or clustered eigenvalues are harmless).
    """

    def __init__(self, F: np.ndarray, Gin: np.ndarray, H: np.ndarray, D: np.ndarray, block: int) -> None:
        n, p = Gin.shape
        q = H.shape[0]
        b = int(block)
        powers = np.empty((b + 1, n, n))
        powers[0] = np.eye(n)
        for j in range(b):
            powers[j + 1] = F @ powers[j]
        # entries below 1e-200 of the largest are exact zeros gone through rounding (e.g. powers of a nilpotent
        # part, as for the deadbeat R1 = R2 = 0 gain); left in they decay into subnormal numbers, on which
        # every floating-point operation is ~100 times slower
        powers[np.abs(powers) < 1e-200 * np.max(np.abs(powers))] = 0.0
        self.n, self.p, self.q, self.b = n, p, q, b
        self.powers = powers
        self.FG = powers[:b] @ Gin  # (b, n, p): F^j G
        self.O = np.einsum("qn,mnk->mqk", H, powers[:b]).reshape(b * q, n)  # rows H F^m
        h = np.empty((b, q, p))  # the block's Markov parameters: h[0] = D, h[j] = H F^{j-1} G
        h[0] = D
        h[1:] = np.einsum("qn,jnp->jqp", H, self.FG[: b - 1])
        lag = np.arange(b)[:, None] - np.arange(b)[None, :]  # m - j
        T = np.where((lag >= 0)[:, :, None, None], h[np.clip(lag, 0, None)], 0.0)  # (m, j, q, p)
        self.T = np.ascontiguousarray(T.transpose(0, 2, 1, 3).reshape(b * q, b * p).T)  # stored transposed
        self.S = np.ascontiguousarray(self.FG[::-1].transpose(1, 0, 2).reshape(n, b * p).T)  # F^{b-1-j} G, transposed
        self.OT = np.ascontiguousarray(self.O.T)
        self.chunk = max(1, _GEMM_SIZE // (b * p * b * q))

    def run(self, v: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Outputs y (M, q) and the final state x[M] for inputs v (M, p) from the initial state x0 (n,)."""
        M = v.shape[0]
        if M == 0:
            return np.zeros((0, self.q)), np.array(x0, dtype=float)
        b, p = self.b, self.p
        nb = -(-M // b)
        V = np.zeros((nb * b, p))
        V[:M] = v
        V = V.reshape(nb, b * p)
        # zero-state responses of all blocks (nb, b q) and their contributions to the next block's start
        # state (nb, n); in chunks of `chunk` blocks, so that each product (m k n <= _GEMM_SIZE) is small enough for
        # OpenBLAS to run it on one thread (its threaded kernels stall when the cores are busy)
        Y = np.empty((nb, b * self.q))
        S = np.empty((nb, self.n))
        step = self.chunk
        for c in range(0, nb, step):
            np.matmul(V[c:c + step], self.T, out=Y[c:c + step])
            np.matmul(V[c:c + step], self.S, out=S[c:c + step])
        X = np.empty((nb, self.n))
        x = np.array(x0, dtype=float)
        F_b = self.powers[b]
        for i in range(nb):
            X[i] = x
            x = F_b @ x + S[i]
        for c in range(0, nb, self.chunk):
            Y[c:c + self.chunk] += X[c:c + self.chunk] @ self.OT  # free responses from each block's start state
        r = M - (nb - 1) * b  # samples in the last block
        if r < b:  # x above is the padded block's end; the state after its r real samples:
            x = self.powers[r] @ X[-1] + np.einsum("jnp,jp->n", self.FG[r - 1::-1], V[-1].reshape(b, p)[:r])
        return Y.reshape(nb * b, self.q)[:M], x


class _RiccatiSolver:
    """The structured norm-optimal update for scalar weights (maths in `NormOptimalILC`, solver "riccati")."""

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, N: int, q: float, r1: float, r2: float, *,
                 stationary: bool = True, block: int = 64) -> None:
        n = A.shape[0]
        rho = r1 + r2
        self.A, self.B, self.C, self.N = A, B, C, N
        self.q, self.r1, self.rho = q, r1, rho
        self.zero = q == 0.0 and rho == 0.0  # M = 0: every u is optimal; the minimum-norm one is u = 0
        if rho == 0.0 and q > 0 and N >= 2:
            cb = float(C @ B)
            require(abs(cb) > 1e-10 * float(np.linalg.norm(C) * np.linalg.norm(B)),
                    f"with R1 = R2 = 0 the riccati solver needs C B != 0 (G's first subdiagonal), got C B = "
                    f"{cb!r}; use solver='dense' or R1 + R2 > 0")
        qCC = q * np.outer(C, C)
        P = np.zeros((n, n))
        K_rev, g_rev, Acl_rev = [], [], []
        eps = np.finfo(float).eps
        self.n0, self.K_inf, self.g_inf, self.Acl_inf = 0, None, None, None
        for i in range(N - 1, -1, -1):
            PB = P @ B
            d = rho + float(B @ PB)
            if i == N - 1 or d == 0.0:
                # P_N = 0: the last input reaches no output, K = 0; with rho = 0 it is undetermined (d = 0 also
                # for q = 0) and `update` picks u_{k+1}[N-1] = 0, the minimum-norm choice.
                g, K = (1.0 / rho if rho > 0 else 0.0), np.zeros(n)
            else:
                require(math.isfinite(d) and d > 0, f"the Riccati recursion broke down at n = {i}: d = {d!r}")
                g = 1.0 / d
                K = g * (PB @ A)
            Acl = A - np.outer(B, K)
            Pn = qCC + Acl.T @ P @ Acl + rho * np.outer(K, K)
            Pn = 0.5 * (Pn + Pn.T)
            if stationary and i < N - 1 and float(np.max(np.abs(Pn - P))) <= 16 * eps * float(np.max(np.abs(Pn))):
                # P_i = P_{i+1} to rounding: every earlier gain equals K_i (the recursion is deterministic)
                self.n0, self.K_inf, self.g_inf, self.Acl_inf = i + 1, K, g, Acl
                break
            K_rev.append(K)
            g_rev.append(g)
            Acl_rev.append(Acl)
            P = Pn
        self.P_last = P
        self.tail_K = np.array(K_rev[::-1]).reshape(-1, n)  # samples n0 .. N-1
        self.tail_g = np.array(g_rev[::-1])
        self.tail_Acl = np.array(Acl_rev[::-1]).reshape(-1, n, n)
        self.tail_AclT = np.ascontiguousarray(self.tail_Acl.transpose(0, 2, 1))
        if rho == 0.0 and q > 0 and N >= 2:
            # with R1 = R2 = 0 the gain is the deadbeat inverse and A - B K has the model's zeros as eigenvalues:
            # a zero outside the unit circle makes the exact inverse grow like |zero|^N (no bounded solution)
            Acl = self.Acl_inf if self.n0 > 0 else self.tail_Acl[0]
            radius = float(max(abs(np.linalg.eigvals(Acl))))
            require(radius <= 1 + 1e-9,
                    f"R1 = R2 = 0 on a non-minimum-phase model: the exact inverse grows like {radius:.6g}^N "
                    "(a zero outside the unit circle); use R1 + R2 > 0 (or solver='dense', whose pseudo-inverse "
                    "truncates it)")
        self._back = self._fwd = None
        if self.n0 > 0:
            b = max(1, min(block, self.n0))
            K, Acl = self.K_inf, self.Acl_inf
            # backward pass in reversed time m = n0-1-n: x[m] = s_{n0-m}, x[m+1] = A_inf' x[m] + q C' e[n]
            # (+ r1 K' u[n]); output w[n] = B' s_{n+1} = B' x[m]
            gin = np.column_stack((q * C, r1 * K)) if r1 > 0 else (q * C)[:, None]
            self._back = _BlockLTI(Acl.T, gin, B[None, :], np.zeros((1, gin.shape[1])), b)
            # forward pass: z[n+1] = A_inf z[n] + B k[n], Delta[n] = -K z[n] + k[n]
            self._fwd = _BlockLTI(Acl, B[:, None], -K[None, :], np.ones((1, 1)), b)

    @property
    def tail_length(self) -> int:
        return self.N - self.n0

    def update(self, u: np.ndarray, e: np.ndarray) -> np.ndarray:
        N, n0, q, r1, B = self.N, self.n0, self.q, self.r1, self.B
        if self.zero:
            return np.zeros(N)
        # backward pass: s_N = 0, s_n = A_n' s_{n+1} + q C' e[n] + r1 K_n' u[n]; w[n] = B' s_{n+1}
        w = np.empty(N)
        Kt, AclT = self.tail_K, self.tail_AclT
        f = q * np.outer(e[n0:], self.C)
        if r1 > 0:
            f += r1 * u[n0:, None] * Kt
        s = np.zeros(B.size)
        for j in range(N - n0 - 1, -1, -1):
            w[n0 + j] = B @ s
            s = AclT[j] @ s + f[j]
        if n0 > 0:
            v = np.column_stack((e[n0 - 1::-1], u[n0 - 1::-1])) if r1 > 0 else e[n0 - 1::-1, None]
            y, _ = self._back.run(v, s)
            w[:n0] = y[::-1, 0]
        # feed-forward part of the optimal input: k[n] = g_n (B' s_{n+1} - r1 u[n])
        k = w - r1 * u if r1 > 0 else w
        g = np.empty(N)
        g[:n0] = self.g_inf if n0 > 0 else 0.0
        g[n0:] = self.tail_g
        k *= g
        # forward pass: z[0] = 0, Delta[n] = -K_n z[n] + k[n], z[n+1] = A_n z[n] + B k[n]
        delta = np.empty(N)
        z = np.zeros(B.size)
        if n0 > 0:
            y, z = self._fwd.run(k[:n0, None], z)
            delta[:n0] = y[:, 0]
        kt = k[n0:]
        Acl = self.tail_Acl
        for j in range(N - n0):
            delta[n0 + j] = kt[j] - Kt[j] @ z
            z = Acl[j] @ z + B * kt[j]
        if self.rho == 0.0:
            delta[N - 1] = -u[N - 1]  # undetermined input: the minimum-norm u_{k+1}[N-1] = 0
        return u + delta


class NormOptimalILC:
    """Norm-optimal ILC (eq. 15) on a lifted model G (N x N) of the map from the ILC input to the output.

    u_{k+1} = argmin_u q||e_k - G(u - u_k)||^2 + r1||u||^2 + r2||u - u_k||^2
            = (G'QG + R1 + R2)^{-1} ((G'QG + R2) u_k + G'Q e_k).

    R1 = 0 means no forgetting; R2 > 0 slows learning and gives monotone decrease of ||e||_Q on the model.
    On the model e_{k+1} = (I - G M^{-1} G'Q) e_k - G M^{-1} R1 u_k with M = G'QG + R1 + R2 the normal matrix.

    Two solvers give the same update (to rounding, ~1e-12 relative):

    **dense** (`NormOptimalILC(G, Q, R1, R2)`, any G, Q, R1, R2 scalars or (N, N) matrices): M is factored
    once (Cholesky, O(N^3) time, N^2 memory); if it is singular (R1 = R2 = 0 with a strictly proper G: the
    last input reaches no output) the minimum-norm least-squares solution is used, through a pseudo-inverse
    computed once (for scalar weights that of the stacked square-root problem, conditioned like G rather than
    like M = G'QG).

    **riccati** (`from_loop` / `from_state_space`, scalar weights q, r1, r2, G the lifted operator of a
    state-space model z[n+1] = A z[n] + B v[n], y[n] = C z[n], z[0] = 0, so G[i, j] = C A^{i-j-1} B for
    i > j and 0 otherwise). With Delta = u - u_k the update minimises

        J = sum_{n=1}^{N-1} q (e_k[n] - C z[n])^2 + sum_{n=0}^{N-1} [r1 (u_k[n] + Delta[n])^2 + r2 Delta[n]^2],
        z[n+1] = A z[n] + B Delta[n], z[0] = 0            (e_k[0] is unreachable and drops out),

    a finite-horizon LQ tracking problem. With rho = r1 + r2 and the cost to go V_n(z) = z'P_n z - 2 s_n'z::

        backward Riccati (data-free, in the constructor), P_N = 0, n = N-1 ... 0:
            d_n = rho + B'P_{n+1}B,   K_n = B'P_{n+1}A / d_n,   A_n = A - B K_n,
            P_n = q C'C + A_n' P_{n+1} A_n + rho K_n'K_n
        per update, backward (affine term), s_N = 0:
            s_n = A_n' s_{n+1} + q C' e_k[n] + r1 K_n' u_k[n]
        and forward, z[0] = 0:
            Delta[n] = -K_n z[n] + (B's_{n+1} - r1 u_k[n]) / d_n,   z[n+1] = A_n z[n] + B Delta[n];
        u_{k+1} = u_k + Delta.

    The last sample: P_N = 0 gives K_{N-1} = 0 and Delta[N-1] = -r1 u_k[N-1] / rho; for rho = 0 it reaches no
    output and is undetermined, and u_{k+1}[N-1] = 0 is chosen (the dense minimum-norm solution; then
    d_n >= q (CB)^2 for n < N-1, so C B != 0 is required, and the gain is the deadbeat inverse, whose closed
    loop A - B K has the model's zeros as eigenvalues, so a minimum-phase model is required: "auto" falls back
    to dense otherwise). Long horizons: P_n converges to the stationary
    solution away from the end (geometrically, at the rate of the optimal closed loop squared). Once
    P_n = P_{n+1} to rounding (16 eps relative) the recursion stops; the samples before that use the
    stationary gain, and their two passes run as a fixed linear system in blocks of matrix products
    (`_BlockLTI`) instead of a Python loop; the tail near the end (`tail_length` samples) runs step by step.
    Cost: construction O(tail) Python steps, update O(N) with O(N/64 + tail) Python steps; memory O(N).
    `G` is then formed lazily on first access (and refused above N = DENSE_MAX_N, 2 GiB), as is the dense
    factorisation behind `error_map`; `apply_G(v)` computes G v in O(N) for any N.

    Parameters
    ----------
    G : numpy.ndarray
        The lifted model, a finite square (N, N) matrix from the ILC input (units [u]) to the output [rad].
    Q : float or numpy.ndarray, default 1.0
        The error weight q, a scalar (times identity) >= 0 or a symmetric (N, N) matrix [1/rad^2].
    R1 : float or numpy.ndarray, default 0.0
        The input weight r1 (forgetting), likewise [1/[u]^2].
    R2 : float or numpy.ndarray, default 0.0
        The input-change weight r2 (learning speed), likewise [1/[u]^2].

    Raises
    ------
    mjilc.ConfigError
        If G is not a finite square matrix, or a weight is negative, not finite, not symmetric or of the wrong
        shape; `update` raises it for u_k, e_k of the wrong shape.

    Examples
    --------
    With G = g I the update is closed form, u_{k+1} = u_k + q g e_k / (q g^2 + r2) for R1 = 0:

    >>> import numpy as np
    >>> from mjilc import NormOptimalILC
    >>> NormOptimalILC(0.5 * np.eye(3)).update(np.zeros(3), np.ones(3))  # r2 = 0: the inverse, e / g
    array([2., 2., 2.])
    >>> NormOptimalILC(0.5 * np.eye(3), R2=0.25).update(np.zeros(3), np.ones(3))  # 0.5 / (0.25 + 0.25)
    array([1., 1., 1.])

    The paper's PD loop (`from_loop`, N = 50 samples): the riccati and the dense solvers agree to rounding.

    >>> riccati = NormOptimalILC.from_loop(50, R2=10.0)
    >>> dense = NormOptimalILC.from_loop(50, R2=10.0, solver="dense")
    >>> riccati.solver, dense.solver
    ('riccati', 'dense')
    >>> e = np.sin(np.arange(50) / 8.0)
    >>> # to ~1e-12 relative (above) of |u| < 1 here; measured 1.2e-16
    >>> bool(np.abs(riccati.update(np.zeros(50), e) - dense.update(np.zeros(50), e)).max() < 1e-12)
    True
    """

    def __init__(self, G: np.ndarray, Q=1.0, R1=0.0, R2=0.0) -> None:
        G = np.asarray(G, dtype=float)
        require(G.ndim == 2 and G.shape[0] == G.shape[1] and G.shape[0] >= 1,
                f"G must be a square (N, N) matrix, got shape {G.shape}")
        require(bool(np.all(np.isfinite(G))), "G has non-finite entries")
        N = G.shape[0]
        self._G, self.N = G, N
        self.Q, self.R1, self.R2 = _weight("Q", Q, N), _weight("R1", R1, N), _weight("R2", R2, N)
        self.solver = "dense"
        self._state_space_model: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._riccati: _RiccatiSolver | None = None
        self.axes: list[NormOptimalILC] | None = None
        self.models: list | None = None
        self._factor()

    @classmethod
    def per_axis(cls, models, N: int, *, Q: float = 1.0, R1: float = 0.0, R2: float = 0.0,
                 solver: str = "auto") -> "NormOptimalILC":
        """Norm-optimal ILC per axis: joint j's column of u (N, n) is updated on joint j's own model
        `models[j]` (anything with state-space A, B, C, e.g. `mjilc.analysis.lifted.axis_loop_model`), the scalar
        weights the same for all joints; `axes[j]` is joint j's single-axis update (`from_state_space`)."""
        self = cls.__new__(cls)
        self._init_per_axis(models, N, Q=Q, R1=R1, R2=R2, solver=solver)
        return self

    def _init_per_axis(self, models, N: int, *, Q, R1, R2, solver: str) -> None:
        models = list(models)
        require(len(models) >= 1, "norm-optimal ILC per axis needs one loop model per joint")
        for name, W in (("Q", Q), ("R1", R1), ("R2", R2)):
            require(np.ndim(W) == 0, f"{name} must be a scalar for norm-optimal ILC per axis, got an array")
        self.axes = [NormOptimalILC.from_state_space(m.A, m.B, m.C, N, Q=Q, R1=R1, R2=R2, solver=solver)
                     for m in models]
        self.models = models
        self.N, self.Q, self.R1, self.R2 = int(N), Q, R1, R2
        self.solver = [a.solver for a in self.axes]
        self._G, self._state_space_model, self._riccati = None, None, None

    def _factor(self) -> None:
        G = self.G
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
        self._scalar = all(np.ndim(W) == 0 for W in (self.Q, self.R1, self.R2))
        if not self._chol_ok:
            # minimum-norm least squares through a pseudo-inverse (singular values below 1e-12 of the largest
            # dropped, as lstsq(cond=1e-12)), computed once. For scalar weights it is that of the stacked
            # square-root problem || [sqrt(q) G; sqrt(r1) I; sqrt(r2) I] u - [sqrt(q)(G u_k + e_k); 0;
            # sqrt(r2) u_k] || (zero-weight rows left out): conditioned like G, not like M = G'QG (its square)
            if self._scalar:
                rows = [math.sqrt(self.Q) * G] + [math.sqrt(r) * np.eye(self.N) for r in (self.R1, self.R2) if r > 0]
                X = np.vstack(rows)
            else:
                X = M
            U, sv, Vt = np.linalg.svd(X, full_matrices=False)
            keep = sv > 1e-12 * sv[0] if sv.size and sv[0] > 0 else np.zeros(sv.size, dtype=bool)
            self._pinv = (Vt[keep].T / sv[keep], U[:, keep].T)

    def _as_matrix(self, W) -> np.ndarray:
        return W * np.eye(self.N) if np.ndim(W) == 0 else W

    @property
    def G(self) -> np.ndarray:
        """The lifted model (N x N). With the riccati solver it is formed on first access (N <= DENSE_MAX_N).
        Per axis, each joint has its own: `axes[j].G`."""
        require(self.axes is None, "a per-axis norm-optimal ILC has one G per joint: use axes[j].G")
        if self._G is None:
            self._G = lifted_matrix(*self._state_space_model, self.N)
        return self._G

    @classmethod
    def from_state_space(cls, A, B, C, N: int, *, Q=1.0, R1=0.0, R2=0.0, solver: str = "auto",
                         stationary: bool = True) -> "NormOptimalILC":
        """The update for G = the lifted operator of z[n+1] = A z[n] + B u[n], y[n] = C z[n], z[0] = 0.

        solver: "riccati" (scalar weights; O(N), G never formed), "dense" (forms G; any weights) or "auto"
        (riccati when Q, R1, R2 are scalars and the problem suits it, else dense). `stationary=False` keeps
        the time-varying Riccati gains over the whole horizon (a reference for tests; slower)."""
        require(solver in SOLVERS, f"solver must be one of {SOLVERS}, got {solver!r}")
        require(isinstance(N, (int, np.integer)) and not isinstance(N, bool) and N >= 1,
                f"N must be an integer >= 1, got {N!r}")
        N = int(N)
        A, B, C = _state_space(A, B, C)
        scalar = all(np.ndim(W) == 0 for W in (Q, R1, R2))
        if solver == "riccati":
            require(scalar, "solver='riccati' needs scalar Q, R1, R2 (times identity); use solver='dense' for matrices")
        if solver == "dense" or not scalar:
            return cls(lifted_matrix(A, B, C, N), Q=Q, R1=R1, R2=R2)
        q, r1, r2 = (_weight(name, W, N) for name, W in (("Q", Q), ("R1", R1), ("R2", R2)))
        try:
            riccati = _RiccatiSolver(A, B, C, N, q, r1, r2, stationary=stationary)
        except ConfigError:
            if solver == "riccati" or N > DENSE_MAX_N:
                raise
            return cls(lifted_matrix(A, B, C, N), Q=Q, R1=R1, R2=R2)  # auto: e.g. R1 = R2 = 0 with C B = 0
        self = cls.__new__(cls)
        self._G, self.N, self.Q, self.R1, self.R2 = None, N, q, r1, r2
        self.axes = self.models = None
        self.solver = "riccati"
        self._state_space_model = (A, B, C)
        self._riccati = riccati
        return self

    @classmethod
    def from_loop(cls, N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
                  injection: str = "reference", Q=1.0, R1=0.0, R2=0.0, solver: str = "auto") -> "NormOptimalILC":
        """G = lifted T_u of the friction-free PD + FF loop (`mjilc.analysis.lifted.loop_model`) with the learner's
        model `params`. solver as in `from_state_space`: "auto" (default) is riccati for scalar weights, so
        the N x N matrix is never built."""
        m = loop_model(params, controller, injection)
        return cls.from_state_space(m.A, m.B, m.C, N, Q=Q, R1=R1, R2=R2, solver=solver)

    @property
    def riccati_tail_length(self) -> int | None:
        """The Riccati solver's tail: the samples near the end whose gains are not yet the stationary gain (they
        run step by step; see the class docstring), None when the update is the dense solve."""
        return None if self._riccati is None else self._riccati.tail_length

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray:
        """u_{k+1} for arrays of shape (N,); for (N, n) each joint's column is updated on this same model, or,
        per axis (`per_axis`), on joint j's own model (then (N, n) with n = len(axes) is required)."""
        u, e = _pair(u_k, e_k)
        if self.axes is not None:
            require(u.ndim == 2 and u.shape[1] == len(self.axes),
                    f"u_k must have shape (N, {len(self.axes)}) (one column per joint), got {u.shape}")
            return np.column_stack([ilc.update(u[:, j], e[:, j]) for j, ilc in enumerate(self.axes)])
        if u.ndim == 2:
            return np.column_stack([self.update(u[:, j], e[:, j]) for j in range(u.shape[1])])
        require(u.size == self.N, f"u_k must have shape ({self.N},) to match G, got ({u.size},)")
        if self._riccati is not None:
            return self._riccati.update(u, e)
        rhs = self._GtQG_R2 @ u + self._GtQ @ e
        if self._chol_ok:
            return cho_solve(self._chol, rhs)
        if self._scalar:
            target = [math.sqrt(self.Q) * (self._G @ u + e)]
            if self.R1 > 0:
                target.append(np.zeros(self.N))
            if self.R2 > 0:
                target.append(math.sqrt(self.R2) * u)
            rhs = np.concatenate(target)
        V_s, Ut = self._pinv
        return V_s @ (Ut @ rhs)

    def apply_G(self, v: np.ndarray) -> np.ndarray:
        """G v for v of shape (N,): a matrix product (dense), or the model simulated in O(N) (riccati); per
        axis, v of shape (N, n) and joint j's column through joint j's G."""
        if self.axes is not None:
            v = np.asarray(v, dtype=float)
            n = len(self.axes)
            require(v.shape == (self.N, n), f"v must have shape ({self.N}, {n}) (one column per joint), got {v.shape}")
            return np.column_stack([a.apply_G(v[:, j]) for j, a in enumerate(self.axes)])
        v = signal("v", v, self.N)
        if self._state_space_model is None:
            return self._G @ v
        A, B, C = self._state_space_model
        sim = _BlockLTI(A, B[:, None], C[None, :], np.zeros((1, 1)), min(64, self.N))
        return sim.run(v[:, None], np.zeros(B.size))[0][:, 0]

    def error_map(self) -> np.ndarray:
        """The model's error transition I - G M^{-1} G'Q (for R1 = 0: e_{k+1} = this @ e_k); dense, N x N.
        Per axis: `axes[j].error_map()`."""
        require(self.axes is None, "a per-axis norm-optimal ILC has one error map per joint: use axes[j].error_map()")
        if not hasattr(self, "_M"):
            _require_dense_size(self.N, "error_map()")
            self._factor()
        X = cho_solve(self._chol, self._GtQ) if self._chol_ok else lstsq(self._M, self._GtQ, cond=1e-12)[0]
        return np.eye(self.N) - self.G @ X

    def describe(self) -> dict:
        """JSON-able: the kind, N, the weights (a scalar or "matrix") and the solver."""
        def w(W):
            return W if np.ndim(W) == 0 else "matrix"

        if self.axes is not None:
            return {"kind": "norm-optimal per axis", "N": self.N, "Q": self.Q, "R1": self.R1, "R2": self.R2,
                    "solver": list(self.solver)}
        return {"kind": "norm-optimal", "N": self.N, "Q": w(self.Q), "R1": w(self.R1), "R2": w(self.R2),
                "solver": self.solver}
