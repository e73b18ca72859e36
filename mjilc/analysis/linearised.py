"""The coupled loop's lifted model: the arm in closed loop linearised along the reference (docs/arm-learning.md).

Nominal trial: the arm (an `mjilc.plants.MujocoArm`) runs the reference once in closed loop with no ILC input and
no noise (`mjilc.control.loop.run_episode`); the torque of each sample, u[n], is recorded. Along it, every physics step
s -> s' of MuJoCo (state s = (q, qd), 2n values) is linearised by `mujoco.mjd_transitionFD` (centred finite
differences) into δs' = A δs + B δτ; a sample's substeps compose into

    δs[n+1] = Ad[n] δs[n] + Bd[n] δτ[n],    Ad[n] = A_m ... A_1,   Bd[n] = sum_i A_m ... A_{i+1} B_i

(τ held over the sample). The PID of `mjilc.control.feedforward.PID` in deviations, with the ILC input δu entering at
the reference (e_c = r + u - y, noise-free y = x):

    δe[n] = δu[n] - δq[n],   δτ[n] = G0 δe[n] - G1 δe[n-1] + δI[n-1],   δI[n] = δI[n-1] + Ki T δe[n],
    G0 = Kp + Kd/T + Ki T,   G1 = Kd/T     (diagonal, per joint)

(for torque injection δe = -δq and δτ gets + δu). With z = (δq, δqd, δe[n-1], δI[n-1]) (4n values),
z[n+1] = F[n] z[n] + H[n] δu[n], δx[n] = δq[n] = C z[n], z[0] = 0, and the lifted LTV model is

    T_u[(i, :), (j, :)] = C F[i-1] ... F[j+1] H[j]   (i > j),   0 otherwise     (N n x N n),

indexed sample-major: entry i n + a is sample i, joint a, the C-order flattening of an (N, n) array. It is a
first-order model: the response to a small δu is T_u δu + O(|δu|^2); exact when the closed loop is linear.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from ..errors import require
from .guard import IterationMap, decide
from .lifted import require_dense_size
from ..control.loop import run_episode

__all__ = ["FD_EPS", "LinearisedLoop", "guard_ltv", "linearise", "ltv_iteration_map", "predicted_errors", "sample_maps"]

FD_EPS = 1e-4  # mjd_transitionFD step [rad, rad/s, N m]: centred, truncation O(eps^2), rounding O(1e-16 / eps)


def sample_maps(model: mujoco.MjModel, data: mujoco.MjData, torques: np.ndarray, substeps: int,
                *, eps: float = FD_EPS) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of shapes (N, 2n, 2n), (N, 2n, n): the linearised sample maps along the trajectory that `data`
    (at its initial state) follows under the held torques (N, n). `data` is advanced to the trial's end."""
    N, n = torques.shape
    nx = 2 * model.nv + model.na
    require(nx == 2 * n and model.nu == n, f"the model must have 2n = {2 * n} states and n actuators")
    Ad = np.empty((N, nx, nx))
    Bd = np.empty((N, nx, n))
    A = np.empty((nx, nx))
    B = np.empty((nx, n))
    for k in range(N):
        data.ctrl[:] = torques[k]
        Phi = np.eye(nx)
        Gam = np.zeros((nx, n))
        for _ in range(substeps):
            mujoco.mjd_transitionFD(model, data, eps, True, A, B, None, None)
            Phi = A @ Phi
            Gam = A @ Gam + B
            mujoco.mj_step(model, data)
        Ad[k], Bd[k] = Phi, Gam
    return Ad, Bd


@dataclass(frozen=True)
class LinearisedLoop:
    """The closed loop linearised along a nominal trial (module docstring): per-sample (F, H) and T_u.

    F (N, 4n, 4n), H (N, 4n, n); `tu` the dense T_u (N n x N n, sample-major); `x0` the nominal trial's x
    (N, n) [rad]; `injection`."""

    F: np.ndarray
    H: np.ndarray
    tu: np.ndarray
    x0: np.ndarray
    injection: str

    @property
    def N(self) -> int:
        return int(self.F.shape[0])

    @property
    def n(self) -> int:
        return int(self.H.shape[2])

    def apply(self, u: np.ndarray) -> np.ndarray:
        """T_u u for u of shape (N, n) (or (N, n, k): columns), along the time axis."""
        u = np.asarray(u, dtype=float)
        batch = u.shape[2:]
        flat = u.reshape(self.N * self.n, -1)
        return (self.tu @ flat).reshape(self.N, self.n, *batch)

    def apply_transpose(self, v: np.ndarray) -> np.ndarray:
        """T_u' v for v of shape (N, n) (or (N, n, k)): the same interface as `mjilc.analysis.lifted.LoopModel`."""
        v = np.asarray(v, dtype=float)
        batch = v.shape[2:]
        return (self.tu.T @ v.reshape(self.N * self.n, -1)).reshape(self.N, self.n, *batch)

    apply_t = apply_transpose  # former name, kept as an alias


def _closed_loop(Ad: np.ndarray, Bd: np.ndarray, kp, kd, ki, T: float, injection: str
                 ) -> tuple[np.ndarray, np.ndarray]:
    N, nx, n = Bd.shape
    Kp, Kd, Ki = (np.broadcast_to(np.asarray(k, dtype=float), (n,)) for k in (kp, kd, ki))
    G0, G1, GI = np.diag(Kp + Kd / T + Ki * T), np.diag(Kd / T), np.diag(Ki * T)
    Cq = np.hstack([np.eye(n), np.zeros((n, n))])
    F = np.zeros((N, 4 * n, 4 * n))
    H = np.zeros((N, 4 * n, n))
    for k in range(N):
        B = Bd[k]
        F[k, :nx, :nx] = Ad[k] - B @ G0 @ Cq
        F[k, :nx, nx:nx + n] = -B @ G1
        F[k, :nx, nx + n:] = B
        F[k, nx:nx + n, :nx] = -Cq
        F[k, nx + n:, :nx] = -GI @ Cq
        F[k, nx + n:, nx + n:] = np.eye(n)
        if injection == "reference":
            H[k, :nx] = B @ G0
            H[k, nx:nx + n] = np.eye(n)
            H[k, nx + n:] = GI
        else:
            H[k, :nx] = B
    return F, H


def _lift(F: np.ndarray, H: np.ndarray) -> np.ndarray:
    N, m, n = H.shape
    tu = np.zeros((N * n, N * n))
    for j in range(N - 1):
        w = H[j]
        for i in range(j + 1, N):
            tu[i * n:(i + 1) * n, j * n:(j + 1) * n] = w[:n]
            if i + 1 < N:
                w = F[i] @ w
    return tu


def linearise(plant: Any, reference: Any, *, controller: Any, feedforward: Any = None,
              injection: str = "reference", eps: float = FD_EPS) -> LinearisedLoop:
    """T_u of `plant` (a `MujocoArm`: its `model`, `data`, `substeps`) in closed loop with the PID `controller`
    (kp, kd, ki per joint, T) and `feedforward`, linearised along `reference` (module docstring)."""
    N, n = reference.N, plant.n_joints
    require_dense_size(N * n, "the arm's dense lifted T_u")
    ep = run_episode(plant, reference, controller=controller, feedforward=feedforward, noise_variance=0.0)
    plant.reset(np.atleast_1d(reference.r[0]).astype(float), np.zeros(n))
    Ad, Bd = sample_maps(plant.model, plant.data, ep.as_2d("u"), plant.substeps(controller.T), eps=eps)
    F, H = _closed_loop(Ad, Bd, controller.kp, controller.kd, controller.ki, controller.T, injection)
    return LinearisedLoop(F, H, _lift(F, H), ep.as_2d("x").copy(), injection)


def ltv_iteration_map(ilc: Any, loop: LinearisedLoop) -> IterationMap:
    """M = Q(I - L T_u) of a per-joint `ConventionalILC` on the lifted LTV loop, for `mjilc.analysis.guard.decide`."""
    return IterationMap(shape=(loop.N, loop.n), apply_tu=loop.apply, apply_tu_t=loop.apply_transpose,
                        apply_q=ilc.q_filter, apply_l=ilc.l_apply,
                        apply_l_t=lambda v: ilc.l_apply(np.asarray(v)[::-1])[::-1],
                        frozen=np.zeros((loop.N, loop.n), dtype=bool))


def guard_ltv(ilc: Any, loop: LinearisedLoop, **kw):
    """The guard's report (sigma_max, and the dense spectral radius up to its size bound) on the LTV loop."""
    return decide(ltv_iteration_map(ilc, loop), **kw)


def predicted_errors(update: Any, loop: LinearisedLoop, e0: np.ndarray, iterations: int) -> np.ndarray:
    """||e_k|| predicted by the linear model for k = 0 .. iterations-1: e_k = e_0 - T_u u_k with
    u_{k+1} = update(u_k, e_k) (any ILC update on (N, n) arrays), u_0 = 0; e0 (N, n) the measured e of trial 0
    on the noise-free plant [rad]."""
    e0 = np.asarray(e0, dtype=float)
    u = np.zeros_like(e0)
    out = []
    for _ in range(iterations):
        e = e0 - loop.apply(u)
        out.append(float(np.linalg.norm(e)))
        u = np.asarray(update(u, e), dtype=float)
    return np.array(out)
