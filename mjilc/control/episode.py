"""The episode record and the plain serial stepper of the closed loop (`mjilc.control.loop.run_episode` and
`mjilc.control.batch.run_episodes` are the entry points). One closed-loop episode at the sample rate: feedback (the PD of eq. 31, or any `mjilc.core.Controller`) +
feed-forward (eq. 32, or any `mjilc.core.FeedForward`) + learning inputs, on n joints.

At each sample n (t[n] = n T), before the torque u[n] acts:

    y[n]    = x[n] + v[n]                                  measured output, v ~ N(0, sigma^2)   (eq. 30)
              (an encoder: y[n] = q round((x[n] + v[n]) / q), `mjilc.model.sensors`, docs/sensors.md)
    e_c[n]  = r[n] + u_ilc[n] - y[n]                       (reference injection; e_c = r - y for torque)
    u_fb[n], u_I[n] = controller.step(e_c[n])              PD: K_P e_c[n] + (K_D/T)(e_c[n] - e_c[n-1]) (eq. 31)
    u_ff[n] = feedforward.torque(reference)[n]             eq. 32: J*/T^2 (r[n] - 2 r[n-1] + r[n-2])
    u[n]    = u_fb[n] + u_ff[n] + u_fric[n] (+ u_ilc[n] for torque injection)

and u[n] is held (zero-order hold) over [t[n], t[n+1]). The friction measurement of Section 3 is
u_p = u_fb - u_I + u_fric: the controller's feedback output less its integral part, plus the friction
feed-forward applied (the inertia feed-forward excluded); for the PD (u_I = 0) it is u_fb + u_fric.
Initial conditions: the filters start from rest, e_c[-1] = 0 and r[-1] = r[-2] = r[0] (the joint has been
resting at r[0]); the integral part is preloaded with `feedforward.integral_preload` (None: 0); the plant starts
at (r[0], 0). e = r - y is the control error of eq. 3, the signal every learner sees.

Shapes: (N,) for one joint, (N, n) for n joints (`Episode.as_2d` gives (N, n) always).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .feedforward import resolve
from ..errors import ConfigError, finite, require
from .feedback import ControllerParams
from .reference import Reference
from ..model.edge import joint_shape, joint_value, per_sample
from ..model.sensors import PAPER_NOISE_VARIANCE, check_sensor, measure, quantize

__all__ = ["ARRAY_FIELDS", "Episode", "INJECTIONS", "Injection", "PAPER_NOISE_VARIANCE", "measurement_noise",
           "serial_episode", "signal"]

Injection = Literal["reference", "torque"]
INJECTIONS: tuple[Injection, ...] = ("reference", "torque")


@dataclass(frozen=True)
class Episode:
    """One trial, sampled at t[n] = n T before u[n] acts. Arrays have shape (N,) for one joint, (N, n) for n.

    e = r - y, u = u_fb + u_ff + u_fric (+ u_ilc for torque injection), u_p = u_fb - u_I + u_fric (the friction
    measurement of Section 3). Built by `run_episode` (`Episode.assemble`), every array read-only.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s], always shape (N,).
    r : numpy.ndarray
        The reference [rad].
    x : numpy.ndarray
        The true angle [rad].
    y : numpy.ndarray
        The measured angle [rad].
    e : numpy.ndarray
        The error r - y [rad].
    velocity : numpy.ndarray
        The true velocity x' [rad/s].
    u : numpy.ndarray
        The total torque [N m].
    u_fb : numpy.ndarray
        The feedback output, integral part included [N m].
    u_ff : numpy.ndarray
        The model-based feed-forward [N m].
    u_fric : numpy.ndarray
        The friction feed-forward [N m].
    u_ilc : numpy.ndarray
        The ILC input: a position [rad] for reference injection, a torque [N m] for torque injection.
    u_I : numpy.ndarray
        The integral part of u_fb [N m] (0 for a PD).
    u_p : numpy.ndarray
        u_fb - u_I + u_fric, the friction measurement of Section 3 [N m].
    injection : {"reference", "torque"}, default "reference"
        Where u_ilc entered.

    Examples
    --------
    >>> import numpy as np
    >>> from mjilc import AnalyticJoint, run_episode
    >>> from mjilc.control.reference import paper
    >>> ep = run_episode(AnalyticJoint(), paper(0.01, duration=0.5), seed=0)
    >>> ep.N, ep.T, ep.n_joints, ep.as_2d("u").shape
    (50, 0.01, 1, (50, 1))
    >>> bool(np.array_equal(ep.e, ep.r - ep.y)), bool(np.array_equal(ep.u_p, ep.u_fb - ep.u_I + ep.u_fric))
    (True, True)
    >>> round(ep.error_norm, 4)  # ||r - x|| [rad], the paper's Fig. 4 metric
    0.1115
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
    u_I: np.ndarray
    u_p: np.ndarray
    injection: Injection = "reference"

    @property
    def N(self) -> int:
        """The number of samples N."""
        return int(self.t.size)

    @property
    def T(self) -> float:
        """The sample time T = t[1] - t[0] [s]."""
        return float(self.t[1] - self.t[0])

    @property
    def n_joints(self) -> int:
        """The number of joints n (1 for signals of shape (N,))."""
        return math.prod(self.x.shape[1:])  # (N,): one joint (the edge's shape, `mjilc.model.edge`), (N, n): n

    @classmethod
    def assemble(cls, reference: Reference, *, x: np.ndarray, velocity: np.ndarray, noise: np.ndarray,
                 u_fb: np.ndarray, u_I: np.ndarray, u_open: np.ndarray, u_ff: np.ndarray, u_fric: np.ndarray,
                 u_ilc: np.ndarray, injection: Injection, y: np.ndarray | None = None) -> "Episode":
        """The one Episode assembly of the closed loops (`run_episode`, `run_episodes`): y = x + v (or the
        sensor's reading `y`, e.g. an encoder's, docs/sensors.md), e = r - y, u = u_fb + u_open,
        u_p = u_fb - u_I + u_fric (Section 3), every array made read-only."""
        r = reference.r
        y = x + noise if y is None else y
        out = {
            "t": reference.t, "r": r, "x": x, "y": y, "e": r - y, "velocity": velocity,
            "u": u_fb + u_open, "u_fb": u_fb, "u_ff": u_ff, "u_fric": u_fric, "u_ilc": u_ilc, "u_I": u_I,
            "u_p": u_fb - u_I + u_fric,
        }
        for a in out.values():
            a.setflags(write=False)
        return cls(**out, injection=injection)

    def as_2d(self, name: str) -> np.ndarray:
        """The signal `name` with shape (N, n), whatever n (a view for n = 1)."""
        a = getattr(self, name)
        return a[:, None] if a.ndim == 1 else a  # (N, n) itself, not a copy or another view

    @property
    def error_norm(self) -> float:
        """||r - x|| over the trial and all joints (Frobenius; the 2-norm for one joint: the paper's Fig. 4
        metric) on the noise-free output [rad]."""
        return float(np.linalg.norm(self.r - self.x))

    @property
    def error_norms_per_joint(self) -> np.ndarray:
        """||r_j - x_j||_2 for each joint j, shape (n,) [rad]."""
        return np.linalg.norm(self.as_2d("r") - self.as_2d("x"), axis=0)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every signal by name (t, r, x, y, e, velocity, u, u_fb, u_ff, u_fric, u_ilc, u_I, u_p)."""
        return {k: getattr(self, k) for k in ARRAY_FIELDS}


ARRAY_FIELDS = ("t", "r", "x", "y", "e", "velocity", "u", "u_fb", "u_I", "u_ff", "u_fric", "u_p", "u_ilc")



def signal(name: str, value: Any, N: int, n: int = 1) -> np.ndarray:
    """`value` as a float array of shape (N,) for n = 1 or (N, n) (zeros for None), or `ConfigError` naming
    `name`. For several joints an (N,) value is not broadcast: every joint's signal is explicit."""
    shape = (N, *joint_shape(n))  # the edge's shape: (N,) for one joint (mjilc.model.edge)
    if value is None:
        return np.zeros(shape)
    a = np.asarray(value, dtype=float)
    require(a.shape == shape, f"{name} must have shape {shape} to match the reference, got {a.shape} (the plant "
                              f"has {n} joint(s))")
    if not np.all(np.isfinite(a)):
        where = np.argwhere(~np.isfinite(a))[0]  # (sample,) or (sample, joint)
        at = f"index {int(where[0])}" + "".join(f", joint {int(j)}" for j in where[1:])
        raise ConfigError(f"{name} has a non-finite value at {at}")
    return a


def measurement_noise(N: int, variance: Any, seed: int | tuple[int, ...] | np.random.SeedSequence,
                      n: int = 1) -> np.ndarray:
    """v of eq. 30 from `numpy.random.default_rng(seed)`: shape (N,) for n = 1, else (N, n) (row-major draws:
    one joint's N draws are the (N, 1) draws); `variance` [rad^2] a number or one per joint."""
    if np.ndim(variance) == 0:
        var = finite("noise_variance", variance, "rad^2")
        require(var >= 0, f"noise_variance must be >= 0, got {var!r} rad^2")
    else:
        var = np.asarray(variance, dtype=float)
        require(var.shape == (n,), f"noise_variance must be a number or {n} values (one per joint), got shape {var.shape}")
        require(bool(np.all(np.isfinite(var))) and bool(np.all(var >= 0)),
                f"noise_variance must be finite and >= 0 for every joint, got {variance!r} rad^2")
    rng = np.random.default_rng(seed)
    # drawn even for variance 0, so a seed names one realisation at any level; sqrt is correctly rounded
    # (IEEE 754), so np.sqrt of a number is math.sqrt's to the bit
    return (np.sqrt(var) * rng.standard_normal((N, n))).reshape((N, *joint_shape(n)))


def _initial_state(plant: Any, n: int) -> tuple[Any, Any]:
    """(q, qd) of a plant just reset, as the edge holds them (floats for one joint, `mjilc.model.edge`): its
    `position`/`velocity` if it has them (the single joint's plants), else the head of `state()`."""
    if hasattr(plant, "position") and hasattr(plant, "velocity"):
        return joint_value(plant.position, n), joint_value(plant.velocity, n)
    s = np.asarray(plant.state(), dtype=float).reshape(-1)
    require(s.size >= 2 * n, f"plant.state() must start with q and qd ({2 * n} values), got {s.size}")
    return joint_value(s[:n], n), joint_value(s[n:2 * n], n)


def serial_episode(
    plant: Any,
    reference: Reference,
    *,
    controller: Any = ControllerParams(),
    feedforward: Any = None,
    ilc_input: np.ndarray | None = None,
    injection: Injection = "reference",
    friction_feedforward: np.ndarray | None = None,
    noise_variance: Any = PAPER_NOISE_VARIANCE,
    seed: int | tuple[int, ...] | np.random.SeedSequence = 0,
    noise: np.ndarray | None = None,
    friction_torque: np.ndarray | None = None,
    sensor: Any = None,
) -> Episode:
    """One trial of `reference` on `plant` through the plant's own `step`, one sample at a time: the stepper of
    `run_episodes` for members that offer no fast stepper (`Plant.lockstep()` None), and the loop of the
    equations above written out plainly (call `mjilc.control.loop.run_episode`, which picks the stepper).

    controller: a `ControllerParams` (the paper's PD, a PID if ki > 0, with eq. 32 unless `feedforward` is given)
    or an `mjilc.core.Controller`; feedforward: an `mjilc.core.FeedForward` (default: eq. 32 with J* = `J_ff`
    for a `ControllerParams`, else `model_feedforward(plant)`, the plant's own model inverted). ilc_input: u_ilc, entering at the reference of the
    controller (`injection="reference"`, [rad]) or added to the torque (`"torque"`, [N m]).
    friction_feedforward: u_fric [N m] (`friction_torque` is its former name, still accepted).
    Signals have shape (N,) for one joint, (N, n) for n. The noise is `measurement_noise(N, noise_variance, seed, n)`
    unless an explicit `noise` is given. sensor: an `mjilc.model.sensors` sensor (None: `GaussianNoise(noise_variance)`,
    eq. 30); it replaces `noise_variance` (its Gaussian part's variance is drawn instead) and an encoder's reading
    y = q round((x + v)/q) is what the controller sees (docs/sensors.md).
    """
    if not isinstance(reference, Reference):
        raise ConfigError(f"reference must be an mjilc.control.reference.Reference, got {type(reference).__name__}")
    require(injection in INJECTIONS, f"injection must be one of {INJECTIONS}, got {injection!r}")
    if friction_torque is not None:
        require(friction_feedforward is None, "give friction_feedforward or its former name friction_torque, not both")
        friction_feedforward = friction_torque
    n = int(getattr(plant, "n_joints", 1))
    require(n >= 1, f"plant.n_joints must be >= 1, got {n}")
    require(reference.n_joints == n, f"the reference has {reference.n_joints} joint(s), the plant {n}; build the "
                                     "reference with one column per joint")
    ctl, ff = resolve(controller, feedforward, plant)
    T = finite("controller T", ctl.T, "s")
    require(
        abs(reference.T - T) <= 1e-12 * T,
        f"reference sample time {reference.T!r} s differs from controller T = {T!r} s; build the reference at T",
    )
    N = reference.N
    r = reference.r
    u_ilc = signal("ilc_input", ilc_input, N, n)
    u_fric = signal("friction_torque" if friction_torque is not None else "friction_feedforward",
                    friction_feedforward, N, n)
    quantum = None
    if sensor is not None:
        sensor = check_sensor(sensor)
        noise_variance, quantum = sensor.noise_variance(n), sensor.quanta(n)
    v = measurement_noise(N, noise_variance, seed, n) if noise is None else signal("noise", noise, N, n)
    u_ff = signal("feed-forward torque", ff.torque(reference, plant), N, n)
    preload = ff.integral_preload(reference, plant)
    r_c = r + u_ilc if injection == "reference" else r
    u_open = u_ff + u_fric + (u_ilc if injection == "torque" else 0.0)

    shape = r.shape
    x = np.empty(shape)
    xd = np.empty(shape)
    u_fb = np.empty(shape)
    u_I = np.empty(shape)
    step = plant.step
    ctl.reset(n, preload)
    ctl_step = ctl.step
    plant.reset(joint_value(r[0], n), joint_value(np.zeros(n), n))
    pos, vel = _initial_state(plant, n)
    # The hot loop over the edge's samples (mjilc.model.edge.per_sample): for one joint plain floats, several
    # times cheaper to compute with than NumPy scalars; for n joints (n,) rows. An encoder's reading is
    # q round((x + v)/q) (`quantize`, NumPy's round: half to even, as `_scalar_episode`'s Python round).
    q = None if quantum is None else joint_value(quantum, n)
    for i, (rc_i, v_i, uo_i) in enumerate(zip(per_sample(r_c, n), per_sample(v, n), per_sample(u_open, n))):
        x[i] = pos
        xd[i] = vel
        fb, ui = ctl_step(rc_i - (pos + v_i) if q is None else rc_i - quantize(pos + v_i, q))
        u_fb[i] = fb
        u_I[i] = ui
        pos, vel = step(fb + uo_i, T)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(pos))):
        raise FloatingPointError("the closed loop produced a non-finite state; check gains and sample time")
    y = None if quantum is None else measure(sensor, x, v)  # the readings the loop used, the same operations
    return Episode.assemble(reference, x=x, velocity=xd, noise=v, u_fb=u_fb, u_I=u_I, u_open=u_open, u_ff=u_ff,
                            u_fric=u_fric, u_ilc=u_ilc, injection=injection, y=y)
