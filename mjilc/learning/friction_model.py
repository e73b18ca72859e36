"""Friction models as linear regressions, the model-correction estimator, and a velocity estimator.

A friction model is a linear regression in velocity v [rad/s] (paper eq. 7-10):
tau_F(v) = phi(v)' theta, phi(v) = (mu_1(v), ..., mu_n(v))'. Stacking N samples gives the regressor
matrix Phi (eq. 17, shape (N, n)) and the torque vector Phi theta [N m]. The model-correction step of the
two-step ILC (eq. 19-23) re-estimates theta from the friction torque Y measured in one trial; the regressors
are evaluated at a velocity estimated off-line from the noisy position (`estimate_velocity`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline
from scipy.linalg import cho_factor, cho_solve, eigvalsh, lstsq
from scipy.signal import savgol_filter

from ..errors import ConfigError, finite, require


def velocity_samples(v: ArrayLike) -> np.ndarray:
    """`v` as a finite 1-D float array, or ConfigError."""
    v = np.asarray(v, dtype=float)
    require(v.ndim == 1, f"v must be a 1-D array of velocities [rad/s], got shape {v.shape}; pass v.ravel()")
    require(bool(np.all(np.isfinite(v))), "v must be finite [rad/s]; remove NaN/inf samples")
    return v


class Basis(Protocol):
    """Regressor functions mu_1..mu_n of velocity (eq. 10)."""

    @property
    def n(self) -> int: ...

    def regressors(self, v: ArrayLike) -> np.ndarray: ...

    def describe(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class CoulombBasis:
    """Symmetric Coulomb friction (eq. 11-12): phi(v) = sign(v), theta = f_c [N m]; sign(0) = 0."""

    n: ClassVar[int] = 1

    def regressors(self, v: ArrayLike) -> np.ndarray:
        """Phi of shape (len(v), 1) for velocities `v` [rad/s]."""
        return np.sign(velocity_samples(v))[:, None]

    def describe(self) -> dict[str, Any]:
        return {"kind": "coulomb"}


@dataclass(frozen=True)
class CoulombViscousBasis:
    """Coulomb and viscous friction: phi(v) = (sign(v), v), theta = (f_c [N m], f_v [N m s/rad])."""

    n: ClassVar[int] = 2

    def regressors(self, v: ArrayLike) -> np.ndarray:
        """Phi of shape (len(v), 2) for velocities `v` [rad/s]."""
        v = velocity_samples(v)
        return np.column_stack([np.sign(v), v])

    def describe(self) -> dict[str, Any]:
        return {"kind": "coulomb_viscous"}


@dataclass(frozen=True)
class AsymmetricCoulombBasis:
    """Direction-dependent Coulomb friction: phi(v) = ([v > 0], -[v < 0]), theta = (f_c+, f_c-) [N m].

    The torque is f_c+ for v > 0, -f_c- for v < 0 and 0 at v = 0; f_c+ = f_c- recovers `CoulombBasis`.
    """

    n: ClassVar[int] = 2

    def regressors(self, v: ArrayLike) -> np.ndarray:
        """Phi of shape (len(v), 2) for velocities `v` [rad/s]."""
        v = velocity_samples(v)
        return np.column_stack([(v > 0).astype(float), -(v < 0).astype(float)])

    def describe(self) -> dict[str, Any]:
        return {"kind": "asymmetric_coulomb"}


@dataclass(frozen=True)
class BSplineBasis:
    """Clamped B-splines of `degree` k on strictly increasing `breakpoints` b_0 < ... < b_m [rad/s] (eq. 7).

    Knots are (b_0 repeated k times, b_0, ..., b_m, b_m repeated k times), giving n = m + k functions
    (len(breakpoints) + degree - 1). They are non-negative, function i is supported on [t_i, t_{i+k+1}],
    and they sum to 1 on [b_0, b_m]; the last is 1 at v = b_m. Velocities outside [b_0, b_m] are clamped to
    the nearer end (constant extrapolation), so the fitted curve is flat beyond the fitted range.
    """

    breakpoints: tuple[float, ...]
    degree: int = 3
    smoothing: float = 1.0  # weight of the penalty on poorly supported coefficients (`smoothness_penalty`)

    def __post_init__(self) -> None:
        _smoothing(self.smoothing)
        b = np.asarray(self.breakpoints, dtype=float)
        require(b.ndim == 1 and b.size >= 2, f"breakpoints must be a 1-D sequence of >= 2 velocities [rad/s], "
                f"got shape {b.shape}; e.g. symmetric_breakpoints(2.0)")
        require(bool(np.all(np.isfinite(b))), f"breakpoints must be finite [rad/s], got {b.tolist()}")
        require(bool(np.all(np.diff(b) > 0)), f"breakpoints must be strictly increasing, got {b.tolist()}; "
                "sort them and drop duplicates")
        k = self.degree
        require(isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 0,
                f"degree must be an integer >= 0, got {k!r}; use 3 for cubic splines")
        object.__setattr__(self, "breakpoints", tuple(b.tolist()))
        object.__setattr__(self, "degree", int(k))
        object.__setattr__(self, "smoothing", float(self.smoothing))

    @property
    def n(self) -> int:
        """Number of B-splines, len(breakpoints) + degree - 1."""
        return len(self.breakpoints) + self.degree - 1

    @property
    def knots(self) -> np.ndarray:
        """Clamped knot vector t of length len(breakpoints) + 2 degree."""
        b, k = self.breakpoints, self.degree
        return np.array([b[0]] * k + list(b) + [b[-1]] * k)

    def regressors(self, v: ArrayLike) -> np.ndarray:
        """Phi of shape (len(v), n): B-spline values at `v` [rad/s], clamped to [b_0, b_m]."""
        v = np.clip(velocity_samples(v), self.breakpoints[0], self.breakpoints[-1])
        if v.size == 0:
            return np.zeros((0, self.n))
        return BSpline.design_matrix(v, self.knots, self.degree).toarray()

    @property
    def peaks(self) -> np.ndarray:
        """(n,) the largest value of each B-spline over [b_0, b_m] (1 for the two end functions), evaluated on 64
        points per knot interval plus the breakpoints (exact to ~1e-3 of the peak for cubic splines)."""
        b = np.asarray(self.breakpoints)
        v = np.concatenate([np.linspace(lo, hi, 65)[:-1] for lo, hi in zip(b[:-1], b[1:])] + [b[-1:]])
        return self.regressors(v).max(axis=0)

    def branches(self) -> tuple[range, ...]:
        """The runs of coefficients whose neighbours are neighbouring B-splines: all n of them."""
        return (range(self.n),)

    def describe(self) -> dict[str, Any]:
        out = {"kind": "bspline", "degree": self.degree, "breakpoints": list(self.breakpoints)}
        if self.smoothing != 1.0:
            out["smoothing"] = self.smoothing
        return out


@dataclass(frozen=True)
class SignedBSplineBasis:
    """B-splines in the speed |v|, switched by the direction of motion: a friction curve with its jump at v = 0.

    A smooth spline over velocity cannot step at v = 0, and operational data near a reversal are
    inconsistent (the joint sticks while the smoothed velocity estimate passes through zero), so a plain
    `BSplineBasis` fits the Coulomb step badly. This basis builds the step in: with B_i the clamped
    B-splines of `degree` on increasing speed breakpoints s_0 < ... < s_m (s_0 >= 0) [rad/s],

        symmetric:  mu_i(v) = sign(v) B_i(|v|)                          (n = m + degree functions)
        otherwise:  mu_i(v) = [v > 0] B_i(v),  mu_{n+i}(v) = -[v < 0] B_i(-v)   (2n functions)

    so the torque is odd (symmetric) or has independent branches for the two directions (asymmetric Coulomb,
    direction-dependent Stribeck). Speeds below s_0 and above s_m are clamped: the curve is flat from 0+ to
    s_0 and beyond s_m. The torque is 0 at v = 0. Coulomb friction f_c sign(v) is theta = f_c (all ones
    times f_c, the partition of unity), Stribeck's eq. 6 is a smooth curve in |v| times sign(v).
    """

    breakpoints: tuple[float, ...]
    degree: int = 3
    symmetric: bool = True
    smoothing: float = 1.0  # weight of the penalty on poorly supported coefficients (`smoothness_penalty`)

    def __post_init__(self) -> None:
        spline = BSplineBasis(self.breakpoints, self.degree, self.smoothing)
        require(spline.breakpoints[0] >= 0, f"breakpoints are speeds |v| and must be >= 0 [rad/s], got "
                f"{list(spline.breakpoints)}; e.g. speed_breakpoints(1.6)")
        require(isinstance(self.symmetric, (bool, np.bool_)), f"symmetric must be True or False, got {self.symmetric!r}")
        object.__setattr__(self, "breakpoints", spline.breakpoints)
        object.__setattr__(self, "degree", spline.degree)
        object.__setattr__(self, "smoothing", spline.smoothing)
        object.__setattr__(self, "_spline", spline)

    @property
    def n(self) -> int:
        m = self._spline.n  # type: ignore[attr-defined]
        return m if self.symmetric else 2 * m

    def regressors(self, v: ArrayLike) -> np.ndarray:
        """Phi of shape (len(v), n) at velocities `v` [rad/s]."""
        v = velocity_samples(v)
        B = self._spline.regressors(np.abs(v))  # type: ignore[attr-defined]
        if self.symmetric:
            return np.sign(v)[:, None] * B
        return np.hstack([(v > 0)[:, None] * B, -1.0 * (v < 0)[:, None] * B])

    @property
    def peaks(self) -> np.ndarray:
        """(n,) the largest |mu_i| of each function (`BSplineBasis.peaks` of the speed splines, per branch)."""
        p = self._spline.peaks  # type: ignore[attr-defined]
        return p if self.symmetric else np.concatenate([p, p])

    def branches(self) -> tuple[range, ...]:
        """The runs of neighbouring coefficients: one, or one per direction (never differenced across v = 0)."""
        m = self._spline.n  # type: ignore[attr-defined]
        return (range(m),) if self.symmetric else (range(m), range(m, 2 * m))

    def describe(self) -> dict[str, Any]:
        out = {"kind": "signed_bspline", "degree": self.degree, "breakpoints": list(self.breakpoints),
               "symmetric": bool(self.symmetric)}
        if self.smoothing != 1.0:
            out["smoothing"] = self.smoothing
        return out


def speed_breakpoints(v_max: float = 1.6, n: int = 4, *, v_min: float = 0.1) -> np.ndarray:
    """Geometrically spaced speed breakpoints v_min ... v_max [rad/s] for `SignedBSplineBasis`:
    s_j = v_min (v_max/v_min)^(j/(n-1)), dense at low speed where friction changes fastest (Stribeck).

    The last breakpoint should not exceed the largest speed seen in learning (the paper reference peaks at
    pi/2 ~ 1.57 rad/s): splines beyond the data are undetermined. Defaults: 0.1, 0.25, 0.63, 1.6 rad/s.
    """
    v_max = finite("v_max", v_max, "rad/s")
    v_min = finite("v_min", v_min, "rad/s")
    require(0 < v_min < v_max, f"speed breakpoints need 0 < v_min < v_max, got v_min={v_min!r}, v_max={v_max!r} rad/s")
    require(isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 2,
            f"n must be an integer >= 2, got {n!r}")
    return v_min * (v_max / v_min) ** (np.arange(int(n)) / (int(n) - 1))


def symmetric_breakpoints(v_max: float = 2.0, n: int = 11, *, concentration: float = 5.5) -> np.ndarray:
    """Breakpoints on [-v_max, v_max] [rad/s], symmetric, containing 0, dense near the Coulomb step at v = 0.

    b_j = v_max sinh(c u_j) / sinh(c) with u_j = -1 + 2j/(n-1), j = 0..n-1, and c = `concentration` > 0
    (c -> 0 gives a uniform grid). The local spacing grows like cosh(c u) away from 0, where it is about
    v_max (2c/(n-1)) / sinh(c). A smooth spline cannot step at 0; it rises over the innermost intervals and
    rings a little beyond them, so the defaults (v_max = 2 rad/s covers the paper's 1.57 rad/s peak speed;
    n = 11, c = 5.5) put breakpoints at 0, +-0.022, +-0.073, +-0.22, +-0.67, +-2 rad/s.

    Parameters
    ----------
    v_max : half-width of the range [rad/s]; > 0.
    n : number of breakpoints; odd, >= 3.
    concentration : c > 0; larger crowds the breakpoints nearer 0.

    Returns
    -------
    (n,) strictly increasing, antisymmetric breakpoints [rad/s] with b[n // 2] = 0.
    """
    v_max = finite("v_max", v_max, "rad/s")
    c = finite("concentration", concentration)
    require(v_max > 0, f"v_max must be > 0, got {v_max!r} rad/s; use about 1.25x the peak speed")
    require(isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 3 and n % 2 == 1,
            f"n must be an odd integer >= 3 so that 0 is a breakpoint, got {n!r}")
    require(c > 0, f"concentration must be > 0, got {c!r}; small values give a nearly uniform grid")
    u = np.linspace(-1.0, 1.0, int(n))
    b = v_max * np.sinh(c * u) / np.sinh(c)
    b[int(n) // 2] = 0.0
    return 0.5 * (b - b[::-1])  # exactly antisymmetric


def _smoothing(value: Any) -> float:
    value = finite("smoothing", value)
    require(value >= 0, f"smoothing must be >= 0, got {value!r}; 0 turns the penalty off, 1 is the default")
    return value


SUPPORT = 0.25  # a coefficient is supported when the data reach a quarter of its function's peak (`supported`)


def supported(basis: Basis, Phi: ArrayLike) -> np.ndarray:
    """(n,) bool: which coefficients of a B-spline `basis` the data of the regressors `Phi` (N, n) determine.

    Coefficient i is supported when some sample has |mu_i(v_n)| >= SUPPORT x the function's peak (`basis.peaks`).
    A velocity signal is continuous, so it visits every velocity between its extremes: a function is unsupported
    only where the data end before it rises, beyond the fastest motion of the trial. 0.25: on the paper's
    reference (peak 1.571 rad/s) the +-2 rad/s spline's end functions reach 0.31 of their peak and the
    0.1-1.6 rad/s speed spline's last 0.91, so those fits are unchanged; on the PUMA 560's joint 2 (peak
    0.63 rad/s) the last two speed functions reach 0.15 and 0, and their coefficients were ill-determined
    (+-65,000 N m at the velocity edges, docs/recordings.md)."""
    Phi = np.abs(np.asarray(Phi, dtype=float))
    require(Phi.ndim == 2 and Phi.shape[1] == basis.n, f"Phi must have shape (N, {basis.n}), got {Phi.shape}")
    reach = Phi.max(axis=0) if Phi.shape[0] else np.zeros(basis.n)
    return reach >= SUPPORT * np.asarray(basis.peaks)  # type: ignore[attr-defined]


def smoothness_penalty(basis: Basis, Phi: ArrayLike, *, V: float = 1.0) -> np.ndarray | None:
    """The smoothness penalty of a B-spline fit, an (n, n) weight added to eq. 19's W1; None when there is none.

    W_s = lambda sum_r d_r d_r', over the first differences d_r' theta = theta_i - theta_{i-1} of neighbouring
    coefficients (within a branch of `basis.branches()`) of which at least one is not `supported`, with
    lambda = basis.smoothing x V trace(Phi' Phi) / n (the data's weight of an average coefficient, so the penalty
    scales with the trial like `FrictionLearner.W2_scale`). An unsupported coefficient is then held at its
    supported neighbour's value: B-splines sum to 1, so the learned curve is flat (held) beyond the data instead
    of ringing. None (the estimate's arithmetic unchanged) when every coefficient is supported, when
    `basis.smoothing` is 0, or for bases without `branches` (the Coulomb and viscous laws extrapolate by their law).
    """
    if not hasattr(basis, "branches") or not getattr(basis, "smoothing", 0.0):
        return None
    Phi = np.asarray(Phi, dtype=float)
    ok = supported(basis, Phi)
    if ok.all():
        return None
    n = basis.n
    rows = []
    for branch in basis.branches():  # type: ignore[attr-defined]
        for i, j in zip(branch[:-1], branch[1:]):
            if not (ok[i] and ok[j]):
                d = np.zeros(n)
                d[i], d[j] = -1.0, 1.0
                rows.append(d)
    if not rows:
        return None
    D = np.array(rows)
    lam = basis.smoothing * V * float(np.einsum("ij,ij->", Phi, Phi)) / n  # type: ignore[attr-defined]
    return lam * (D.T @ D)


def penalised(W1: Any, basis: Basis, Phi: ArrayLike, *, V: float = 1.0) -> Any:
    """W1 with the `smoothness_penalty` of `basis` at regressors `Phi` added, or W1 itself (the same object) when
    there is none, so fits whose data support every coefficient are computed exactly as before."""
    W = smoothness_penalty(basis, Phi, V=V)
    if W is None:
        return W1
    n = W.shape[0]
    return _weight("W1", W1, n) + W


@dataclass(frozen=True, eq=False)
class FrictionModel:
    """Friction torque tau_F(v) = phi(v)' theta [N m] (eq. 8) with `theta` of shape (basis.n,)."""

    basis: Basis
    theta: np.ndarray

    def __post_init__(self) -> None:
        theta = np.array(self.theta, dtype=float)
        require(theta.shape == (self.basis.n,), f"theta must have shape ({self.basis.n},) for "
                f"{type(self.basis).__name__}, got {theta.shape}")
        require(bool(np.all(np.isfinite(theta))), f"theta must be finite, got {theta.tolist()}")
        theta.setflags(write=False)
        object.__setattr__(self, "theta", theta)

    def torque(self, v: ArrayLike) -> np.ndarray:
        """Friction torque [N m] at velocities `v` [rad/s], shape (len(v),)."""
        return self.basis.regressors(v) @ self.theta

    def describe(self) -> dict[str, Any]:
        return {"basis": self.basis.describe(), "theta": self.theta.tolist()}


def _array(name: str, value: ArrayLike, shape: tuple[int, ...], what: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    require(a.shape == shape, f"{name} must have shape {shape} ({what}), got {a.shape}")
    require(bool(np.all(np.isfinite(a))), f"{name} must be finite; remove NaN/inf entries")
    return a


def _weight(name: str, W: ArrayLike, size: int, *, diagonal: bool = False) -> np.ndarray:
    """Weight as a (size, size) PSD matrix from a scalar (times I), a length-size diagonal, or a matrix.

    With `diagonal=True` a scalar or vector weight is returned as its (size,) diagonal instead, so that V of
    a long trial (N samples) never becomes an N x N matrix."""
    w = np.asarray(W, dtype=float)
    require(w.shape in ((), (size,), (size, size)),
            f"{name} must be a scalar, shape ({size},) or ({size}, {size}), got {w.shape}")
    require(bool(np.all(np.isfinite(w))), f"{name} must be finite; remove NaN/inf entries")
    if w.ndim < 2:
        if not np.all(w >= 0):
            raise ConfigError(f"{name} must be >= 0 (a weight), got min {w.min()!r}")
        d = np.broadcast_to(w, (size,))
        return np.array(d) if diagonal else np.diag(d)
    scale = max(float(np.abs(w).max()), np.finfo(float).tiny)
    require(np.allclose(w, w.T, rtol=0, atol=1e-12 * scale), f"{name} must be symmetric; use (W + W.T)/2")
    require(size == 0 or eigvalsh(w)[0] >= -1e-12 * scale, f"{name} must be positive semi-definite")
    return w


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Solve A X = B for symmetric PSD A: Cholesky, or minimum-norm least squares if A is singular."""
    n = A.shape[0]
    eig = eigvalsh(A) if n else np.zeros(1)
    cutoff = max(n, 1) * np.finfo(float).eps
    if eig[0] > cutoff * eig[-1]:
        return cho_solve(cho_factor(A), B)
    return lstsq(A, B, cond=cutoff)[0]


def _normal_terms(Phi: ArrayLike, Y: ArrayLike, theta_prev: ArrayLike, V: ArrayLike, W1: ArrayLike,
                  W2: ArrayLike) -> tuple[np.ndarray, ...]:
    Phi = np.asarray(Phi, dtype=float)
    require(Phi.ndim == 2, f"Phi must be a 2-D (N, n) regressor matrix, got shape {Phi.shape}")
    N, n = Phi.shape
    Phi = _array("Phi", Phi, (N, n), "N samples x n regressors")
    Y = _array("Y", Y, (N,), "one friction torque per row of Phi")
    theta_prev = _array("theta_prev", theta_prev, (n,), "one value per column of Phi")
    Vw = _weight("V", V, N, diagonal=True)
    PtV = Phi.T * Vw if Vw.ndim == 1 else Phi.T @ Vw
    return Phi, Y, theta_prev, PtV, PtV @ Phi, _weight("W1", W1, n), _weight("W2", W2, n)


def estimate(Phi: ArrayLike, Y: ArrayLike, theta_prev: ArrayLike, *, V: ArrayLike = 1.0, W1: ArrayLike = 0.0,
             W2: ArrayLike = 0.0) -> np.ndarray:
    """Model-correction step (paper eq. 19).

    theta_k = argmin_theta ||Y - Phi theta||_V^2 + ||theta||_W1^2 + ||theta - theta_prev||_W2^2,
    solved as (Phi' V Phi + W1 + W2) theta = Phi' V Y + W2 theta_prev by Cholesky (never an inverse).

    Parameters
    ----------
    Phi : (N, n) regressors at the trial's velocities (eq. 17).
    Y : (N,) friction torque measured in the trial [N m] (eq. 16).
    theta_prev : (n,) previous estimate theta_{k-1}.
    V : scalar (times I_N), (N,) diagonal or (N, N) symmetric PSD weight on the fit.
    W1, W2 : scalar (times I_n), (n,) diagonal or (n, n) symmetric PSD weights on theta and on its change.

    Returns
    -------
    (n,) theta_k. If the normal matrix is singular (e.g. a B-spline with no sample in its support and
    W1 = W2 = 0) the minimum-norm least-squares solution of the normal equations is returned, so such a
    coefficient is 0 (and stays at theta_prev when W2 > 0, W1 = 0, since the matrix is then regular).
    """
    _, Y, theta_prev, PtV, G, W1, W2 = _normal_terms(Phi, Y, theta_prev, V, W1, W2)
    return _solve(G + W1 + W2, PtV @ Y + W2 @ theta_prev)


def update_matrices(Phi: ArrayLike, *, V: ArrayLike = 1.0, W1: ArrayLike = 0.0,
                    W2: ArrayLike = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Q_k (n, n) and L_k (n, N) of eq. 21-22, computed with solves.

    Q_k = (Phi' V Phi + W1 + W2)^-1 (W2 + Phi' V Phi),  L_k = (W2 + Phi' V Phi)^-1 Phi' V.
    Q_k = I when W1 = 0 (no forgetting); L_k needs W2 + Phi' V Phi regular (else minimum-norm solve).
    """
    Phi = np.asarray(Phi, dtype=float)
    require(Phi.ndim == 2, f"Phi must be a 2-D (N, n) regressor matrix, got shape {Phi.shape}")
    N, n = Phi.shape
    _, _, _, PtV, G, W1, W2 = _normal_terms(Phi, np.zeros(N), np.zeros(n), V, W1, W2)
    return _solve(G + W1 + W2, W2 + G), _solve(W2 + G, PtV)


def estimate_update(Phi: ArrayLike, Y: ArrayLike, theta_prev: ArrayLike, *, V: ArrayLike = 1.0,
                    W1: ArrayLike = 0.0, W2: ArrayLike = 0.0) -> np.ndarray:
    """Eq. 19 in the update form of eq. 20-23: theta_k = Q_k (theta_prev + L_k E_k), E_k = Y - Phi theta_prev.

    Equal to `estimate` whenever W2 + Phi' V Phi is regular; arguments as in `estimate`.
    """
    Q, L = update_matrices(Phi, V=V, W1=W1, W2=W2)
    Phi = np.asarray(Phi, dtype=float)
    theta_prev = _array("theta_prev", theta_prev, (Phi.shape[1],), "one value per column of Phi")
    E = _array("Y", Y, (Phi.shape[0],), "one friction torque per row of Phi") - Phi @ theta_prev
    return Q @ (theta_prev + L @ E)


def estimate_velocity(y: ArrayLike, T: float, *, method: str = "savgol", window: float = 0.4,
                      polyorder: int = 3) -> np.ndarray:
    """Velocity [rad/s] from sampled position `y` [rad] at sample time `T` [s], zero phase, same length as y.

    ``method="savgol"`` (default) differentiates a least-squares polynomial of degree `polyorder` fitted
    over a centred window of 2m + 1 samples, m = round(window / (2T)) (Savitzky-Golay, first derivative);
    the first and last m samples use the derivative of the end window's fit. Exact on polynomials of degree
    <= polyorder. If y is shorter than the window the window shrinks to the largest odd length <= len(y).
    ``method="gradient"`` is the plain central difference (np.gradient), for noise-free data.

    The default (0.4 s, 41 samples at T = 0.01 s, cubic) was chosen on the paper's setting: y = r + noise,
    r = 0.5(1 - cos(pi t)), 400 samples, noise std 0.005 rad, 200 seeds. RMS error against r' was
    0.018 rad/s (worst seed 0.027; noise part 0.0165, bias <= 5e-4 rad/s in the interior, 0.03 at the
    ends) against 0.70 rad/s for the backward difference and 0.35 for the central one. A 0.3 s window gave
    0.027 and 0.5 s gave 0.015 at twice the bias; 0.4 s keeps the bias low for motions faster than r.

    Parameters
    ----------
    y : (N,) measured position [rad].
    T : sample time [s]; > 0.
    method : "savgol" or "gradient".
    window : Savitzky-Golay window length [s] (rounded to an odd number of samples > polyorder).
    polyorder : degree of the local polynomial, >= 1.

    Returns
    -------
    (N,) velocity estimate [rad/s] at the sample instants.
    """
    y = np.asarray(y, dtype=float)
    require(y.ndim == 1, f"y must be a 1-D position signal [rad], got shape {y.shape}")
    require(bool(np.all(np.isfinite(y))), "y must be finite [rad]; remove NaN/inf samples")
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s; the paper samples at T = 0.01 s")
    if method == "gradient":
        require(y.size >= 2, f"y has {y.size} samples; method='gradient' needs at least 2")
        return np.gradient(y, T, edge_order=2 if y.size >= 3 else 1)
    require(method == "savgol", f"method must be 'savgol' or 'gradient', got {method!r}")
    window = finite("window", window, "s")
    require(isinstance(polyorder, (int, np.integer)) and not isinstance(polyorder, bool) and polyorder >= 1,
            f"polyorder must be an integer >= 1, got {polyorder!r}; use 3")
    length = 2 * round(window / (2 * T)) + 1
    require(length > polyorder, f"window = {window!r} s spans {length} samples at T = {T!r} s; "
            f"it needs more than polyorder = {polyorder}, e.g. window = {(polyorder + 1) * T!r} s")
    length = min(length, y.size if y.size % 2 else y.size - 1)
    require(length > polyorder, f"y has {y.size} samples; method='savgol' with polyorder = {polyorder} needs "
            f"at least {polyorder + 1 + polyorder % 2}")
    return savgol_filter(y, length, polyorder, deriv=1, delta=T, mode="interp")


__all__ = ["AsymmetricCoulombBasis", "BSplineBasis", "Basis", "CoulombBasis", "CoulombViscousBasis",
           "FrictionModel", "SUPPORT", "SignedBSplineBasis", "estimate", "estimate_update", "estimate_velocity",
           "penalised", "smoothness_penalty", "speed_breakpoints", "supported", "symmetric_breakpoints",
           "update_matrices", "velocity_samples"]
