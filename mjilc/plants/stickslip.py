"""A rigid-body arm with exact per-joint Coulomb stick-slip, generic in its dynamics (`StickSlipArm`).

The arm has n joints, q [rad], and is given by two callables: the joint-space inertia `mass(q) -> M` (n, n),
M symmetric positive definite, and the bias `bias(q, qd) -> h` (n,), Coriolis, centrifugal and gravity
torques, so that

    M(q) qdd + h(q, qd) = tau - f,

tau the applied torque (held constant over a call to `step`) and f the joint friction [N m]. Joint i has
viscous friction f_v,i and a Coulomb band [-f_c-,i, f_c+,i] (f_c+ >= 0 the level moving positive, f_c- >= 0
the magnitude moving negative):

  * moving (qd_i != 0, direction s_i = sign qd_i):  f_i = c_i(s_i) + f_v,i qd_i,  c_i(+1) = f_c+,i,
    c_i(-1) = -f_c-,i;
  * at rest (qd_i = 0):  f_i is whatever torque holds the joint (qdd_i = 0), as long as it lies in the band;
    otherwise the joint slips with f_i at the band's edge, in the direction it accelerates.

Which of the joints at rest stay stuck (the set-valued friction of several joints at once)
------------------------------------------------------------------------------------------
Let Z be the joints with qd_i = 0 and b = tau - h - f_moving (f_moving: the friction of the moving joints,
zero on Z). Coulomb's law at rest, for i in Z, is the complementarity

    a_i > 0  =>  f_i = f_c+,i;     a_i < 0  =>  f_i = -f_c-,i;     a_i = 0  =>  -f_c-,i <= f_i <= f_c+,i,

with M a = b - f_Z (f_Z zero outside Z). It is the optimality condition of the strictly convex problem

    a* = argmin_a  1/2 a'M a - a'b + sum_{i in Z} sigma_i(a_i),   sigma_i(a) = f_c+,i max(a, 0) + f_c-,i max(-a, 0)

(sigma_i is the support function of the band, so its subdifferential is the law above; M > 0 makes the
minimiser unique). Its dual, with W = M^{-1}, A = W_ZZ (positive definite, a principal block of W) and
c = (W b)_Z, is the box-constrained QP over at most n joints

    f* = argmin_{-f_c- <= f <= f_c+}  1/2 f'A f - f'c,     a* = W (b - E_Z f*),   a*_Z = c - A f* = -gradient,

whose KKT conditions are the complementarity above: f_i strictly inside its band => a_i = 0 (stuck);
f_i = f_c+,i => a_i >= 0; f_i = -f_c-,i => a_i <= 0. `stick_qp` solves it exactly: a guess of the active set
from projected Gauss-Seidel, the equality-constrained solve on that set and a check of every KKT condition
(to 1e-10 of the problem's scale); when the check fails, all 3^|Z| <= 729 active sets are enumerated and the
one that satisfies the conditions is taken (there is exactly one up to degenerate ties, the QP being
strictly convex). Joints with f_i strictly inside the band, or on its edge with a_i = 0 (to rounding), stick;
the others slip in the direction of a_i.

Between events
--------------
With the stuck set S and the moving joints F (directions s_F) fixed, the motion is the smooth ODE

    qdd_F = M_FF^{-1} (tau - h - c(s) - f_v qd)_F,   qdd_S = 0,   qd_S = 0,

integrated by `scipy.integrate.solve_ivp` (DOP853, `rtol`, `atol`), and the stuck joints' holding torque is
f_S = (tau - h)_S - M_SF qdd_F. The segment ends at the first event, located by solve_ivp on its dense
output (Brent's method to 4 ulp in time, so to the solver's tolerance in the state):

  * a moving joint's velocity crosses zero (s_i qd_i falls through 0): qd_i is set exactly to 0;
  * a stuck joint's holding torque leaves its band (f_i rises through f_c+,i or falls through -f_c-,i):
    the joint slips in that direction (its friction is the band's edge, continuous with the holding torque).

Then the stick set of every joint at rest is decided again by the QP and integration resumes. The stuck
joints' q and qd are not integrated, so a joint that sticks stays exactly at its angle, and an arm entirely
at rest under a torque inside every band is not integrated at all. The maths, the tests and the measured
accuracy are in docs/stickslip.md.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import LinAlgError, cho_factor, cho_solve, solve_triangular

from ..errors import ConfigError, SimulationError, finite, require
from ..model.edge import joint_shape
from ..model.friction import PerJointFriction
from .checks import check_duration

MassFn = Callable[[np.ndarray], np.ndarray]
BiasFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

_KKT_TOL = 1e-10  # relative to the problem's scale: rounding of a 6x6 solve is ~1e-14, 4 decades of margin
_PGS_SWEEPS = 60


class ArmFriction(PerJointFriction):
    """Former name: `ArmFriction(fv, fc_pos, fc_neg)` is `PerJointFriction.from_levels(fv, fc_pos, fc_neg)`, one
    `AsymmetricCoulomb` law per joint (`mjilc.model.friction`); the object made is a `PerJointFriction`."""

    def __new__(cls, fv, fc_pos, fc_neg):  # type: ignore[misc]
        return PerJointFriction.from_levels(fv, fc_pos, fc_neg)


@dataclass(frozen=True)
class StickSolution:
    """The zero-velocity problem's solution (`stick_qp`), arrays of shape (n,).

    accel: qdd [rad/s^2], exactly 0 on the stuck joints. friction: the Coulomb torque of each joint at rest
    (its holding torque if stuck, the band's edge if it slips), 0 elsewhere [N m]. direction: 0 for a stuck
    joint, +1/-1 for a joint at rest that slips that way, 0 for joints not at rest (not decided here).
    """

    accel: np.ndarray
    friction: np.ndarray
    direction: np.ndarray


def _cholesky(M: np.ndarray, where: str):
    try:
        return cho_factor(M, lower=True, check_finite=False)
    except LinAlgError:
        raise ConfigError(f"mass(q) is not positive definite {where} (eigenvalues "
                          f"{np.round(np.linalg.eigvalsh(0.5 * (M + M.T)), 12).tolist()}); the inertia matrix "
                          "must be symmetric positive definite") from None


def _cho_solve(L: np.ndarray, r: np.ndarray) -> np.ndarray:
    """x with L L' x = r (L lower triangular, as from np.linalg.cholesky)."""
    if L.shape[0] == 1:
        return r / (L[0, 0] * L[0, 0])
    return solve_triangular(L.T, solve_triangular(L, r, lower=True, check_finite=False), lower=False,
                            check_finite=False)


def stick_qp(M: np.ndarray, b: np.ndarray, at_rest: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> StickSolution:
    """Which joints at rest stick: the box-constrained QP of the module docstring, solved exactly.

    Parameters
    ----------
    M : (n, n) symmetric positive definite inertia [kg m^2].
    b : (n,) tau - h - (friction of the moving joints) [N m].
    at_rest : (n,) bool, the joints with qd = 0 (the set Z).
    lo, hi : (n,) the bands [-f_c-, f_c+] [N m] (only the entries on Z are read).
    """
    M = np.asarray(M, dtype=float)
    b = np.asarray(b, dtype=float)
    n = b.size
    at_rest = np.asarray(at_rest, dtype=bool)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    require(b.ndim == 1 and M.shape == (n, n), f"stick_qp needs M of shape (n, n) and b of shape (n,), got "
                                               f"{M.shape} and {b.shape}")
    require(at_rest.shape == lo.shape == hi.shape == (n,), f"at_rest, lo and hi must have shape ({n},), got "
                                                           f"{at_rest.shape}, {lo.shape}, {hi.shape}")
    require(bool(np.all(lo[at_rest] <= 0) and np.all(hi[at_rest] >= 0)), "the bands must contain 0: lo <= 0 <= hi")
    factor = _cholesky(M, "in the stick problem")
    wb = cho_solve(factor, b, check_finite=False)
    Z = np.flatnonzero(at_rest)
    friction = np.zeros(n)
    direction = np.zeros(n, dtype=int)
    if Z.size == 0:
        return StickSolution(wb, friction, direction)
    WZ = cho_solve(factor, np.eye(n)[:, Z], check_finite=False)  # columns Z of M^{-1}
    A = 0.5 * (WZ[Z] + WZ[Z].T)
    c = wb[Z]
    fz, pattern, az = _box_qp(A, c, lo[Z], hi[Z])
    accel = wb - WZ @ fz
    # stuck: holding torque inside the band (a = 0 by construction), or on its edge with an acceleration that
    # is zero or points back into the band by rounding only (within the KKT check's tolerance)
    stuck = (pattern == 0) | (pattern * az <= 0.0)
    accel[Z[stuck]] = 0.0
    friction[Z] = fz
    direction[Z] = np.where(stuck, 0, pattern)
    return StickSolution(accel, friction, direction)


def _box_qp(A: np.ndarray, c: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """argmin 1/2 f'A f - f'c over lo <= f <= hi (A positive definite, k <= 6 variables), exactly.

    Returns (f, pattern, a) with pattern_i = 0 (f_i free, a_i = 0), +1 (f_i = hi_i, a_i >= 0) or -1
    (f_i = lo_i, a_i <= 0) and a = c - A f (a_i = 0 on the free set)."""
    k = c.size
    scale_f = 1.0 + float(np.max(np.abs(np.r_[lo, hi])))
    scale_a = float(np.max(np.abs(c))) + float(np.max(np.abs(A))) * scale_f + 1e-300

    def trial(pattern: np.ndarray):
        free = pattern == 0
        f = np.where(pattern > 0, hi, lo).astype(float)
        if free.any():
            rhs = c[free] - A[np.ix_(free, ~free)] @ f[~free]
            try:
                f[free] = np.linalg.solve(A[np.ix_(free, free)], rhs)
            except np.linalg.LinAlgError:  # pragma: no cover - A is positive definite
                return None, math.inf, None
        a = c - A @ f
        a[free] = 0.0
        viol = max(0.0, float(np.max(lo - f, initial=0.0)) / scale_f, float(np.max(f - hi, initial=0.0)) / scale_f,
                   float(np.max(-a[pattern > 0], initial=0.0)) / scale_a,
                   float(np.max(a[pattern < 0], initial=0.0)) / scale_a)
        return np.clip(f, lo, hi), viol, a

    tried = set()
    best = (None, math.inf, None, None)
    for pattern in _candidates(A, c, lo, hi, k):
        key = pattern.tobytes()
        if key in tried:
            continue
        tried.add(key)
        f, viol, a = trial(pattern)
        if viol <= _KKT_TOL:
            return f, pattern, a
        if viol < best[1]:
            best = (f, viol, a, pattern)
    f, viol, a, pattern = best  # rounding only: every active set misses the check by a hair
    if not viol <= 1e3 * _KKT_TOL:
        raise RuntimeError(f"the stick QP found no active set within {viol:.3g} of optimality; please report")
    return f, pattern, a


def _candidates(A, c, lo, hi, k):
    """Active sets to try: all stuck; the one projected Gauss-Seidel points at; then every one (3^k)."""
    yield np.zeros(k, dtype=int)
    f = np.clip(c / np.diag(A), lo, hi)
    for _ in range(_PGS_SWEEPS):
        prev = f.copy()
        for i in range(k):
            f[i] = min(hi[i], max(lo[i], f[i] + (c[i] - A[i] @ f) / A[i, i]))
        if np.max(np.abs(f - prev)) <= 1e-15 * (1.0 + np.max(np.abs(f))):
            break
    yield np.where(f >= hi, 1, np.where(f <= lo, -1, 0)).astype(int)
    for p in itertools.product((0, 1, -1), repeat=k):
        yield np.array(p, dtype=int)


class StickSlipArm:
    """An n-joint rigid arm with exact per-joint Coulomb stick-slip (see the module docstring).

    Parameters
    ----------
    mass : callable q -> M(q), (n, n) symmetric positive definite [kg m^2].
    bias : callable (q, qd) -> h(q, qd), (n,) Coriolis + gravity torques [N m]: M qdd + h = tau - friction.
    fv, fc_pos, fc_neg : float or sequence of n
        Viscous friction [N m s/rad], Coulomb level moving positive and magnitude moving negative [N m].
    rtol, atol : float
        DOP853 tolerances on (q [rad], qd [rad/s]) between events.
    max_events : int
        Events allowed within one `step` before it gives up (a guard against chattering).

    An `mjilc.core.Plant`: `n_joints`, `reset(q, qd)`, `step(torque, duration) -> (q, qd)`, `state()` (q then
    qd, shape (2n,)), `set_state(s)`; `params` is the `PerJointFriction` (one AsymmetricCoulomb per joint); `stats` counts solver calls, stops,
    break-aways and QPs.
    """

    def __init__(self, mass: MassFn, bias: BiasFn, fv, fc_pos, fc_neg, *, rtol: float = 1e-10,
                 atol: float = 1e-12, max_events: int = 200) -> None:
        require(callable(mass), f"mass must be a callable q -> M(q), got {type(mass).__name__}")
        require(callable(bias), f"bias must be a callable (q, qd) -> h(q, qd), got {type(bias).__name__}")
        self.params = PerJointFriction.from_levels(fv, fc_pos, fc_neg)
        self.n_joints = n = self.params.n_joints
        self.rtol = finite("rtol", rtol)
        self.atol = finite("atol", atol)
        require(1e-14 <= self.rtol <= 1e-3, f"rtol must be in [1e-14, 1e-3], got {rtol!r}")
        require(self.atol > 0, f"atol must be > 0, got {atol!r}")
        require(isinstance(max_events, int) and max_events >= 1, f"max_events must be an int >= 1, got {max_events!r}")
        self.max_events = max_events
        self._mass, self._bias = mass, bias
        self._fv = np.array(self.params.fv)
        self._hi = np.array(self.params.fc_pos)
        self._lo = -np.array(self.params.fc_neg)
        self._y = np.zeros(2 * n)
        self.stats = {"segments": 0, "stops": 0, "breakaways": 0, "qp": 0}
        self._dynamics(np.zeros(n), np.zeros(n), "at q = 0")

    # --- the Plant protocol ---------------------------------------------------------------------------------

    def reset(self, q=None, qd=None) -> None:
        """Place the arm at `q` [rad] with velocity `qd` [rad/s] (each (n,); None means zeros)."""
        n = self.n_joints
        q = np.zeros(n) if q is None else self._vector("q", q, "rad")
        qd = np.zeros(n) if qd is None else self._vector("qd", qd, "rad/s")
        self._dynamics(q, qd, f"at the reset state q = {q.tolist()}")
        self._y = np.r_[q, qd]

    def state(self) -> np.ndarray:
        """The flat state (q [rad], qd [rad/s]), shape (2n,) (a copy)."""
        return self._y.copy()

    def set_state(self, s) -> None:
        """Restore a state from `state()`."""
        s = np.asarray(s, dtype=float)
        require(s.shape == (2 * self.n_joints,), f"state must have shape ({2 * self.n_joints},) (q then qd), "
                                                 f"got {s.shape}")
        self.reset(s[: self.n_joints], s[self.n_joints:])

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad], (n,)."""
        return self._y[: self.n_joints].copy()

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities [rad/s], (n,)."""
        return self._y[self.n_joints:].copy()

    def step(self, torque, duration: float):
        """Hold `torque` (n,) [N m] for `duration` [s]; return the new (q, qd), each (n,). A one-joint arm given
        a float torque returns floats (the single joint's convention of `mjilc.core.Plant`)."""
        scalar = np.ndim(torque) == 0  # a number: one joint's (`_vector` refuses it for n > 1), floats out
        tau = self._vector("torque", torque, "N m")
        duration = check_duration(duration)
        n = self.n_joints
        y = self._y.copy()
        t = 0.0
        forced: dict[int, int] = {}
        for _ in range(self.max_events + 1):
            s = self._decide(tau, y, forced)
            forced = {}
            if not s.any():  # every joint stuck: the state is constant for the rest of the step
                break
            rhs, events, kinds = self._mode(tau, s)
            self.stats["segments"] += 1
            sol = solve_ivp(rhs, (t, duration), y, method="DOP853", rtol=self.rtol, atol=self.atol, events=events)
            if sol.status == -1:
                raise RuntimeError(f"the integration failed: {sol.message} (torque {tau.tolist()} N m)")
            if sol.status == 0:
                y = sol.y[:, -1].copy()
                break
            hits = [(te[0], j) for j, te in enumerate(sol.t_events) if te.size]
            t_e, j = min(hits)
            y = sol.y_events[j][0].copy()
            kind, i, side = kinds[j]
            if kind == "stop":
                y[n + i] = 0.0
                self.stats["stops"] += 1
            else:
                forced[i] = side  # the holding torque left the band on `side`: the joint slips that way
                self.stats["breakaways"] += 1
            y[n:][s == 0] = 0.0
            t = t_e
            if t >= duration:
                break
        else:
            raise SimulationError(f"more than {self.max_events} stick/slip events in one step of {duration!r} s "
                                  f"(torque {tau.tolist()} N m): the exact plant cannot resolve this motion")
        self._y = y
        if scalar:
            return float(y[0]), float(y[1])
        return y[:n].copy(), y[n:].copy()

    def describe(self) -> dict:
        """JSON-able: the plant, the method and its tolerances, the friction."""
        return {"plant": "stickslip", "method": "DOP853 between stick/slip events, stick set by a box QP",
                "rtol": self.rtol, "atol": self.atol, "n_joints": self.n_joints, "friction": self.params.describe()}

    # --- internals ------------------------------------------------------------------------------------------

    def _vector(self, name: str, value, unit: str) -> np.ndarray:
        try:
            arr = None if isinstance(value, (str, bytes)) else np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            arr = None
        n = self.n_joints
        if arr is None:
            raise ConfigError(f"{name} must be {n} real numbers [{unit}], got {value!r}")
        if arr.shape != (n,) and arr.shape != joint_shape(n):  # (n,), or a number for one joint (the edge)
            raise ConfigError(f"{name} must have shape ({n},) [{unit}], got shape {arr.shape}")
        arr = arr.reshape(n)
        if not np.all(np.isfinite(arr)):
            raise ConfigError(f"{name} must be finite, got {arr.tolist()} {unit}")
        return arr

    def _dynamics(self, q: np.ndarray, qd: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
        """M(q) and h(q, qd), checked: shapes (n, n) and (n,), finite, M symmetric positive definite."""
        n = self.n_joints
        M = np.asarray(self._mass(q), dtype=float)
        h = np.asarray(self._bias(q, qd), dtype=float)
        require(M.shape == (n, n), f"mass(q) must return shape ({n}, {n}), got {M.shape} {where}")
        require(h.shape == (n,), f"bias(q, qd) must return shape ({n},), got {h.shape} {where}")
        require(bool(np.all(np.isfinite(M)) and np.all(np.isfinite(h))), f"mass or bias is not finite {where}")
        asym = float(np.max(np.abs(M - M.T)))
        require(asym <= 1e-9 * float(np.max(np.abs(M))), f"mass(q) must be symmetric, |M - M'| = {asym:.3g} {where}")
        _cholesky(M, where)
        return M, h

    def _decide(self, tau: np.ndarray, y: np.ndarray, forced: dict[int, int]) -> np.ndarray:
        """Directions s (n,): sign(qd) for moving joints, forced ones, and the QP's verdict for the rest."""
        n = self.n_joints
        q, qd = y[:n], y[n:]
        s = np.sign(qd).astype(int)
        for i, side in forced.items():
            s[i] = side
        at_rest = s == 0
        if not at_rest.any():
            return s
        M, h = self._dynamics(q, qd, f"at q = {q.tolist()}")
        coulomb = np.where(s > 0, self._hi, np.where(s < 0, self._lo, 0.0))
        b = tau - h - coulomb - self._fv * qd
        self.stats["qp"] += 1
        sol = stick_qp(M, b, at_rest, self._lo, self._hi)
        s[at_rest] = sol.direction[at_rest]
        return s

    def _mode(self, tau: np.ndarray, s: np.ndarray):
        """The ODE and its event functions for the moving joints F (directions s_F) and the stuck joints S."""
        n = self.n_joints
        F = np.flatnonzero(s != 0)
        S = np.flatnonzero(s == 0)
        c_F = np.where(s[F] > 0, self._hi[F], self._lo[F])
        fv_F = self._fv[F]
        mass, bias = self._mass, self._bias
        cache: dict = {}

        def solve(y: np.ndarray):
            key = y.tobytes()
            hit = cache.get(key)
            if hit is not None:
                return hit
            q, qd = y[:n], y[n:]
            M = np.asarray(mass(q), dtype=float)
            r = tau - np.asarray(bias(q, qd), dtype=float)
            a = np.zeros(n)
            try:  # Cholesky: also the check that M stays positive definite along the motion
                L = np.linalg.cholesky(M[np.ix_(F, F)])
            except np.linalg.LinAlgError:
                raise ConfigError(f"mass(q) is not positive definite at q = {q.tolist()}; the inertia matrix must "
                                  "be symmetric positive definite along the motion") from None
            a[F] = _cho_solve(L, r[F] - c_F - fv_F * qd[F])
            hold = r[S] - M[np.ix_(S, F)] @ a[F]  # the torque that keeps qdd_S = 0
            cache.clear()
            cache[key] = (a, hold)
            return a, hold

        def rhs(t, y):
            a, _ = solve(y)
            return np.r_[y[n:], a]

        events, kinds = [], []

        def add(fn, kind, i, side):
            fn.terminal = True
            fn.direction = -1.0
            events.append(fn)
            kinds.append((kind, int(i), side))

        for i in F:
            si = float(s[i])
            add(lambda t, y, i=i, si=si: si * y[n + i], "stop", i, 0)
        for k, i in enumerate(S):
            hi, lo = self._hi[i], self._lo[i]
            add(lambda t, y, k=k, hi=hi: hi - solve(y)[1][k], "slip", i, 1)
            add(lambda t, y, k=k, lo=lo: solve(y)[1][k] - lo, "slip", i, -1)
        return rhs, events, kinds


__all__ = ["ArmFriction", "StickSlipArm", "StickSolution", "stick_qp"]
