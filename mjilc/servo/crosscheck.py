"""`mjilc crosscheck --robot xl330`: the servo on MuJoCo against the independent scipy reference (docs/servo.md
"Cross-check").

For each case (a shipped log and one of BAM's parameter files) the log is replayed on `ReferenceServo` once and on
`MujocoServo` at a ladder of timesteps h_k = (10, 5, 2.5, 1) x h (each must divide the 5 ms sample). The gap is
max_n |q_mujoco[n] - q_reference[n]| over the whole 6 s replay; the order is the slope of log(gap) against
log(h) fitted over the ladder. MuJoCo's scheme is first order here (the firmware and the friction budget are held
over a substep; its frictionloss constraint's softness scales with h), so a case passes when

    0.8 <= order <= 1.3    and    gap(h) <= GAP_PER_TIMESTEP * h.

GAP_PER_TIMESTEP = 8 rad/s: the measured constant gap / h is 2.0-3.6 rad/s on these cases and at most 5.8 rad/s
over all 12 logs x 6 models at h = 2.5e-4 s (docs/servo.md), with a 1.4x margin; at the default h = 1e-4 s the
bound is 0.8 mrad, 20x below the smallest model error BAM reports on these logs (16 mrad), so the engine's error
cannot be mistaken for the model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .logs import PROCESSED_DT, ServoLog, data_dir, read_log
from .model import Bench, read_params
from .plants import MujocoServo, ReferenceServo, simulate_log

GAP_PER_TIMESTEP = 8.0  # [rad/s] bound on gap / h (module docstring)
ORDER_RANGE = (0.8, 1.3)
LADDER = (10.0, 5.0, 2.5, 1.0)
CASES = (  # (log, model, what it exercises)
    ("2026-01-15_10h29m21.json", "m1", "lift_and_drop kp 400: stalls, torque off at 2 s, a free swing"),
    ("2026-01-15_10h29m47.json", "m6", "sin_sin kp 800: saturated duty, current limit, M6's quadratic term"),
    ("2026-01-15_10h29m04.json", "m4", "sin_time_square kp 200: a chirp, Stribeck and load-dependent friction"),
)


@dataclass(frozen=True)
class ServoCase:
    """One cross-check case: gaps [rad] (max, mean over the samples) per timestep [s], the fitted order."""

    log: str
    model: str
    what: str
    timesteps: tuple[float, ...]
    max_gaps: tuple[float, ...]
    mean_gaps: tuple[float, ...]
    order: float
    bound: float

    @property
    def passed(self) -> bool:
        return (ORDER_RANGE[0] <= self.order <= ORDER_RANGE[1]) and self.max_gaps[-1] <= self.bound


def ladder(timestep: float) -> tuple[float, ...]:
    """(10, 5, 2.5, 1) x `timestep`, each checked to divide the logs' 5 ms sample."""
    if not (math.isfinite(timestep) and timestep > 0):
        raise ConfigError(f"--timestep must be finite and > 0, got {timestep!r} s")
    hs = tuple(k * timestep for k in LADDER)
    for h in hs:
        n = round(PROCESSED_DT / h)
        if n < 1 or abs(n * h - PROCESSED_DT) > 1e-9 * PROCESSED_DT:
            raise ConfigError(f"--timestep {timestep!r} s: the ladder (10, 5, 2.5, 1) x timestep needs each to divide "
                              f"the 5 ms sample, {h!r} s does not; e.g. --timestep 1e-4 or 5e-5")
    return hs


def run_case(log: ServoLog, model: str, what: str, timesteps: tuple[float, ...]) -> ServoCase:
    params = read_params(data_dir() / "bam-params" / f"{model}.json")
    bench = Bench.of(log)
    q_ref = simulate_log(ReferenceServo(params, bench), log)
    max_gaps, mean_gaps = [], []
    for h in timesteps:
        gap = np.abs(simulate_log(MujocoServo(params, bench, timestep=h), log) - q_ref)
        max_gaps.append(float(gap.max()))
        mean_gaps.append(float(gap.mean()))
    order = float(np.polyfit(np.log(timesteps), np.log(max_gaps), 1)[0])
    return ServoCase(log=log.name, model=model, what=what, timesteps=tuple(timesteps), max_gaps=tuple(max_gaps),
                     mean_gaps=tuple(mean_gaps), order=order, bound=GAP_PER_TIMESTEP * timesteps[-1])


def run_crosscheck_servo(timestep: float = 1e-4) -> list[ServoCase]:
    """Every case of `CASES` at the ladder of `timestep` (the finest MuJoCo timestep [s])."""
    hs = ladder(timestep)
    return [run_case(read_log(data_dir() / "processed" / name), model, what, hs) for name, model, what in CASES]


def format_servo_table(cases: list[ServoCase]) -> str:
    """One row per case: the gaps [mrad] along the ladder, the order, the bound at the finest timestep."""
    hs = cases[0].timesteps
    lines = ["xl330 servo: MuJoCo against the scipy reference, max |q_mujoco - q_reference| over a 6 s replay [mrad]",
             f"  {'log':<25} {'model':<5} " + " ".join(f"{'h=' + format(h, '.3g'):>11}" for h in hs)
             + f" {'order':>6} {'bound':>7}  result"]
    for c in cases:
        gaps = " ".join(f"{1e3 * g:11.4f}" for g in c.max_gaps)
        lines.append(f"  {c.log:<25} {c.model:<5} {gaps} {c.order:6.2f} {1e3 * c.bound:7.3f}  "
                     f"{'pass' if c.passed else 'FAIL'}  ({c.what})")
    return "\n".join(lines)


__all__ = ["CASES", "GAP_PER_TIMESTEP", "LADDER", "ORDER_RANGE", "ServoCase", "format_servo_table", "ladder",
           "run_case", "run_crosscheck_servo"]
