"""The arm's controller pieces: a PID per joint from a stated design rule, the learner's inverse-dynamics
feed-forward, arm references (cosine out-and-back, quintic point-to-point) and the tool path error.

PID design rule (per joint j, docs/arm.md). Each joint is taken alone as the double integrator
m_j qdd_j = u_j with m_j = M̂(q0)_jj, the nominal model's inertia at the start pose, armature included (gravity
is the integral part's job, friction and coupling are disturbances). The continuous PID
u = kp e + ki ∫e + kd ė then gives the characteristic polynomial m s^3 + kd s^2 + kp s + ki, and placing its
roots at m (s + w)(s^2 + 2 zeta w s + w^2), bandwidth w_j [rad/s] and damping ratio zeta_j, gives

    kd_j = (1 + 2 zeta_j) m_j w_j,    kp_j = (1 + 2 zeta_j) m_j w_j^2,    ki_j = m_j w_j^3,

(zeta = 1: a triple pole at -w). The discrete PID of `mjilc.control.feedforward.PID` uses these gains at T. Whether
the *sampled* loop is stable is checked, not assumed: `sampled_spectral_radius` builds the exact discrete
closed loop of the arm linearised at q0 (the full M̂(q0) and the viscous damping, the plant discretised with
a zero-order hold at T, the PID's backward differences) and `design_pid` raises `ConfigError` when its
spectral radius is >= 1.

Feed-forward (`InverseDynamicsFeedForward`): the learner's nominal rigid body, a second MjModel compiled from
`ArmParams.with_model_error(mass_scale, payload)` without friction or damping, evaluated by `mujoco.mj_inverse`
along the reference, armature included:

    u_ff[n] = M̂(r[n]) r''[n] + ĉ(r[n], r'[n])        (+ ĝ(r[n]) only with gravity_in_feedforward),

and the PID's integral part is preloaded with ĝ(r[0]) (when gravity is left to it), so each trial starts at
rest in the same state. r'' is the reference's own acceleration (`ArmReference.acceleration`), else the
central difference of its velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm

from .feedforward import InverseDynamicsFeedForward  # noqa: F401 (re-exported: it moved to mjilc.control.feedforward)
from ..errors import ConfigError, finite, require
from .feedback import ControllerDesign
from .reference import Reference, out_and_back, paper, point_to_point, samples_in
from ..model.robot import ArmParams, forward_kinematics

__all__ = ["ARM_SAMPLE_TIME", "ARM_TRIAL_DURATION", "ArmReference", "DEFAULT_BANDWIDTH", "InverseDynamicsFeedForward", "PIDDesign",
           "ToolPathError", "cosine_reference", "default_amplitudes", "design_pid", "quintic_reference",
           "rotation_angle", "sampled_spectral_radius", "start_pose", "tool_path", "tool_path_error"]

ARM_SAMPLE_TIME = 0.01  # [s] T: 100 Hz, as the single joint
ARM_TRIAL_DURATION = 4.0  # [s]: N = 400 samples, N * 6 = 2400 <= 3000 (the lifted analysis stays dense-sized)
MAX_LIFTED = 3000  # N * n_joints bound of the next issue's dense lifted analysis
# [rad/s] w_j for every joint. PUMA 560: w T = 0.2, rho = 0.90 (40 rad/s is unstable at T = 10 ms). The two-link
# arm's joints are strongly coupled at "down" (eig of M^-1 diag(M) = 3.8 and 0.58), so its loop is unstable
# above ~15 rad/s: 10 rad/s, rho = 0.95 (docs/arm.md).
DEFAULT_BANDWIDTH = {"puma560": 20.0, "two_link": 10.0}
DEFAULT_DAMPING = 1.0  # zeta_j: a triple real pole at -w
DEFAULT_PERIOD = 2.0  # [s] of the cosine out-and-back (the paper's P)


# --- PID design -------------------------------------------------------------------------------------------

def _per_joint(name: str, value: Any, n: int, unit: str) -> np.ndarray:
    if np.ndim(value) == 0:
        return np.full(n, finite(name, value, unit))
    vals = [finite(f"{name}[{i}]", v, unit) for i, v in enumerate(np.asarray(value, dtype=object).ravel())]
    require(len(vals) == n, f"{name} has {len(vals)} values for {n} joints; give one per joint or a number")
    return np.array(vals)


def sampled_spectral_radius(M: np.ndarray, damping: np.ndarray, kp, kd, ki, T: float) -> float:
    """rho of the sampled closed loop: M q'' + D q' = u (the arm linearised about rest, D = diag(damping)),
    u held over each sample T, u[n] = kp e[n] + kd/T (e[n] - e[n-1]) + I[n], I[n] = I[n-1] + ki T e[n],
    e = -q (regulation). State (q, q', e[n-1], I[n-1]); < 1 means asymptotically stable."""
    n = M.shape[0]
    Kp, Kd, Ki = (np.diag(np.broadcast_to(np.asarray(k, dtype=float), (n,))) for k in (kp, kd, ki))
    Minv = np.linalg.inv(M)
    Ac = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), -Minv @ np.diag(damping)]])
    Bc = np.vstack([np.zeros((n, n)), Minv])
    E = expm(np.block([[Ac, Bc], [np.zeros((n, 3 * n))]]) * T)
    Ad, Bd = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n:]
    # e[n] = -q[n];  u[n] = -(Kp + Kd/T + Ki T) q[n] - Kd/T e[n-1] + I[n-1]
    Cq = np.hstack([np.eye(n), np.zeros((n, n))])
    Ku = -(Kp + Kd / T + Ki * T)
    Z = np.zeros((n, n))
    rows_x = np.hstack([Ad + Bd @ Ku @ Cq, Bd @ (-Kd / T), Bd])
    rows_e = np.hstack([-Cq, Z, Z])
    rows_i = np.hstack([-Ki * T @ Cq, Z, np.eye(n)])
    A = np.vstack([rows_x, rows_e, rows_i])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


PIDDesign = ControllerDesign  # former name of the arm's design (`design_pid` returns a `ControllerDesign`)


def _nominal_mass(params: ArmParams, q0: np.ndarray) -> np.ndarray:
    from ..plants.arm import MujocoArm

    return MujocoArm(params.name, params=params, friction="none").mass_matrix(q0)


def design_pid(params: ArmParams, q0, *, bandwidth: Any = None, damping_ratio: Any = DEFAULT_DAMPING,
               T: float = ARM_SAMPLE_TIME, kp: Any = None, kd: Any = None, ki: Any = None) -> ControllerDesign:
    """The `ControllerDesign` of the design rule (module docstring): gains for `params` (the learner's nominal table) at the start pose `q0` [rad];
    `bandwidth` None: `DEFAULT_BANDWIDTH` of the robot; `kp`, `kd`, `ki` (a number or one per joint) replace the
    rule's where given. Raises `ConfigError` when the
    sampled loop linearised at q0 is not stable (spectral radius >= 1)."""
    n = params.n_joints
    T = finite("controller.T", T, "s")
    require(T > 0, f"controller.T must be > 0, got {T!r} s")
    q0 = np.asarray(q0, dtype=float)
    M = _nominal_mass(params, q0)
    m = np.diag(M).copy()
    if bandwidth is None:
        bandwidth = DEFAULT_BANDWIDTH.get(params.name, 10.0)
    w = _per_joint("controller.bandwidth", bandwidth, n, "rad/s")
    z = _per_joint("controller.damping_ratio", damping_ratio, n, "")
    require(bool(np.all(w > 0)), f"controller.bandwidth must be > 0 rad/s per joint, got {w.tolist()}")
    require(bool(np.all(z > 0)), f"controller.damping_ratio must be > 0 per joint, got {z.tolist()}")
    gains = {"kp": (1 + 2 * z) * m * w * w, "kd": (1 + 2 * z) * m * w, "ki": m * w ** 3}
    for name, given in (("kp", kp), ("kd", kd), ("ki", ki)):
        if given is not None:
            gains[name] = _per_joint(f"controller.{name}", given, n, "")
    rho = sampled_spectral_radius(M, params.damping, gains["kp"], gains["kd"], gains["ki"], T)
    if not rho < 1.0:
        raise ConfigError(f"the PID (kp {np.round(gains['kp'], 4).tolist()}, kd {np.round(gains['kd'], 4).tolist()}, "
                          f"ki {np.round(gains['ki'], 4).tolist()}) makes the sampled loop of {params.name} at T = {T:g} s "
                          f"unstable (spectral radius {rho:.4g} >= 1); lower controller.bandwidth or the gains")
    tup = lambda a: tuple(float(x) for x in a)  # noqa: E731
    return ControllerDesign(kp=tup(gains["kp"]), kd=tup(gains["kd"]), T=T, ki=tup(gains["ki"]), inertia=tup(m),
                            bandwidth=tup(w), damping_ratio=tup(z), spectral_radius=rho)


# --- arm references ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ArmReference(Reference):
    """A joint-space reference (N, n) with its acceleration r'' [rad/s^2] (same shape), for the inverse-dynamics
    feed-forward."""

    acceleration: np.ndarray | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.acceleration is not None:
            a = np.array(self.acceleration, dtype=float)
            require(a.shape == self.r.shape and bool(np.all(np.isfinite(a))),
                    f"reference acceleration must be finite with shape {self.r.shape}, got {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, "acceleration", a)


def start_pose(params: ArmParams, pose: str | None = None) -> np.ndarray:
    """The named start pose: `pose`, else qn for the PUMA 560 and "down" (hanging) for the two-link arm."""
    return params.pose(pose if pose else ("qn" if "qn" in params.poses else "down"))


def default_amplitudes(params: ArmParams) -> np.ndarray:
    """Per-joint amplitudes [rad] that keep the PUMA 560 within its limits from qn (and the two-link arm's)."""
    return np.array([0.5, 0.4, 0.4, 0.8, 0.6, 1.0])[: params.n_joints]


def _check_limits(params: ArmParams, lo: np.ndarray, hi: np.ndarray, what: str) -> None:
    lim = params.limits
    for j in range(params.n_joints):
        if lo[j] < lim[j, 0] or hi[j] > lim[j, 1]:
            raise ConfigError(f"{what}: joint {j + 1} spans [{lo[j]:.4g}, {hi[j]:.4g}] rad, outside its limits "
                              f"[{lim[j, 0]:.4g}, {lim[j, 1]:.4g}] rad; reduce its amplitude or change the start pose")


def _robot_inputs(params: ArmParams, q0, amplitude, T) -> tuple[np.ndarray, np.ndarray, float]:
    n = params.n_joints
    T = finite("T", T, "s")
    require(T > 0, f"T must be > 0, got {T!r} s")
    q0 = _per_joint("reference start", q0, n, "rad")
    A = default_amplitudes(params) if amplitude is None else _per_joint("reference.amplitudes", amplitude, n, "rad")
    return q0, A, T


def cosine_reference(params: ArmParams, q0, *, amplitude: Any = None, period: float = DEFAULT_PERIOD,
                     duration: float = ARM_TRIAL_DURATION, T: float = ARM_SAMPLE_TIME) -> ArmReference:
    """The paper's out-and-back per joint: r_j = q0_j + A_j (1 - cos(2 pi t / P)) / 2 (`mjilc.control.reference.paper`
    with per-joint amplitudes and start), every velocity crossing zero at t = P/2, P, 3P/2, ...; the amplitudes
    A_j [rad] (default `default_amplitudes`) must keep every joint within its limits; with the acceleration
    A_j w^2 cos(w t) / 2 for the inverse-dynamics feed-forward."""
    q0, A, T = _robot_inputs(params, q0, amplitude, T)
    P = finite("period", period, "s")
    require(P > 0, f"period must be > 0, got {P!r} s")
    N = samples_in(finite("duration", duration, "s"), T)
    require(N * params.n_joints <= MAX_LIFTED, f"duration {duration!r} s gives N * n = {N * params.n_joints} > "
                                               f"{MAX_LIFTED}; shorten the trial (N = duration / T)")
    _check_limits(params, q0 + np.minimum(A, 0), q0 + np.maximum(A, 0), "reference")
    ref = paper(T, amplitude=A, period=P, duration=duration, start=q0)
    t = (np.arange(N) * T)[:, None]
    w = 2 * math.pi / P
    a = A * w * w * np.cos(w * t) / 2
    return ArmReference(T, ref.r, ref.velocity, "arm_cosine", {"robot": params.name, "start": q0.tolist(),
                                                               "amplitudes": A.tolist(), "period": P,
                                                               "duration": N * T}, acceleration=a)


def quintic_reference(params: ArmParams, q0, *, amplitude: Any = None, move_time: float = 1.0, dwell: float = 0.5,
                      T: float = ARM_SAMPLE_TIME) -> ArmReference:
    """Point to point and back per joint (`mjilc.control.reference.point_to_point` with per-joint moves and start): rest
    `dwell`, a quintic (minimum-jerk) move by A_j in `move_time`, rest, the move back, rest (3 dwell + 2 move_time
    in all); zero velocity and acceleration at the ends."""
    q0, A, T = _robot_inputs(params, q0, amplitude, T)
    tm = finite("move_time", move_time, "s")
    tw = finite("dwell", dwell, "s")
    require(tm > 0, f"move_time must be > 0, got {tm!r} s")
    require(tw >= 0, f"dwell must be >= 0, got {tw!r} s")
    N = samples_in(3 * tw + 2 * tm, T, "3 dwell + 2 move_time")
    require(N * params.n_joints <= MAX_LIFTED, f"3 dwell + 2 move_time gives N * n = {N * params.n_joints} > {MAX_LIFTED}; "
                                               "shorten the trial")
    _check_limits(params, q0 + np.minimum(A, 0), q0 + np.maximum(A, 0), "reference")
    ref = point_to_point(T, distance=A, move_time=tm, dwell=tw, start=q0)
    _, _, dds = out_and_back(T, tm, tw)
    return ArmReference(T, ref.r, ref.velocity, "arm_quintic",
                        {"robot": params.name, "start": q0.tolist(), "amplitudes": A.tolist(), "move_time": tm,
                         "dwell": tw}, acceleration=A * dds[:, None])


# --- the tool path ---------------------------------------------------------------------------------------------

def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle [rad] of Ra^T Rb, by atan2 of its skew and symmetric parts (accurate near 0)."""
    R = Ra.T @ Rb
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = 0.5 * (np.trace(R) - 1.0)
    return float(math.atan2(s, c))


def tool_path(params: ArmParams, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool positions (N, 3) [m] and rotations (N, 3, 3) along joint angles q (N, n), by the DH product."""
    q = np.asarray(q, dtype=float)
    out = [forward_kinematics(params, qi) for qi in q]
    return np.array([p for p, _ in out]), np.array([R for _, R in out])


@dataclass(frozen=True)
class ToolPathError:
    """The industrial metric of one trial: position ||p_ref - p|| [m] and orientation angle of R_ref^T R [rad]
    at every sample (shape (N,)), and their maxima and RMS values."""

    position: np.ndarray
    angle: np.ndarray

    @property
    def max_position(self) -> float:
        return float(self.position.max())

    @property
    def rms_position(self) -> float:
        return float(np.sqrt(np.mean(self.position ** 2)))

    @property
    def max_angle(self) -> float:
        return float(self.angle.max())

    @property
    def rms_angle(self) -> float:
        return float(np.sqrt(np.mean(self.angle ** 2)))

    def summary(self) -> dict:
        return {"max_position_m": self.max_position, "rms_position_m": self.rms_position,
                "max_angle_rad": self.max_angle, "rms_angle_rad": self.rms_angle}


def tool_path_error(params: ArmParams, r: np.ndarray, x: np.ndarray) -> ToolPathError:
    """The tool path error between the reference joint angles r and the true ones x (each (N, n))."""
    p_ref, R_ref = tool_path(params, r)
    p, R = tool_path(params, x)
    return ToolPathError(np.linalg.norm(p_ref - p, axis=1), np.array([abs(rotation_angle(a, b))
                                                                       for a, b in zip(R_ref, R)]))
