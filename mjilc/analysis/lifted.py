"""The friction-free loop as a linear system: its state-space model, Markov parameters and lifted matrices.

The one place where the loop's model lives; `mjilc.learning.ilc` (norm-optimal ILC's G) and `mjilc.analysis`
(convergence criteria) both build on it, and `mjilc.analysis.guard` applies it matrix-free.

With f_c = 0 and no noise the loop of `mjilc.control.loop` is linear: x = T_r r + T_u u (paper eq. 1, lifted), with
x sampled at t = nT before u[n] acts, so T_u is strictly lower triangular. It is built from the loop's own
discrete dynamics: the ZOH discretisation (A_p, B_p) of 1/(J s^2 + f_v s) with state p = (x, x'), the PD
(eq. 31) with its memory q[n] = e_c[n-1], and for T_r the feed-forward (eq. 32) with memory r[n-1], r[n-2].

Reference injection (e_c = u - x):  u_tot = (K_P + K_D/T)(u - x) - (K_D/T) q,   q' = u - x
Torque injection    (e_c = -x):     u_tot = -(K_P + K_D/T) x - (K_D/T) q + u,   q' = -x
p' = A_p p + B_p u_tot. State z = (x, x', q); x = C z with C = (1, 0, 0); z[0] = 0.

T_u is Toeplitz, hence persymmetric: T_u' = J T_u J with J the time reversal, so `LoopModel.apply_transpose`
is the same O(N) filter run backwards in time. One axis of an arm under its own PID is `axis_loop_model`; the
coupled arm linearised along a trial is `mjilc.analysis.linearised.LinearisedLoop`, with the same `apply` /
`apply_transpose` interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, toeplitz
from scipy.signal import lfilter, ss2tf

from ..errors import finite, require
from ..control.loop import INJECTIONS
from ..control.feedback import ControllerParams
from ..model.joint import JointParams

DENSE_MAX_N = 16384  # largest N for which an N x N float64 matrix (G, error_map) is formed: 8 N^2 B = 2 GiB


def state_space(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of a single-input single-output model as float arrays of shapes (n, n), (n,), (n,)."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    require(A.ndim == 2 and A.shape == (n, n), f"A must be a square (n, n) matrix, got shape {A.shape}")
    B = np.asarray(B, dtype=float).reshape(-1)
    C = np.asarray(C, dtype=float).reshape(-1)
    require(B.shape == (n,), f"B must have n = {n} entries (a single input), got {B.size}")
    require(C.shape == (n,), f"C must have n = {n} entries (a single output), got {C.size}")
    for name, X in (("A", A), ("B", B), ("C", C)):
        require(bool(np.all(np.isfinite(X))), f"{name} has non-finite entries")
    return A, B, C


def require_dense_size(N: int, what: str) -> None:
    require(N <= DENSE_MAX_N,
            f"{what} would be a dense {N} x {N} matrix ({8 * N * N / 1e9:.3g} GB); it is formed only for "
            f"N <= {DENSE_MAX_N}; the riccati solver never needs it (use apply_G(v) for G v)")


def markov_parameters(A, B, C, N: int) -> np.ndarray:
    """h[0..N-1] with h[0] = 0 and h[k] = C A^{k-1} B: the first column of the lifted G."""
    A, B, C = state_space(A, B, C)
    h = np.zeros(N)
    z = B.copy()
    for k in range(1, N):
        h[k] = C @ z
        z = A @ z
    return h


def lifted_matrix(A, B, C, N: int) -> np.ndarray:
    """G (N x N) of z[n+1] = A z[n] + B u[n], y[n] = C z[n], z[0] = 0: G[i, j] = C A^{i-j-1} B (i > j), else 0."""
    require_dense_size(N, "G")
    return toeplitz(markov_parameters(A, B, C, N), np.zeros(N))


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
        return markov_parameters(self.A, self.B, self.C, N)

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) of T_u(z) = C (zI - A)^{-1} B in powers of z^-1, as `scipy.signal.lfilter` takes them."""
        num, den = ss2tf(self.A, self.B[:, None], self.C[None, :], np.zeros((1, 1)))
        return num[0], den

    def apply(self, u: np.ndarray) -> np.ndarray:
        """T_u u along axis 0 (any trailing axes), in O(N): the model run as a recursive filter from rest."""
        num, den = self.transfer_function()
        return lfilter(num, den, np.asarray(u, dtype=float), axis=0)

    def apply_transpose(self, v: np.ndarray) -> np.ndarray:
        """T_u' v along axis 0 in O(N): T_u is Toeplitz, so T_u' = J T_u J (J reverses time)."""
        v = np.asarray(v, dtype=float)
        return self.apply(v[::-1])[::-1]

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


def axis_learner_size(T: object, N: object, n_joints: object, who: str) -> tuple[float, int]:
    """(T, N) of a single-axis learner (`who`) checked: T > 0 finite [s], N an integer >= 2 samples, n_joints 1
    (an arm runs one per axis, `mjilc.learning.per_axis.PerAxisILC`). Shared by `ConstrainedILC`, `GradientILC`
    and `ModelFreeILC`."""
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s")
    require(isinstance(N, (int, np.integer)) and not isinstance(N, bool) and N >= 2,
            f"N must be an integer >= 2 samples, got {N!r}")
    require(n_joints == 1, f"{who} is one axis, got n_joints = {n_joints!r}; for an arm build one per axis on "
                           "that axis's loop model (mjilc.learning.per_axis.PerAxisILC)")
    return T, int(N)


def pd_loop_model(model: JointParams, controller: ControllerParams | None, injection: str, T: float, *,
                  who: str) -> tuple[ControllerParams, LoopModel]:
    """(controller, `loop_model`) of the single joint's PD loop that a model-based learner (`who`) is built on,
    after checking the design it assumes: `model` a `JointParams`, `controller` a `ControllerParams` (None: the
    paper's PD at T) with ki = 0 (the loop model is the PD's, eq. 31) and controller.T = T (to 1e-12 relative),
    `injection` one of `INJECTIONS`. Each refusal is one `ConfigError` line naming `who`, the value and the fix.
    Shared by `mjilc.learning.constrained.ConstrainedILC` and `mjilc.learning.gradient` (their one validation)."""
    T = finite("T", T, "s")
    require(isinstance(model, JointParams), f"{who}: model must be a JointParams (the learner's joint), got "
                                            f"{type(model).__name__}")
    controller = ControllerParams(T=T) if controller is None else controller
    require(isinstance(controller, ControllerParams), f"{who}: controller must be a ControllerParams (the paper's "
                                                      f"PD), got {type(controller).__name__}")
    require(controller.ki == 0, f"{who}'s loop model is the PD's; controller.ki = {controller.ki!r} N m/(rad s) is "
                                "not supported; use ki = 0")
    require(abs(controller.T - T) <= 1e-12 * T, f"{who}: controller.T = {controller.T!r} s differs from T = {T!r} "
                                                "s; give the loop's sample time")
    require(injection in INJECTIONS, f"{who}: injection must be one of {INJECTIONS}, got {injection!r}")
    return controller, loop_model(model, controller, injection)


def delayed_loop_model(params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
                       injection: str = "reference", delay: int = 0) -> LoopModel:
    """`loop_model` with an actuator delay of `delay` samples (docs/disturbances.md): the torque u[n] the PD asks
    for acts over sample n + delay. State (x, x', q, w_1 ... w_delay), w_i = u[n - i]; the plant is driven by
    w_delay, w_1 <- u[n] = -g0 x - g1 q + b a (b = g0 for reference injection, 1 for torque), w_{i+1} <- w_i.
    delay = 0 is `loop_model` itself."""
    base = loop_model(params, controller, injection)
    d = int(delay)
    require(d >= 0, f"delay must be >= 0 samples, got {delay!r}")
    if d == 0:
        return base
    T = controller.T
    Ap, Bp = plant_zoh(params, T)
    g0, g1 = controller.kp + controller.kd / T, controller.kd / T
    n = 3 + d
    A = np.zeros((n, n))
    A[:2, :2] = Ap
    A[:2, n - 1] = Bp  # the plant is driven by w_delay = u[n - delay]
    A[2, 0] = -1.0  # q <- e_c[n] = -x (+ a with reference injection, in B)
    A[3, 0], A[3, 2] = -g0, -g1  # w_1 <- u[n]
    for i in range(4, n):
        A[i, i - 1] = 1.0
    B = np.zeros(n)
    B[2] = 1.0 if injection == "reference" else 0.0
    B[3] = g0 if injection == "reference" else 1.0
    C = np.zeros(n)
    C[0] = 1.0
    return LoopModel(A, B, C, T, injection)


def axis_loop_model(inertia: float, damping: float, kp: float, kd: float, ki: float, T: float,
                    injection: str = "reference") -> LoopModel:
    """One axis alone under its own discrete PID (`mjilc.control.feedforward.PID`), friction-free: the map from the ILC
    input to x, what a per-axis ILC of an arm assumes (docs/arm-learning.md).

    The joint m x'' = u - d x' (m = `inertia` [kg m^2], d = `damping` [N m s/rad]) held over T (exact ZOH,
    `plant_zoh`), state z = (δx, δx', δe_c[n-1], δI[n-1]):

        δe_c[n] = δu[n] - δx[n]                           (reference injection; δe_c = -δx for torque)
        δu_fb[n] = g0 δe_c[n] - g1 δe_c[n-1] + δI[n-1],   g0 = kp + kd/T + ki T,  g1 = kd/T
        δI[n]   = δI[n-1] + ki T δe_c[n]

    For ki = 0 it is the PD loop of `loop_model` with one more (inert) state.
    """
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    Ap, Bp = plant_zoh(JointParams(J=float(inertia), fc=0.0, fv=float(damping)), T)
    g0, g1, gi = kp + kd / T + ki * T, kd / T, ki * T
    A = np.zeros((4, 4))
    A[:2, :2] = Ap - np.outer(Bp, [g0, 0.0])
    A[:2, 2] = -Bp * g1
    A[:2, 3] = Bp
    A[2, 0] = -1.0
    A[3, 0] = -gi
    A[3, 3] = 1.0
    if injection == "reference":
        B = np.concatenate((Bp * g0, [1.0, gi]))
    else:
        B = np.concatenate((Bp, [0.0, 0.0]))
    return LoopModel(A, B, np.array([1.0, 0.0, 0.0, 0.0]), T, injection)


def total_input_row(kp: float, kd: float, ki: float, T: float, injection: str, states: int) -> tuple[np.ndarray, float]:
    """(D_z, D_a): the change of the total plant input, du[n] = D_z dz[n] + D_a v[n], in the state dz of
    `loop_model` (states = 3: z = (x, x', e_c[n-1])) or `axis_loop_model` (states = 4: + I[n-1]) and the ILC
    input's change v. From u_fb[n] = g0 e_c[n] - g1 e_c[n-1] + I[n-1] with e_c[n] = v[n] - x[n] (reference
    injection) or -x[n] (torque injection, u = u_fb + v): D_z = (-g0, 0, -g1[, 1]), g0 = kp + kd/T + ki T,
    g1 = kd/T; D_a = g0 (reference) or 1 (torque). The feed-forward does not change with v."""
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    require(states in (3, 4) and (states == 4 or ki == 0), f"states must be 3 (the PD loop, ki = 0) or 4 (the "
                                                          f"PID axis), got {states!r} with ki = {ki!r}")
    g0, g1 = kp + kd / T + ki * T, kd / T
    D_z = np.array([-g0, 0.0, -g1, 1.0][:states])
    return D_z, (g0 if injection == "reference" else 1.0)


def lifted_tu(N: int, *, params: JointParams = JointParams(), controller: ControllerParams = ControllerParams(),
              injection: str = "reference") -> np.ndarray:
    """T_u (N x N): lower-triangular Toeplitz of the Markov parameters, zero diagonal."""
    m = loop_model(params, controller, injection)
    return lifted_matrix(m.A, m.B, m.C, N)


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


__all__ = ["axis_learner_size", "delayed_loop_model", "DENSE_MAX_N", "LoopModel", "axis_loop_model", "lifted_matrix", "lifted_tr", "lifted_tu", "loop_model", "markov_parameters",
           "pd_loop_model", "plant_zoh", "state_space", "require_dense_size",
           "total_input_row"]
