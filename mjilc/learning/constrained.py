"""Constrained norm-optimal ILC: the norm-optimal update (eq. 15) under box bounds on the learned input a, on the
total plant input u and on its rate, solved each iteration as a sparse QP (docs/constrained.md).

The learning law. With the last trial's learned input a_k, error e_k = r - y_k and measured total plant input
u_k (u = u_fb + u_ff + u_fric (+ a for torque injection): the torque the drive was asked for), the next input is

    a_{k+1} = argmin_a  q ||e_k - G (a - a_k)||^2 + r1 ||a||^2 + r2 ||a - a_k||^2
              subject to   a_min <= a[n] <= a_max                                       n = 0 ... N-1
                           u_min <= u_pred[n] = b_k[n] + (H (a - a_k))[n] <= u_max      n = 0 ... N-1
                           du_min T <= u_pred[n] - u_pred[n-1] <= du_max T              n = 1 ... N-1

G is the lifted map from a to the angle x and H the lifted map from a to the total input, both of the friction-free
loop of the learner's model (`mjilc.analysis.lifted.loop_model`): the prediction is the measured trial b_k = u_k clipped to
the total-input box (`ConstrainedILC.base`: where the drive clipped it gave the bound) plus the model's response to the change (exact on a linear plant within
the bounds, first order around the last trial otherwise). Without bounds it is `mjilc.learning.ilc.NormOptimalILC`'s
update.

The QP has the loop's state as variables and the sampled dynamics as equality constraints, never the dense G or H.
With dz[n] the change of the loop state z = (x, x', q) from the last trial and v[n] = a[n] - a_k[n]:

    dz[0] = 0,  dz[n+1] = A dz[n] + B v[n]          (N-1 equations of 3 rows: the sampled loop)
    de[n] = -C dz[n],  du[n] = D_z dz[n] + D_a v[n]  (the change of the error and of the total input)

with D_z = (-g0, 0, -g1), g0 = K_P + K_D/T, g1 = K_D/T, and D_a = g0 (reference injection) or 1 (torque). The
variables are ordered in time, a[0], dz[1], a[1], dz[2], ..., a[N-1], so every constraint couples neighbouring
samples only and the KKT matrix is banded (bandwidth ~ 8); the solver's sparse LDL' factorisation costs O(N).
The objective is half the cost above (constants dropped): P = diag(r1 + r2 on a, q C'C on dz), c_a = -r2 a_k,
c_dz[n] = -q e_k[n] C'. P and the constraint matrices do not change between iterations, only the vectors c, b and
the bounds, so the solver is set up (KKT structure, ordering, symbolic factorisation) once and updated in place.

Solver: PIQP (a proximal interior-point QP solver), chosen by measurement (docs/constrained.md). Tolerance
`SOLVER_TOLERANCE` on its primal and dual residuals and duality gap, absolute and relative.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..control.feedforward import inertia_feedforward
from ..errors import ConfigError, finite, require
from .ilc import ConventionalILC
from ..analysis.lifted import LoopModel, axis_learner_size, pd_loop_model, total_input_row
from ..control.loop import signal
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..control.reference import Reference

__all__ = ["ConstrainedILC", "InputBounds", "QPData", "SOLVER_TOLERANCE", "feedforward_need"]

SOLVER_TOLERANCE = 1e-10  # PIQP eps_abs = eps_rel and the duality-gap tolerances (docs/constrained.md)
MAX_SOLVER_ITERATIONS = 250  # interior-point iterations; the paper joint's QPs take 10-20


def _pair(name: str, unit: str, low: Any, high: Any) -> tuple[float, float] | None:
    """(low, high) of one bound pair, None for no bound; `high` alone is the symmetric bound +-high."""
    if low is None and high is None:
        return None
    require(high is not None, f"{name}_min = {low!r} {unit} needs {name}_max too ({name}_max alone is the "
                              f"symmetric bound +-{name}_max); give both for an asymmetric box")
    hi = finite(f"{name}_max", high, unit)
    if low is None:
        require(hi > 0, f"{name}_max = {hi!r} {unit} alone is the symmetric bound +-{name}_max and must be > 0; "
                        f"or give {name}_min and {name}_max")
        return -hi, hi
    lo = finite(f"{name}_min", low, unit)
    require(lo < hi, f"{name}_min = {lo!r} {unit} is not below {name}_max = {hi!r} {unit}; the lower bound must "
                     "be the smaller")
    return lo, hi


@dataclass(frozen=True)
class InputBounds:
    """Box bounds of the constrained ILC, each pair None (no bound) or finite with min < max; `x_max` alone means
    the symmetric box [-x_max, x_max].

    a_min, a_max: the learned input a ([rad] for reference injection, [N m] for torque injection);
    u_min, u_max: the total plant input u = u_fb + u_ff + u_fric (+ a) [N m];
    du_min, du_max: its rate (u[n] - u[n-1]) / T [N m/s], which must allow 0 (du_min <= 0 <= du_max).
    After construction `a`, `u`, `du` hold the resolved (low, high) pairs or None.
    """

    a_min: float | None = None
    a_max: float | None = None
    u_min: float | None = None
    u_max: float | None = None
    du_min: float | None = None
    du_max: float | None = None

    def __post_init__(self) -> None:
        a = _pair("a", "(the ILC input's unit)", self.a_min, self.a_max)
        u = _pair("u", "N m", self.u_min, self.u_max)
        du = _pair("du", "N m/s", self.du_min, self.du_max)
        if du is not None:
            require(du[0] <= 0 <= du[1], f"du_min = {du[0]!r}, du_max = {du[1]!r} N m/s exclude a constant input "
                                         "(rate 0); choose du_min <= 0 <= du_max")
        for key, value in (("a", a), ("u", u), ("du", du)):
            object.__setattr__(self, key, value)
            if value is not None:
                object.__setattr__(self, f"{key}_min", value[0])
                object.__setattr__(self, f"{key}_max", value[1])

    @property
    def any(self) -> bool:
        return any(b is not None for b in (self.a, self.u, self.du))  # type: ignore[attr-defined]

    def describe(self) -> dict:
        return {k: getattr(self, k) for k in ("a_min", "a_max", "u_min", "u_max", "du_min", "du_max")}


def feedforward_need(reference: Reference, model: JointParams, controller: ControllerParams) -> np.ndarray:
    """The torque the reference needs on the model [N m], shape (N,): eq. 32's inertia feed-forward
    J*/T^2 (r[n] - 2 r[n-1] + r[n-2]) plus the model's friction at the reference velocity,
    f_c sign(r'[n]) + f_v r'[n]. A total-input bound that excludes it cannot be met while tracking r."""
    J = controller.feedforward_inertia(model)
    r = np.asarray(reference.r, dtype=float)
    v = np.asarray(reference.velocity, dtype=float)
    return inertia_feedforward(r, reference.T, J) + model.fc * np.sign(v) + model.fv * v


@dataclass(frozen=True)
class QPData:
    """One iteration's QP, min 0.5 x'P x + c'x s.t. A_eq x = b_eq, h_l <= G x <= h_u, x_l <= x <= x_u.

    x is ordered a[0], dz[1], a[1], dz[2], ..., a[N-1] (module docstring); `a_index` (N,) and `z_index` (N-1, 3)
    locate a[n] and dz[n] (n >= 1). G's rows are the total-input rows (`u_rows`, one per sample) then the rate
    rows (`du_rows`, samples 1 ... N-1), either slice empty when that bound is absent; G is None without them.
    G's rows and h_l, h_u are in the ILC input's unit: the total input [N m] (its change over a sample) divided
    by |D_a| (`ConstrainedILC.row_scale`)."""

    P: sp.csc_matrix
    c: np.ndarray
    A_eq: sp.csc_matrix
    b_eq: np.ndarray
    G: sp.csc_matrix | None
    h_l: np.ndarray
    h_u: np.ndarray
    x_l: np.ndarray
    x_u: np.ndarray
    a_index: np.ndarray
    z_index: np.ndarray
    u_rows: slice
    du_rows: slice


def _sparse(rows: list, cols: list, vals: list, shape: tuple[int, int]) -> sp.csc_matrix:
    M = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape)
    M.sum_duplicates()
    M.eliminate_zeros()
    return M


class ConstrainedILC:
    """Norm-optimal ILC under box bounds, one QP per iteration (module docstring; docs/constrained.md).

    Parameters (keyword-only after N):
    T [s], N samples, n_joints (1: the single joint), model: the learner's `JointParams` (its J and f_v make the
    loop model; f_c enters only the feed-forward-need check); controller: the loop's `ControllerParams` (the PD,
    ki = 0); injection: "reference" (a in [rad]) or "torque" (a in [N m]); q, r1, r2: the weights of eq. 15
    (r1 + r2 > 0, so that the QP is strictly convex in a and its solution unique); a_min ... du_max: the bounds
    (`InputBounds`); reference: the trial's `Reference`, required with a total-input bound, which must contain
    `feedforward_need(reference, model, controller)` at every sample; base_cutoff [rad/s]: None (default) takes
    the measured u_k as it is, a cut-off low-passes it (zero phase) before it is clipped into the prediction's
    base (`base`): with measurement noise u_k carries the PD's response to that trial's noise
    (sqrt(g0^2 + g1^2) sigma = 0.33 N m rms at the paper's noise), which the next trial does not repeat and which
    the QP would otherwise chase (docs/constrained.md).

    `update(a_k, e_k, u_total=u_k)` returns a_{k+1}; u_total is the last trial's total plant input
    (`Episode.u`), required whenever a total-input or rate bound is set. After each update, `last` holds the
    solver's report (status, iterations, solve time [s], residuals, and `base_violation` [N m]: how far the
    measured u_k lay outside the total-input box) and `predicted_total_input` the model's prediction of the next
    trial's u. Convergence: on the model, without active bounds, as norm-optimal ILC (monotone in
    ||e||_Q for r1 = 0); with active bounds the iterates stay feasible and, on a linear plant whose model is
    exact, the cost is non-increasing (a_k is feasible for iteration k's QP when u_k was within the bounds).
    Limits: the prediction is first order around the last trial; with Coulomb friction it is off at velocity
    reversals (the joint sticks, which the friction-free model does not), so the real request can exceed the
    bound where the prediction does not (docs/constrained.md, Limits, with the measurements).
    """

    def __init__(self, T: float = 0.01, N: int = 400, n_joints: int = 1, model: Any = JointParams(), *,
                 controller: ControllerParams | None = None, injection: str = "reference", q: float = 1.0,
                 r1: float = 0.0, r2: float = 10.0, a_min: float | None = None, a_max: float | None = None,
                 u_min: float | None = None, u_max: float | None = None, du_min: float | None = None,
                 du_max: float | None = None, reference: Reference | None = None,
                 base_cutoff: float | None = None, input_row: tuple | None = None,
                 need: np.ndarray | None = None) -> None:
        T, N = axis_learner_size(T, N, n_joints, "ConstrainedILC")
        if isinstance(model, LoopModel):  # one axis of an arm: its own loop model and total-input row
            require(abs(model.T - T) <= 1e-12 * T, f"the model's T = {model.T!r} s differs from T = {T!r} s")
            require(model.injection == injection, f"the model's injection {model.injection!r} differs from "
                                                  f"injection = {injection!r}")
            require(input_row is not None, "ConstrainedILC on a LoopModel needs input_row = (D_z, D_a), the total "
                                           "input's row (mjilc.analysis.lifted.total_input_row)")
            loop, D_z, D_a = model, np.asarray(input_row[0], dtype=float).reshape(-1), finite("D_a", input_row[1])
            require(D_z.shape == (model.A.shape[0],) and bool(np.all(np.isfinite(D_z))),
                    f"input_row's D_z must hold {model.A.shape[0]} finite entries (one per state), got {D_z}")
        else:
            require(input_row is None, "input_row is for a LoopModel; the PD loop of a JointParams has its own")
            controller, loop = pd_loop_model(model, controller, injection, T, who="ConstrainedILC")
            D_z, D_a = total_input_row(controller.kp, controller.kd, 0.0, T, injection, 3)
        weights = {}
        for key, value in (("q", q), ("r1", r1), ("r2", r2)):
            w = finite(key, value)
            require(w >= 0, f"{key} must be >= 0, got {w!r}")
            weights[key] = w
        require(weights["r1"] + weights["r2"] > 0, "r1 + r2 must be > 0 for a unique constrained update (the last "
                                                   "input reaches no output); e.g. r2 = 10")
        self.T, self.N, self.n_joints, self.model = T, int(N), 1, model
        self.controller, self.injection = controller, injection
        self.q, self.r1, self.r2 = weights["q"], weights["r1"], weights["r2"]
        self.bounds = InputBounds(a_min, a_max, u_min, u_max, du_min, du_max)
        if reference is not None:
            require(isinstance(reference, Reference), f"reference must be an mjilc.control.reference.Reference, got "
                                                      f"{type(reference).__name__}")
            require(np.shape(reference.r) == (self.N,),
                    f"reference has shape {reference.r.shape}, the ILC N = {self.N} samples of one joint")
            require(isinstance(model, JointParams), "reference= is for the single joint's model; give an axis's "
                                                    "LoopModel its need= (the torque the reference needs)")
            need = feedforward_need(reference, model, controller)
        if self.bounds.u is not None:  # type: ignore[attr-defined]
            require(need is not None, "a total-input bound (u_max) needs reference= (the trial's Reference) or, on "
                                      "an axis's LoopModel, need= to check that it leaves the torque the reference "
                                      "needs")
        if need is not None:
            need = signal("need", np.asarray(need, dtype=float).reshape(-1), self.N)
            self._check_need(need)
        self.reference, self.need = reference, need
        # the measured total input's zero-phase low-pass before it enters the prediction (None: as measured)
        self._smoother = None if base_cutoff is None else ConventionalILC(T=T, cutoff=base_cutoff, order=2)
        self.base_cutoff = None if base_cutoff is None else self._smoother.cutoff
        self.loop: LoopModel = loop
        self.D_z, self.D_a = D_z, D_a
        # the total-input and rate rows enter the QP divided by |D_a| (in the ILC input's unit): on an arm's axis
        # D_a = g0 is ~3e4 N m/rad and PIQP reported the N m rows infeasible; `multipliers` undoes the scale
        self.row_scale = 1.0 / abs(D_a)
        self._structure()
        self._solver: Any = None
        self.last: dict[str, Any] = {}
        self.predicted_total_input: np.ndarray | None = None

    @property
    def guard(self):
        """The divergence guard's report (`mjilc.analysis.guard.GuardReport`) of the unconstrained update on the model:
        each singular direction i of G scales the input's change by r2/(r1 + r2 + q sigma_i^2) < 1 (r1 + r2 > 0),
        so the error decreases monotonically in ||e|| for r1 = 0 (docs/constrained.md). The value is the top
        direction's factor, sigma_max(G) by the guard's Lanczos (`mjilc.learning.gradient.lifted_sigma_max`). With
        active bounds the iterates stay feasible; the first-order prediction's limits are docs/constrained.md's."""
        from ..analysis.guard import GuardReport
        from .gradient import lifted_sigma_max

        t0 = time.perf_counter()
        sigma, converged = lifted_sigma_max(self.loop, self.N)
        top = self.r2 / (self.r1 + self.r2 + self.q * sigma**2)
        text = (f"converges: unconstrained norm-optimal on the model, every direction's input change scaled by "
                f"r2/(r1 + r2 + q sigma^2) <= {self.r2 / (self.r1 + self.r2):.3g}, the top one's {top:.3g} "
                f"(sigma_max(G) = {sigma:.6g}); bounds {self.bounds.describe()}")
        return GuardReport("converges", "norm_optimal_factor", float(top), time.perf_counter() - t0, [], "",
                           self.N, self.N, {"sigma_max": sigma, "sigma_max_converged": converged,
                                            "bounds": self.bounds.describe(), "law": "constrained"}, text)

    @property
    def needs_total_input(self) -> bool:
        """Whether `update` needs u_total= (the last trial's `Episode.u`): with a total-input or rate bound."""
        return self.bounds.u is not None or self.bounds.du is not None  # type: ignore[attr-defined]

    def _check_need(self, need: np.ndarray) -> None:
        u = self.bounds.u  # type: ignore[attr-defined]
        if u is None:
            return
        for side, i, ok in (("u_max", int(np.argmax(need)), lambda v: v <= u[1]),
                            ("u_min", int(np.argmin(need)), lambda v: v >= u[0])):
            v = float(need[i])
            bound = u[1] if side == "u_max" else u[0]
            if not ok(v):
                raise ConfigError(
                    f"{side} = {bound!r} N m excludes the {v:.6g} N m the reference needs at t = {i * self.T:.6g} s "
                    "(eq. 32's inertia feed-forward + the model's friction at r'; on an arm the nominal model's "
                    f"inverse dynamics + friction); {'raise' if side == 'u_max' else 'lower'} {side} past "
                    f"{v:.6g} N m or use a slower reference")

    # -- the QP's fixed structure ----------------------------------------------------------------------------

    def _structure(self) -> None:
        N, A, B, C = self.N, self.loop.A, self.loop.B, self.loop.C
        nz = A.shape[0]
        step = nz + 1
        nv = step * N - nz
        a_index = step * np.arange(N)
        z_index = (step * np.arange(1, N) - nz)[:, None] + np.arange(nz)[None, :]  # dz[n], n = 1 ... N-1
        Pd = np.zeros(nv)
        Pd[a_index] = self.r1 + self.r2
        P = sp.diags(Pd, format="csc")
        Pz = self.q * np.outer(C, C)
        if np.any(Pz):
            rows = np.repeat(z_index, nz, axis=1).ravel()
            cols = np.tile(z_index, (1, nz)).ravel()
            P = (P + sp.csc_matrix((np.tile(Pz.ravel(), N - 1), (rows, cols)), shape=(nv, nv))).tocsc()
        P.eliminate_zeros()
        # dynamics rows: dz[n+1] - A dz[n] - B a[n] = -B a_k[n], n = 0 ... N-2 (dz[0] = 0)
        rows, cols, vals = [], [], []
        eq_rows = nz * np.arange(N - 1)[:, None] + np.arange(nz)[None, :]  # (N-1, nz)
        rows.append(eq_rows.ravel()), cols.append(z_index.ravel()), vals.append(np.ones(eq_rows.size))
        if N > 2:
            r_ = np.repeat(eq_rows[1:], nz, axis=1).ravel()
            c_ = np.tile(z_index[:-1], (1, nz)).ravel()
            rows.append(r_), cols.append(c_), vals.append(np.tile(-A.ravel(), N - 2))
        rows.append(eq_rows.ravel()), cols.append(np.repeat(a_index[:-1], nz)), vals.append(np.tile(-B, N - 1))
        A_eq = _sparse(rows, cols, vals, (nz * (N - 1), nv))
        # total-input rows du[n] = D_z dz[n] + D_a v[n] (dz[0] = 0) and rate rows du[n] - du[n-1]
        b = self.bounds
        blocks = []
        u_rows = du_rows = slice(0, 0)
        n_rows = 0
        if b.u is not None:  # type: ignore[attr-defined]
            blocks.append(self._input_rows(a_index, z_index, nv))
            u_rows = slice(0, N)
            n_rows = N
        if b.du is not None:  # type: ignore[attr-defined]
            U = self._input_rows(a_index, z_index, nv)
            blocks.append((U[1:] - U[:-1]).tocsc())
            du_rows = slice(n_rows, n_rows + N - 1)
        G = sp.vstack(blocks, format="csc") if blocks else None
        if G is not None:
            G.eliminate_zeros()
        self._P, self._A_eq, self._G = P, A_eq, G
        self._a_index, self._z_index, self._u_rows, self._du_rows = a_index, z_index, u_rows, du_rows
        self._nv = nv

    def _input_rows(self, a_index: np.ndarray, z_index: np.ndarray, nv: int) -> sp.csr_matrix:
        N, nz = self.N, self.D_z.size
        rows = [np.arange(N), np.repeat(np.arange(1, N), nz)]
        cols = [a_index, z_index.ravel()]
        vals = [np.full(N, self.D_a * self.row_scale), np.tile(self.D_z * self.row_scale, N - 1)]
        return _sparse(rows, cols, vals, (N, nv)).tocsr()

    @property
    def variables(self) -> int:
        """The number of the QP's decision variables (the corrections of every joint and sample)."""
        return self._nv

    def qp_data(self, a_k: np.ndarray, e_k: np.ndarray, u_total: np.ndarray | None = None) -> QPData:
        """The QP of one iteration (class and module docstrings) for the last trial's a_k, e_k and total input
        u_total (shape (N,) each; u_total may be None when no total-input or rate bound is set)."""
        a, e = self._inputs(a_k, e_k)
        b = self.bounds
        needs_u = b.u is not None or b.du is not None  # type: ignore[attr-defined]
        if needs_u:
            require(u_total is not None, "ConstrainedILC with a total-input or rate bound needs the last trial's "
                                         "total plant input: update(a_k, e_k, u_total=episode.u)")
            uk = self.base(u_total)
        c = np.zeros(self._nv)
        c[self._a_index] = -self.r2 * a
        c[self._z_index] = -self.q * e[1:, None] * self.loop.C[None, :]
        b_eq = -np.outer(a[:-1], self.loop.B).ravel()
        m = 0 if self._G is None else self._G.shape[0]
        h_l, h_u = np.empty(m), np.empty(m)
        if b.u is not None:  # type: ignore[attr-defined]
            lo, hi = b.u  # type: ignore[attr-defined]
            h_l[self._u_rows] = (lo - uk + self.D_a * a) * self.row_scale
            h_u[self._u_rows] = (hi - uk + self.D_a * a) * self.row_scale
        if b.du is not None:  # type: ignore[attr-defined]
            lo, hi = b.du  # type: ignore[attr-defined]
            base = np.diff(uk) - self.D_a * np.diff(a)
            h_l[self._du_rows] = (lo * self.T - base) * self.row_scale
            h_u[self._du_rows] = (hi * self.T - base) * self.row_scale
        x_l = np.full(self._nv, -np.inf)
        x_u = np.full(self._nv, np.inf)
        if b.a is not None:  # type: ignore[attr-defined]
            x_l[self._a_index], x_u[self._a_index] = b.a  # type: ignore[attr-defined]
        return QPData(self._P, c, self._A_eq, b_eq, self._G, h_l, h_u, x_l, x_u, self._a_index, self._z_index,
                      self._u_rows, self._du_rows)

    def measured(self, u_total: np.ndarray) -> np.ndarray:
        """The measured total input u_k [N m], shape (N,): as given, or with `base_cutoff` its zero-phase
        Butterworth low-pass (order 2, forward-backward, `mjilc.learning.ilc.ConventionalILC.q_filter`)."""
        u = np.asarray(u_total, dtype=float)
        if u.ndim == 2 and u.shape[1:] == (1,):
            u = u[:, 0]
        u = signal("u_total", u, self.N)
        return u if self._smoother is None else self._smoother.q_filter(u)

    def base(self, u_total: np.ndarray) -> np.ndarray:
        """The prediction's base [N m]: `measured(u_total)` clipped to [u_min, u_max] when that bound is set.

        Where the last trial asked for more than the bound, the drive gave the bound, and the request beyond it
        was the PD's reaction to the torque withheld (the error grew, the PD wound up); in a trial the drive does
        not clip, the request starts from what the drive gave. Measured on the paper joint (docs/constrained.md,
        Limits): with the unclipped request as the base the iteration ran away in 5 of 6 settings, clipped in
        none."""
        u = self.measured(u_total)
        b = self.bounds.u  # type: ignore[attr-defined]
        return u if b is None else np.clip(u, b[0], b[1])

    def _inputs(self, a_k: np.ndarray, e_k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(a_k, dtype=float)
        if a.ndim == 2 and a.shape[1:] == (1,):
            a = a[:, 0]
        e = np.asarray(e_k, dtype=float)
        if e.ndim == 2 and e.shape[1:] == (1,):
            e = e[:, 0]
        return signal("a_k", a, self.N), signal("e_k", e, self.N)

    # -- one iteration ---------------------------------------------------------------------------------------

    def update(self, u_k: np.ndarray, e_k: np.ndarray, *, u_total: np.ndarray | None = None) -> np.ndarray:
        """a_{k+1} from the last trial's learned input u_k (= a_k, the `ILCUpdate` name), error e_k and total plant
        input u_total (`Episode.u`; needed with a total-input or rate bound). Shape (N,) or (N, 1) in, same out."""
        shape = np.shape(u_k)
        d = self.qp_data(u_k, e_k, u_total)
        x, info = self._solve(d)
        a_next = x[d.a_index].copy()
        self.predicted_total_input = None if u_total is None else self.predict_total_input(a_next, u_k, u_total)
        # how far the linearisation point (the measured trial) lies outside the total-input box [N m]: > 0 means
        # the last trial already asked for more than the bound, and the first-order prediction starts from a
        # point the drive clipped (no guarantee then: docs/constrained.md, Limits)
        violation = 0.0
        if self.bounds.u is not None:  # type: ignore[attr-defined]
            base = self.measured(u_total)
            lo, hi = self.bounds.u  # type: ignore[attr-defined]
            violation = float(max(0.0, np.max(base - hi), np.max(lo - base)))
        info["base_violation"] = violation
        self.last = info
        return a_next.reshape(shape) if len(shape) == 2 else a_next

    def predict_total_input(self, a_next: np.ndarray, a_k: np.ndarray, u_total: np.ndarray) -> np.ndarray:
        """u_k + H (a_next - a_k): the model's total input of the next trial [N m], by simulating the loop's state
        change (module docstring) from rest; shape (N,)."""
        v = np.asarray(a_next, dtype=float).reshape(-1) - np.asarray(a_k, dtype=float).reshape(-1)
        A, B = self.loop.A, self.loop.B
        dz = np.zeros(A.shape[0])
        du = np.empty(self.N)
        for n in range(self.N):
            du[n] = self.D_z @ dz + self.D_a * v[n]
            dz = A @ dz + B * v[n]
        return self.base(u_total) + du

    def _solve(self, d: QPData) -> tuple[np.ndarray, dict[str, Any]]:
        import piqp

        t0 = time.perf_counter()
        G = d.G
        if self._solver is None:
            s = piqp.SparseSolver()
            st = s.settings
            st.verbose = False
            st.eps_abs = st.eps_rel = SOLVER_TOLERANCE
            st.eps_duality_gap_abs = st.eps_duality_gap_rel = SOLVER_TOLERANCE
            st.max_iter = MAX_SOLVER_ITERATIONS
            # a fresh preconditioner per iteration: reusing the first one failed (max iterations) once the error
            # had shrunk 1e4-fold (the data's scale moves between iterations)
            st.preconditioner_reuse_on_update = False
            if G is None:
                s.setup(d.P, d.c, d.A_eq, d.b_eq, None, None, None, d.x_l, d.x_u)
            else:
                s.setup(d.P, d.c, d.A_eq, d.b_eq, G, d.h_l, d.h_u, d.x_l, d.x_u)
            self._solver = s
        else:
            s = self._solver
            if G is None:
                s.update(c=d.c, b=d.b_eq, x_l=d.x_l, x_u=d.x_u)
            else:
                s.update(c=d.c, b=d.b_eq, h_l=d.h_l, h_u=d.h_u, x_l=d.x_l, x_u=d.x_u)
        status = s.solve()
        wall = time.perf_counter() - t0
        name = str(status).rpartition(".")[2]
        res = s.result
        if name == "PIQP_PRIMAL_INFEASIBLE":
            raise ConfigError(f"the constrained ILC's QP is infeasible with bounds {self.bounds.describe()}: no "
                              "input within a_min..a_max keeps the predicted total input within u_min..u_max "
                              "and the rate bounds; widen a_min/a_max")
        if name != "PIQP_SOLVED":
            raise RuntimeError(f"the constrained ILC's QP solver (PIQP) stopped with {name} after "
                               f"{res.info.iter} iterations (primal residual {res.info.primal_res:.3g}, dual "
                               f"{res.info.dual_res:.3g})")
        x = np.array(res.x, dtype=float)
        info = {"status": name, "iterations": int(res.info.iter), "solve_time_s": wall,
                "primal_residual": float(res.info.primal_res), "dual_residual": float(res.info.dual_res),
                "duality_gap": float(res.info.duality_gap)}
        self._result = res
        return x, info

    def multipliers(self) -> dict[str, np.ndarray]:
        """The last QP's multipliers (PIQP's sign convention, all >= 0): `y` of the dynamics, `z_l`/`z_u` of the
        lower/upper total-input and rate rows, `z_bl`/`z_bu` of the lower/upper bounds on a (at `a_index`)."""
        require(getattr(self, "_result", None) is not None, "multipliers() needs a solved update first")
        r = self._result
        out = {k: np.array(getattr(r, k), dtype=float) for k in ("y", "z_l", "z_u", "z_bl", "z_bu")}
        for k in ("z_l", "z_u"):  # per N m (per N m of rate x T) of the unscaled rows: the QP's rows are / |D_a|
            out[k] = out[k] * self.row_scale
        return out

    def describe(self) -> dict:
        return {"kind": "constrained", "N": self.N, "q": self.q, "r1": self.r1, "r2": self.r2,
                "injection": self.injection, **self.bounds.describe(), "base_cutoff": self.base_cutoff,
                "solver": "piqp",
                "solver_tolerance": SOLVER_TOLERANCE}
