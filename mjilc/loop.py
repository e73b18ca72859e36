"""One closed-loop episode at the sample rate: PD (eq. 31) + inertia feed-forward (eq. 32) + learning inputs.

At each sample n (t[n] = n T), before the torque u[n] acts:

    y[n]    = x[n] + v[n]                                  measured output, v ~ N(0, sigma^2)   (eq. 30)
    e_c[n]  = r[n] + u_ilc[n] - y[n]                       (reference injection; e_c = r - y for torque)
    u_fb[n] = K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1])      PD, F(z) = K_P + K_D/T (z-1)/z       (eq. 31)
    u_ff[n] = J*/T^2 (r[n] - 2 r[n-1] + r[n-2])            F_f(z) = J*(z-1)^2/(T^2 z^2)         (eq. 32)
    u[n]    = u_fb[n] + u_ff[n] + u_fric[n] (+ u_ilc[n] for torque injection)

and u[n] is held (zero-order hold) over [t[n], t[n+1]). Initial conditions: the filters start from rest,
e_c[-1] = 0 and r[-1] = r[-2] = r[0] (the joint has been resting at r[0]); the plant starts at (r[0], 0).
e = r - y is the control error of eq. 3, the signal every learner sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, finite, require
from .params import ControllerParams
from .plants import Plant
from .reference import Reference

INJECTIONS = ("reference", "torque")
PAPER_NOISE_VARIANCE = 2.5e-5  # [rad^2], paper Section 6


@dataclass(frozen=True)
class Episode:
    """One trial. Every array has shape (N,), sampled at t[n] = n T before u[n] acts.

    t [s]; r reference, x true angle, y measured angle, e = r - y [rad]; velocity true x' [rad/s];
    u total torque, u_fb PD output, u_ff inertia feed-forward, u_fric friction feed-forward [N m];
    u_ilc the ILC input (a position [rad] for reference injection, a torque [N m] for torque injection).
    """

    t: np.ndarray
    r: np.ndarray
    x: np.ndarray
    y: np.ndarray
    e: np.ndarray
    velocity: np.ndarray
    u: np.ndarray
    u_fb: np.ndarray
    u_ff: np.ndarray
    u_fric: np.ndarray
    u_ilc: np.ndarray
    injection: str = "reference"

    @property
    def N(self) -> int:
        return int(self.t.size)

    @property
    def T(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def error_norm(self) -> float:
        """||r - x||_2 over the trial on the noise-free output (the paper's Fig. 4 metric) [rad]."""
        return float(np.linalg.norm(self.r - self.x))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in ARRAY_FIELDS}


ARRAY_FIELDS = ("t", "r", "x", "y", "e", "velocity", "u", "u_fb", "u_ff", "u_fric", "u_ilc")


def signal(name: str, value: np.ndarray | None, N: int) -> np.ndarray:
    """`value` as a float array of shape (N,) (zeros for None), or `ConfigError` naming `name`."""
    if value is None:
        return np.zeros(N)
    a = np.asarray(value, dtype=float)
    require(a.shape == (N,), f"{name} must have shape ({N},) to match the reference, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} has a non-finite value at index {int(np.argmin(np.isfinite(a)))}")
    return a


def measurement_noise(N: int, variance: float, seed: int | tuple[int, ...] | np.random.SeedSequence) -> np.ndarray:
    """v of eq. 30: N Gaussian samples of the given variance from `numpy.random.default_rng(seed)`."""
    var = finite("noise_variance", variance, "rad^2")
    require(var >= 0, f"noise_variance must be >= 0, got {var!r} rad^2")
    rng = np.random.default_rng(seed)
    v = rng.standard_normal(N)  # drawn even for variance 0, so a seed names one realisation at any level
    return math.sqrt(var) * v


def feedforward(r: np.ndarray, T: float, J_ff: float) -> np.ndarray:
    """Eq. 32 on r with r[-1] = r[-2] = r[0]: J*/T^2 (r[n] - 2 r[n-1] + r[n-2])."""
    ext = np.concatenate(([r[0], r[0]], r))
    return J_ff * (ext[2:] - 2 * ext[1:-1] + ext[:-2]) / (T * T)


def run_episode(
    plant: Plant,
    reference: Reference,
    *,
    controller: ControllerParams = ControllerParams(),
    ilc_input: np.ndarray | None = None,
    injection: str = "reference",
    friction_torque: np.ndarray | None = None,
    noise_variance: float = PAPER_NOISE_VARIANCE,
    seed: int | tuple[int, ...] | np.random.SeedSequence = 0,
    noise: np.ndarray | None = None,
) -> Episode:
    """Run one trial of `reference` on `plant` in closed loop (see the module docstring for the equations).

    ilc_input: u_ilc of shape (N,), entering at the PD's reference (`injection="reference"`, [rad]) or added
    to the torque (`"torque"`, [N m]). friction_torque: a friction feed-forward of shape (N,) [N m].
    The noise is `measurement_noise(N, noise_variance, seed)` unless an explicit `noise` (N,) is given.
    J* is `controller.J_ff`, or the plant's J (`plant.params.J`) when that is None.
    """
    if not isinstance(reference, Reference):
        raise ConfigError(f"reference must be an mjilc.reference.Reference, got {type(reference).__name__}")
    if not isinstance(controller, ControllerParams):
        raise ConfigError(f"controller must be a ControllerParams, got {type(controller).__name__}")
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    T = controller.T
    require(
        abs(reference.T - T) <= 1e-12 * T,
        f"reference sample time {reference.T!r} s differs from controller T = {T!r} s; build the reference at T",
    )
    N = reference.N
    r = reference.r
    u_ilc = signal("ilc_input", ilc_input, N)
    u_fric = signal("friction_torque", friction_torque, N)
    v = measurement_noise(N, noise_variance, seed) if noise is None else signal("noise", noise, N)
    J_ff = controller.J_ff if controller.J_ff is not None else plant.params.J
    u_ff = feedforward(r, T, J_ff)
    r_c = r + u_ilc if injection == "reference" else r
    u_open = u_ff + u_fric + (u_ilc if injection == "torque" else 0.0)

    x = np.empty(N)
    xd = np.empty(N)
    u_fb = np.empty(N)
    kp, kd_T = controller.kp, controller.kd / T
    step = plant.step
    plant.reset(float(r[0]), 0.0)
    pos, vel = plant.position, plant.velocity
    ec_prev = 0.0
    # The hot loop: plain floats (tolist) are several times cheaper to index than numpy scalars.
    for n, (rc_n, v_n, uo_n) in enumerate(zip(r_c.tolist(), v.tolist(), u_open.tolist())):
        x[n] = pos
        xd[n] = vel
        ec = rc_n - (pos + v_n)
        fb = kp * ec + kd_T * (ec - ec_prev)
        ec_prev = ec
        u_fb[n] = fb
        pos, vel = step(fb + uo_n, T)
    if not (np.all(np.isfinite(x)) and math.isfinite(pos)):
        raise FloatingPointError("the closed loop produced a non-finite state; check gains and sample time")
    y = x + v
    out = {
        "t": reference.t, "r": r, "x": x, "y": y, "e": r - y, "velocity": xd,
        "u": u_fb + u_open, "u_fb": u_fb, "u_ff": u_ff, "u_fric": u_fric, "u_ilc": u_ilc,
    }
    for a in out.values():
        a.setflags(write=False)
    return Episode(**out, injection=injection)
