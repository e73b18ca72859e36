"""Stability of the feedback loop before anything is simulated.

Without friction and noise the PD loop of `mjilc.control.loop` (eq. 31) on the joint J x'' = u - f_v x' (eq. 28
with f_c = 0) is the linear system z[n+1] = A z[n] + B v[n] of `mjilc.analysis.lifted.loop_model`, with state
z = (x, x', q) (q = e_c[n-1], the PD's memory). Its closed-loop poles are the eigenvalues of A; the loop is
stable iff every pole lies inside the unit circle. The feed-forward (eq. 32), the ILC input and the noise
enter as inputs and cannot change the poles; Coulomb friction is a bounded, dissipative torque, so a loop
that is unstable without it diverges from any small error, and one that is stable with f_c = 0 is the
loop the paper tunes (docs/faults.md).

With an integral gain K_I (the PID of `mjilc.control.feedforward`, u_I[n] = u_I[n-1] + K_I T e_c[n]) the state
gains u_I[n-1]; `closed_loop_matrix` builds that case from the same ZOH plant.

An actuator delay of d samples (`[plant] delay`, docs/disturbances.md: the torque asked for at sample n acts
over sample n + d) adds the d torques in flight, u[n-1] ... u[n-d], to the state (`delayed_loop_matrix`). With
the paper's PD the loop is stable for d <= 1 and unstable from d = 2 (largest pole 1.10); `check_loop` refuses
an unstable delay naming the largest stable one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..control.feedback import ControllerParams
from ..model.joint import JointParams

__all__ = ["LoopPoles", "closed_loop_matrix", "delayed_loop_matrix", "loop_poles", "check_loop",
           "largest_stable_delay"]

MAX_DELAY = 1000  # samples: the largest delay `largest_stable_delay` searches (far beyond any stable one)

MARGIN = 1e-9  # |z| <= 1 + MARGIN counts as on the circle: a PD with K_P = 0 has an exact pole at z = 1


@dataclass(frozen=True)
class LoopPoles:
    """The closed-loop poles of the friction-free loop and the largest modulus among them."""

    poles: np.ndarray
    radius: float

    @property
    def stable(self) -> bool:
        return self.radius <= 1.0 + MARGIN


def closed_loop_matrix(params: JointParams, controller: ControllerParams, ki: float = 0.0) -> np.ndarray:
    """A of the regulation loop (no input): `loop_model(...).A` for K_I = 0, else with the state u_I[n-1] added.

    Raises `FloatingPointError` if the discretisation of the plant is not finite (e.g. J = 1e-300)."""
    from .lifted import loop_model

    with np.errstate(over="raise", invalid="raise", divide="raise"):  # underflow to 0 is exact enough
        try:
            A = loop_model(params, controller).A
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise FloatingPointError(str(exc)) from None
    if not np.all(np.isfinite(A)):
        raise FloatingPointError("non-finite closed-loop matrix")
    if ki == 0.0:
        return A
    # u = (K_P + K_D/T + K_I T) e - (K_D/T) q + u_I[n-1], e = -x; u_I[n] = u_I[n-1] + K_I T e
    T = controller.T
    from .lifted import plant_zoh

    Ap, Bp = plant_zoh(params, T)
    kit = ki * T
    A4 = np.zeros((4, 4))
    A4[:3, :3] = A
    A4[:2, 0] -= Bp * kit
    A4[:2, 3] = Bp
    A4[3, 0] = -kit
    A4[3, 3] = 1.0
    return A4


def delayed_loop_matrix(params: JointParams, controller: ControllerParams, delay: int, ki: float = 0.0) -> np.ndarray:
    """A of the regulation loop whose torque acts `delay` samples late (module docstring): the state is that of
    `closed_loop_matrix` followed by the torques in flight w_i = u[n-i], i = 1 ... delay; the plant is driven by
    w_delay instead of u[n], and w_1 <- u[n], w_{i+1} <- w_i. delay = 0 is `closed_loop_matrix` itself."""
    A0 = closed_loop_matrix(params, controller, ki)
    d = int(delay)
    if d == 0:
        return A0
    from .lifted import plant_zoh

    Ap, Bp = plant_zoh(params, controller.T)
    m = A0.shape[0]
    # the loop's own torque u[n] = K s[n] (s the loop state): read off A0, whose plant rows are Ap + Bp K
    K = np.zeros(m)
    K[:2] = np.linalg.lstsq(Bp.reshape(2, 1), (A0[:2, :2] - Ap), rcond=None)[0].ravel()
    K[2:] = np.linalg.lstsq(Bp.reshape(2, 1), A0[:2, 2:], rcond=None)[0].ravel()
    A = np.zeros((m + d, m + d))
    A[:m, :m] = A0
    A[:2, :m] -= np.outer(Bp, K)  # the plant no longer sees u[n] ...
    A[:2, m + d - 1] = Bp  # ... but w_d = u[n-d]
    A[m, :m] = K  # w_1 <- u[n]
    for i in range(1, d):
        A[m + i, m + i - 1] = 1.0  # w_{i+1} <- w_i
    return A


def loop_poles(params: JointParams, controller: ControllerParams, ki: float = 0.0, *, delay: int = 0) -> LoopPoles:
    """Eigenvalues of `closed_loop_matrix` (with `delay` samples of actuator delay: `delayed_loop_matrix`) and
    their largest modulus."""
    poles = np.linalg.eigvals(delayed_loop_matrix(params, controller, delay, ki))
    return LoopPoles(poles, float(np.max(np.abs(poles))))


def largest_stable_delay(params: JointParams, controller: ControllerParams, ki: float = 0.0) -> int | None:
    """The largest d such that the loop is stable with every delay 0 ... d samples, or None if d = 0 is not."""
    last = None
    for d in range(MAX_DELAY + 1):
        if not loop_poles(params, controller, ki, delay=d).stable:
            return last
        last = d
    return last


def _stable_kp_bound(params: JointParams, controller: ControllerParams, ki: float) -> float | None:
    """The largest K_P below controller.kp at which the loop is stable (same K_D, T), or None if none is."""
    from dataclasses import replace

    def stable(kp: float) -> bool:
        try:
            return loop_poles(params, replace(controller, kp=kp), ki).stable
        except FloatingPointError:
            return False

    hi = controller.kp
    lo = None
    for i in range(1, 80):
        trial = hi * 2.0**-i
        if stable(trial):
            lo = trial
            break
    if lo is None:
        return None
    for _ in range(30):  # 2^-30 of the bracket: far finer than the 4 digits the message shows
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def check_loop(params: JointParams, controller: ControllerParams, *, ki: float | None = None,
               keys: dict[str, str] | None = None, delay: int = 0) -> LoopPoles:
    """The closed-loop poles, or `ConfigError` (one line naming the keys) if the loop is unstable or degenerate.

    `ki`: the integral gain K_I (default `controller.ki`, 0 for the paper's PD). `keys` maps J, fv, kp, kd, T,
    ki to the names used in the message (default: the experiment file's keys). `delay`: the actuator delay in
    samples; a stable loop that the delay makes unstable is refused naming the largest stable delay."""
    if ki is None:
        ki = float(getattr(controller, "ki", 0.0))
    k = {"J": "plant.J", "fv": "plant.fv", "kp": "controller.kp", "kd": "controller.kd", "T": "controller.T",
         "ki": "controller.ki", **(keys or {})}
    gains = f"{k['kp']} = {controller.kp!r} N m/rad, {k['kd']} = {controller.kd!r} N m s/rad"
    if ki:
        gains += f", {k['ki']} = {ki!r} N m/(rad s)"
    plant = f"{k['J']} = {params.J!r} kg m^2, {k['fv']} = {params.fv!r} N m s/rad"
    try:
        result = loop_poles(params, controller, ki)
    except FloatingPointError:
        ratio = params.fv * controller.T / params.J if params.J > 0 else math.inf
        raise ConfigError(
            f"{plant} at {k['T']} = {controller.T!r} s is degenerate: the plant's discretisation overflows "
            f"(f_v T / J = {ratio:.3g}); give {k['J']} the joint's physical inertia about its axis") from None
    if not result.stable:
        bound = _stable_kp_bound(params, controller, ki) if controller.kp > 0 else None
        fix = (f"lower {k['kp']} (stable up to about {bound:.4g} at this {k['kd']} and {k['T']})" if bound is not None
               else f"retune {k['kp']} and {k['kd']}")
        raise ConfigError(
            f"{gains} on {plant} at {k['T']} = {controller.T!r} s give an unstable loop (closed-loop pole "
            f"|z| = {result.radius:.4g} > 1); {fix}, or shorten {k['T']}")
    if delay:
        delayed = loop_poles(params, controller, ki, delay=delay)
        if not delayed.stable:
            d_max = largest_stable_delay(params, controller, ki)
            raise ConfigError(
                f"plant.delay = {delay} samples with {gains} at {k['T']} = {controller.T!r} s gives an unstable loop "
                f"(closed-loop pole |z| = {delayed.radius:.4g} > 1); the largest stable delay is {d_max} samples "
                f"({d_max * controller.T * 1e3:.6g} ms): lower plant.delay or retune {k['kp']} and {k['kd']}")
        return delayed
    return result
