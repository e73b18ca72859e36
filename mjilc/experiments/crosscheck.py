"""MuJoCo against the exact plant (eq. 28-29): open-loop torque sequences and the paper's closed loop.

Each case drives both plants with the same inputs and reports max_t |x_mujoco - x_exact| against a
tolerance derived from MuJoCo's first-order time discretisation (NOTES §2): at a stop or breakaway MuJoCo
resolves the event to within one timestep dt, so position gaps scale as (joint speed) x dt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..loop import run_episode
from ..params import ControllerParams, JointParams
from ..plants import AnalyticJoint, MujocoJoint
from ..plants.mujoco import DEFAULT_TIMESTEP
from ..reference import paper


@dataclass(frozen=True)
class Case:
    name: str
    gap: float  # max |x_mujoco - x_exact| [rad] (or the figure the case checks)
    tolerance: float
    detail: str = ""

    @property
    def passed(self) -> bool:
        return bool(self.gap <= self.tolerance)


def open_loop_gap(torques: np.ndarray, T: float, params: JointParams, timestep: float,
                  position: float = 0.0, velocity: float = 0.0) -> tuple[float, float, float]:
    """Drive both plants with the same held torques; return (max gap, final x exact, final x MuJoCo)."""
    exact, mj = AnalyticJoint(params), MujocoJoint(params, timestep)
    exact.reset(position, velocity)
    mj.reset(position, velocity)
    gap = 0.0
    xa = xm = position
    for u in np.asarray(torques, dtype=float).tolist():
        xa, _ = exact.step(u, T)
        xm, _ = mj.step(u, T)
        gap = max(gap, abs(xa - xm))
    return gap, xa, xm


def stick_slip_torques(seed: int, *, segments: int = 20, hold: int = 20, peak: float = 0.5) -> np.ndarray:
    """A torque sequence that both sticks and slips: `segments` levels uniform in [-peak, peak] N m,
    each held for `hold` samples (so the joint breaks away, stops, reverses and sticks)."""
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-peak, peak, segments), hold)


def spin_down(params: JointParams, v0: float) -> tuple[float, float]:
    """Free spin-down with u = 0 from rest angle 0 and speed v0 > 0: (stop time [s], final angle [rad]).

    J v' = -f_c - f_v v:  t_s = tau ln(1 + v0 f_v/f_c), x_s = (J v0 - f_c t_s)/f_v, tau = J/f_v
    (f_v = 0: t_s = J v0/f_c, x_s = J v0^2/(2 f_c)).
    """
    J, fc, fv = params.J, params.fc, params.fv
    if fv == 0:
        return J * v0 / fc, J * v0 * v0 / (2 * fc)
    ts = (J / fv) * math.log1p(v0 * fv / fc)
    return ts, (J * v0 - fc * ts) / fv


def closed_loop_gap(params: JointParams, timestep: float, noise_variance: float, seed: int = 0) -> float:
    ref = paper()
    exact = run_episode(AnalyticJoint(params), ref, noise_variance=noise_variance, seed=seed)
    mj = run_episode(MujocoJoint(params, timestep), ref, noise_variance=noise_variance, seed=seed)
    return float(np.max(np.abs(exact.x - mj.x)))


def run_crosscheck(params: JointParams = JointParams(), timestep: float = DEFAULT_TIMESTEP,
                   seeds: tuple[int, ...] = (0, 1, 2)) -> list[Case]:
    """All cases of the foundation issue; see `Case.passed`."""
    T = ControllerParams().T
    dt = timestep
    cases: list[Case] = []
    for seed in seeds:
        gap, _, _ = open_loop_gap(stick_slip_torques(seed), T, params, dt)
        # ~40 stop/breakaway events, each resolved within dt at speeds <= ~2 rad/s: allow 10 dt x 1 rad/s
        cases.append(Case(f"open loop, stick-slip torques (seed {seed})", gap, 10 * dt, "20 levels in ±0.5 N m"))
    gap, xa, xm = open_loop_gap(np.full(100, 0.5 * params.fc), T, params, dt)
    cases.append(Case("open loop, |u| = f_c/2 from rest, 1 s (MuJoCo creep)", abs(xm), 1e-5,
                      "ideal Coulomb: no motion at all"))
    gap, xa, xm = open_loop_gap(np.full(100, 1.01 * params.fc), T, params, dt)
    cases.append(Case("open loop, breakaway at u = 1.01 f_c, 1 s", gap, dt, f"x_exact(1 s) = {xa:.6f} rad"))
    ts, xs = spin_down(params, 1.0)
    steps = math.ceil((ts + 0.2) / T)
    gap, xa, xm = open_loop_gap(np.zeros(steps), T, params, dt, 0.0, 1.0)
    # the stop is resolved within dt at speeds -> 0; the exact final angle is the closed form above
    cases.append(Case("open loop, spin-down from 1 rad/s, u = 0 (final angle vs closed form)", abs(xm - xs), dt,
                      f"closed form {xs:.9f} rad at t = {ts:.4f} s; exact plant off by {abs(xa - xs):.1e}"))
    for var, label in ((0.0, "no noise"), (2.5e-5, "paper noise")):
        g1 = closed_loop_gap(params, dt, var)
        g2 = closed_loop_gap(params, dt / 2, var)
        order = math.log2(g1 / g2) if g2 > 0 else math.inf
        # NOTES §2: ~0.3 dt without noise, ~0.7 dt with the paper's noise; the bound is 1e-4 rad
        cases.append(Case(f"closed loop, paper episode, {label}", g1, 1e-4,
                          f"dt/2 gap {g2:.2e} rad, observed order {order:.3f}"))
        cases.append(Case(f"closed loop, {label}: observed order |1 - p| (p = {order:.3f})", abs(order - 1.0), 0.2,
                          "first order in the timestep: p within [0.8, 1.2]"))
    return cases


def format_table(cases: list[Case]) -> str:
    w = max(len(c.name) for c in cases)
    lines = [f"{'case':<{w}}  {'max |dx| [rad]':>14}  {'tolerance':>10}  pass  detail"]
    for c in cases:
        lines.append(f"{c.name:<{w}}  {c.gap:>14.3e}  {c.tolerance:>10.1e}  {'yes ' if c.passed else 'NO  '}  {c.detail}")
    return "\n".join(lines)
