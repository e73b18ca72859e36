"""The `bam` engine: BAM 1.0.2's discretisation of the servo model, vectorised over parameter sets x logs.

One explicit step per log sample (dt = the log's grid step), for every (parameter set p, log l) at once, with a
single Python loop over the samples n (docs/servo.md "The engines"):

    q_sim[n] = q                                         recorded before step n; q, v start at entry 0's
                                                         position and speed
    V      = vin * firmware_duty(goal[n], q, v)          the duty from the simulated state, held over the sample
    tau_m  = motor_torque(V, v) * torque_enable[n]
    tau_e  = gravity_torque(q)
    tau_f  = friction_budget(tau_m, tau_e, v) + f_v |v|
    tau_stop = (I / dt) v + tau_m + tau_e                the torque that stops the joint within dt
    a      = (tau_m + tau_e - sign(tau_stop) min(|tau_stop|, tau_f)) / I
    v     <- clip(v + a dt, -100, 100)
    q     <- q + v dt + a dt^2 / 2                       with the updated v, as 1.0.2 does

so friction stops the joint exactly within a step when it can (stiction) and otherwise opposes the stop
torque with its whole budget. `replay` never quantises q to the encoder's 4096 counts.

Logs of different lengths are padded to the longest (the last goal and torque state held); `LogBatch.mask`
says which samples are real, and `mae` averages only over those.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .logs import ServoLog
from .model import (ALPHA, ARMATURE, COEFFICIENTS, FV, IMAX, KT, Q_OFFSET, R_, RTEMP, T_REF, VELOCITY_LIMIT, ServoParams,
                    firmware_duty, friction_budget, gravity_torque, motor_torque)


@dataclass(frozen=True, eq=False)
class LogBatch:
    """L logs stacked once for repeated rollouts: arrays (L, N) padded to the longest log, (L,) per header.

    goal [rad], enable (bool), position [rad] (the measurement, NaN-free, padded with the last value), mask
    (True on real samples); q0 [rad], v0 [rad/s] (entry 0); kp, vin [V], mass [kg], length [m], dt [s];
    names: the files' basenames; supply [V]: the logged input_volts (the header's vin where absent), read only
    by `rollout(..., supply="measured")`; temp [deg C]: the logged temperature (T_REF where absent), read when a
    parameter set has r_temp != 0."""

    names: tuple[str, ...]
    goal: np.ndarray
    enable: np.ndarray
    position: np.ndarray
    mask: np.ndarray
    q0: np.ndarray
    v0: np.ndarray
    kp: np.ndarray
    vin: np.ndarray
    mass: np.ndarray
    length: np.ndarray
    dt: np.ndarray
    supply: np.ndarray | None = None
    temp: np.ndarray | None = None

    @classmethod
    def of(cls, logs: Sequence[ServoLog]) -> LogBatch:
        """Stack processed (or resampled) logs."""
        if not logs:
            raise ConfigError("no log to simulate; give at least one")
        for log in logs:
            if not log.processed:
                raise ConfigError(f"{log.file}: a raw log; resample it first (mjilc.servo.logs.resample)")
        n = max(log.N for log in logs)

        def pad(x: np.ndarray) -> np.ndarray:
            return np.concatenate([x, np.full(n - len(x), x[-1], dtype=x.dtype)])

        return cls(names=tuple(log.name for log in logs),
                   goal=np.stack([pad(log.goal) for log in logs]),
                   enable=np.stack([pad(log.torque_enable) for log in logs]),
                   position=np.stack([pad(log.position) for log in logs]),
                   mask=np.stack([np.arange(n) < log.N for log in logs]),
                   q0=np.array([log.position[0] for log in logs]), v0=np.array([log.speed[0] for log in logs]),
                   kp=np.array([log.kp for log in logs], dtype=float),
                   vin=np.array([log.vin for log in logs], dtype=float),
                   mass=np.array([log.mass for log in logs]), length=np.array([log.length for log in logs]),
                   dt=np.array([log.dt for log in logs], dtype=float),
                   supply=np.stack([pad(np.where(np.isfinite(log.input_volts), log.input_volts, log.vin))
                                    for log in logs]),
                   temp=np.stack([pad(np.where(np.isfinite(log.temp), log.temp, T_REF)) for log in logs]))

    @property
    def L(self) -> int:
        return len(self.names)

    @property
    def N(self) -> int:
        return self.goal.shape[1]


def coefficient_matrix(params: ServoParams | Sequence[ServoParams] | np.ndarray) -> np.ndarray:
    """Parameter sets as an array (P, 16) of `COEFFICIENTS` (an array is checked and passed through)."""
    if isinstance(params, ServoParams):
        return params.coefficients()[None, :]
    if isinstance(params, np.ndarray):
        c = np.asarray(params, dtype=float)
        if c.ndim == 1:
            c = c[None, :]
        if c.ndim != 2 or c.shape[1] != len(COEFFICIENTS):
            raise ConfigError(f"coefficients must have shape (P, {len(COEFFICIENTS)}), got {params.shape}")
        if not np.all(np.isfinite(c)):
            raise ConfigError("coefficients must be finite")
        if np.any(c[:, [KT, R_, IMAX]] <= 0) or np.any(c[:, ALPHA] <= 0):
            raise ConfigError("coefficients need kt, R, alpha, i_max > 0")
        return c
    sets = list(params)
    if not sets or not all(isinstance(p, ServoParams) for p in sets):
        raise ConfigError(f"params must be a ServoParams, a non-empty sequence of them, or a (P, {len(COEFFICIENTS)}) "
                          "array")
    return np.stack([p.coefficients() for p in sets])


def rollout(params: ServoParams | Sequence[ServoParams] | np.ndarray, logs: LogBatch | Sequence[ServoLog], *,
            velocities: bool = False, supply: str = "header") -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Free-run every parameter set on every log with BAM's discretisation (module docstring).

    supply: "header" (BAM's: the log header's vin throughout) or "measured" (the logged input_volts of each
    sample, in the duty's current window and in V = vin * duty: a candidate of docs/servo.md "Ours").
    Returns q_sim of shape (P, L, N) [rad] (and v_sim [rad/s] when `velocities`), sample n before step n."""
    if supply not in ("header", "measured"):
        raise ConfigError(f"supply must be 'header' or 'measured', got {supply!r}")
    batch = logs if isinstance(logs, LogBatch) else LogBatch.of(logs)
    c = coefficient_matrix(params)[:, None, :]  # (P, 1, K): broadcast over logs
    P, L, N = c.shape[0], batch.L, batch.N
    r_temp = c[..., RTEMP]  # (P, 1)
    thermal = bool(np.any(r_temp != 0))
    kt, R, off, fv, i_max = c[..., KT], c[..., R_], c[..., Q_OFFSET], c[..., FV], c[..., IMAX]
    inertia = batch.mass * batch.length**2 + c[..., ARMATURE]  # (P, L)
    dt = batch.dt
    kp, vin, mass, length = batch.kp, batch.vin, batch.mass, batch.length
    q = np.broadcast_to(batch.q0, (P, L)).copy()
    v = np.broadcast_to(batch.v0, (P, L)).copy()
    q_sim = np.empty((P, L, N))
    v_sim = np.empty((P, L, N)) if velocities else None
    stop_gain = inertia / dt
    for n in range(N):
        q_sim[:, :, n] = q
        if v_sim is not None:
            v_sim[:, :, n] = v
        if supply == "measured":
            vin = batch.supply[:, n]
        if thermal:
            R = c[..., R_] * (1.0 + r_temp * (batch.temp[:, n] - T_REF))
        volts = vin * firmware_duty(batch.goal[:, n], q, v, kp, vin, kt, R, i_max)
        tau_m = motor_torque(volts, v, kt, R, batch.enable[:, n])
        tau_e = gravity_torque(q, off, mass, length)
        budget = friction_budget(c, tau_m, tau_e, v) + fv * np.abs(v)
        net = tau_m + tau_e
        stop = stop_gain * v + net
        net = net - np.sign(stop) * np.minimum(np.abs(stop), budget)
        a = net / inertia
        v = np.clip(v + a * dt, -VELOCITY_LIMIT, VELOCITY_LIMIT)
        q = q + v * dt + 0.5 * a * dt**2
    return (q_sim, v_sim) if velocities else q_sim


def mae(q_sim: np.ndarray, batch: LogBatch) -> np.ndarray:
    """Mean over each log's own samples of |q_sim[n] - position[n]| [rad]: shape q_sim.shape[:-1]."""
    err = np.abs(q_sim - batch.position) * batch.mask
    return err.sum(axis=-1) / batch.mask.sum(axis=-1)


__all__ = ["LogBatch", "coefficient_matrix", "mae", "rollout"]
