"""MuJoCo against an independent reference: the single joint (`run_crosscheck`) and the arm (`run_crosscheck_robot`).

`SUITES` names every table of `mjilc crosscheck [--robot ROBOT]`: "single_joint" (the default), "puma560",
"two_link" and the "xl330" servo (`mjilc.servo.crosscheck`); `crosscheck_cases(robot)` gives the rows,
`crosscheck_table` prints them. The single joint's cases follow; the arm's are described at their section.

The single joint: MuJoCo against the exact plant (eq. 28-29), open-loop torque sequences and the paper's
closed loop.

Each case drives both plants with the same inputs and reports max_t |x_mujoco - x_exact| against a
tolerance derived from MuJoCo's first-order time discretisation (docs/mujoco-friction.md F3): at a stop or breakaway MuJoCo
resolves the event to within one timestep dt, so position gaps scale as (joint speed) x dt.

Beyond the paper (`friction_cases`): Stribeck (eq. 6) and asymmetric Coulomb friction. The reference is
`IntegratedJoint` (DOP853 with stop events); it is first checked against closed forms (its Coulomb special
case against `AnalyticJoint`, its asymmetric case against `AnalyticJoint` with the offset torque) and for
convergence (rtol 1e-10 against 1e-12), then MuJoCo (frictionloss updated every substep for Stribeck, an
offset torque for asymmetric Coulomb) is held against it with the same dt-scaled tolerances.

LuGre friction (`lugre_cases`, docs/lugre.md): the exact side is `LuGreJoint` (LSODA), checked against Radau;
MuJoCo's native LuGre element (explicit Euler at `LUGRE_SETTINGS.timestep`) is held against it in the
closed loop (the 1e-4 rad goal, first order in the timestep), under a torque ramp (breakaway) and under a
small sinusoid (the pre-sliding hysteresis loop).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..control.design import rotation_angle, start_pose
from ..errors import require
from ..control.loop import run_episode
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..plants import AnalyticJoint, MujocoJoint, Plant
from ..model.friction import AsymmetricCoulomb, LuGre, PlantFriction, Stribeck
from ..plants.integrated import IntegratedJoint
from ..plants.lugre import LuGreJoint, lugre_torque
from ..plants.arm import FrictionTable, MujocoArm
from ..plants.mujoco import DEFAULT_TIMESTEP, LUGRE_SETTINGS
from ..plants.pinocchio import PinocchioArm
from ..control.reference import paper
from ..model.robot import (MUJOCO_MIN_MASS, PUMA560_HOLDING_TORQUE_QN, ROBOTS, ArmParams, TwoLinkParams, arm_params,
                      forward_kinematics)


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


def closed_loop_gap(params: JointParams, timestep: float, noise_variance: float, seed: int = 0, *,
                    friction: PlantFriction | None = None) -> float:
    """max |x_mujoco - x_exact| [rad] over the paper episode. friction=None: Coulomb from `params` against
    `AnalyticJoint`; otherwise MuJoCo with that friction against `IntegratedJoint`."""
    ref = paper()
    exact_plant = AnalyticJoint(params) if friction is None else IntegratedJoint(params, friction)
    exact = run_episode(exact_plant, ref, noise_variance=noise_variance, seed=seed)
    mj = run_episode(MujocoJoint(params, timestep, friction=friction), ref, noise_variance=noise_variance, seed=seed)
    return float(np.max(np.abs(exact.x - mj.x)))


def plant_gap(a: Plant, b: Plant, torques: np.ndarray, T: float, position: float = 0.0,
              velocity: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
    """Drive plants `a` and `b` from the same state with the same held torques [N m], each for T [s].

    Returns (max |x_a - x_b| [rad], a's states, b's states), the states of shape (len(torques), 2) holding
    (x, v) after each sample."""
    a.reset(position, velocity)
    b.reset(position, velocity)
    sa = np.array([a.step(u, T) for u in np.asarray(torques, dtype=float).tolist()])
    sb = np.array([b.step(u, T) for u in np.asarray(torques, dtype=float).tolist()])
    return float(np.max(np.abs(sa[:, 0] - sb[:, 0]))), sa, sb


class OffsetCoulombJoint:
    """The exact asymmetric Coulomb plant in closed form: `AnalyticJoint(J, (f_c+ + f_c-)/2, f_v)` driven by
    u - (f_c+ - f_c-)/2 (see `AsymmetricCoulomb`). A check on `IntegratedJoint`, not for general use."""

    def __init__(self, J: float, friction: AsymmetricCoulomb) -> None:
        self.friction = friction
        self.params = friction.joint_params(J)
        self._joint = AnalyticJoint(self.params)
        self._offset = friction.offset

    def reset(self, position: float = 0.0, velocity: float = 0.0) -> None:
        self._joint.reset(position, velocity)

    @property
    def position(self) -> float:
        return self._joint.position

    @property
    def velocity(self) -> float:
        return self._joint.velocity

    def step(self, torque: float, duration: float) -> tuple[float, float]:
        return self._joint.step(torque - self._offset, duration)


def default_stribeck(params: JointParams) -> Stribeck:
    """The crosscheck's Stribeck plant: f_s = 1.5 f_c, v_s = 0.1 rad/s (well inside the paper episode's speeds,
    peak ~1.6 rad/s), f_c and f_v from `params`."""
    return Stribeck(fc=params.fc, fs=1.5 * params.fc, vs=0.1, fv=params.fv)


def default_asymmetric(params: JointParams) -> AsymmetricCoulomb:
    """The crosscheck's asymmetric plant: f_c+ = 1.25 f_c, f_c- = 0.75 f_c, f_v from `params`."""
    return AsymmetricCoulomb(fc_pos=1.25 * params.fc, fc_neg=0.75 * params.fc, fv=params.fv)


def friction_cases(params: JointParams = JointParams(), timestep: float = DEFAULT_TIMESTEP, *,
                   stribeck: Stribeck | None = None, asymmetric: AsymmetricCoulomb | None = None,
                   seeds: tuple[int, ...] = (0, 1, 2)) -> list[Case]:
    """The Stribeck and asymmetric Coulomb plant-friction cases; see the module docstring."""
    T = ControllerParams().T
    dt = timestep
    J = params.J
    st = stribeck if stribeck is not None else default_stribeck(params)
    asym = asymmetric if asymmetric is not None else default_asymmetric(params)
    ref = paper()
    cases: list[Case] = []

    # --- the reference integration against closed forms, and its convergence ---------------------------------
    coulomb_as_stribeck = Stribeck(fc=params.fc, fs=params.fc, vs=0.1, fv=params.fv)
    gap, _, _ = plant_gap(IntegratedJoint(params, coulomb_as_stribeck), AnalyticJoint(params),
                          stick_slip_torques(seeds[0]), T)
    # DOP853 at rtol 1e-12 on the (then linear) ODE: <= 1e-8 rad derived, 6e-15 measured (docs/tolerances.md R1)
    cases.append(Case("reference: Stribeck with fs = fc vs AnalyticJoint, stick-slip open loop", gap, 1e-8,
                      "docs/tolerances.md R1"))
    e_exact = run_episode(AnalyticJoint(params), ref, seed=seeds[0])
    e_int = run_episode(IntegratedJoint(params, coulomb_as_stribeck), ref, seed=seeds[0])
    cases.append(Case("reference: Stribeck with fs = fc vs AnalyticJoint, closed loop, paper noise",
                      float(np.max(np.abs(e_exact.x - e_int.x))), 1e-8, "paper episode"))
    e_off = run_episode(OffsetCoulombJoint(J, asym), ref, seed=seeds[0])
    e_int = run_episode(IntegratedJoint(params, asym), ref, seed=seeds[0])
    cases.append(Case("reference: asymmetric vs closed form (offset torque), closed loop, paper noise",
                      float(np.max(np.abs(e_off.x - e_int.x))), 1e-8, f"fc+ = {asym.fc_pos:g}, fc- = {asym.fc_neg:g} N m"))
    t0 = time.perf_counter()
    e12 = run_episode(IntegratedJoint(params, st), ref, seed=seeds[0])
    wall = time.perf_counter() - t0
    e10 = run_episode(IntegratedJoint(params, st, rtol=1e-10), ref, seed=seeds[0])
    e13 = run_episode(IntegratedJoint(params, st, rtol=1e-13, atol=1e-15), ref, seed=seeds[0])
    cases.append(Case("reference: Stribeck closed loop, rtol 1e-10 vs 1e-12 (convergence)",
                      float(np.max(np.abs(e10.x - e12.x))), 1e-8,
                      f"1e-13 vs 1e-12: {np.max(np.abs(e13.x - e12.x)):.1e} rad; episode {wall * 1e3:.0f} ms"))

    # --- MuJoCo against the reference ---------------------------------------------------------------------------
    for name, fr in (("Stribeck", st), ("asymmetric", asym)):
        for seed in seeds:
            gap, sa, _ = plant_gap(IntegratedJoint(params, fr), MujocoJoint(params, dt, friction=fr),
                                   stick_slip_torques(seed), T)
            vmax = float(np.max(np.abs(sa[:, 1])))
            # ~40 events, each resolved within ~dt (Stribeck: the friction level lags one substep); gaps scale as
            # speed x dt, measured <= 2.5 dt vmax (Stribeck), <= 0.7 dt vmax (asymmetric): allow 5 dt vmax
            cases.append(Case(f"{name}: open loop, stick-slip torques (seed {seed})", gap, 5 * dt * vmax,
                              f"20 levels in ±0.5 N m; peak speed {vmax:.2f} rad/s"))
        for direction in (1, -1):
            level = fr.breakaway(direction)
            sign = "+" if direction > 0 else "-"
            ref_stuck = IntegratedJoint(params, fr)
            mj = MujocoJoint(params, dt, friction=fr)
            gap, sa, sb = plant_gap(ref_stuck, mj, np.full(100, 0.99 * direction * level), T)
            # the reference does not move at all; MuJoCo's stiff friction constraint gives way ~3e-7 rad once
            cases.append(Case(f"{name}: stuck at u = {sign}0.99 x breakaway ({level:g} N m), 1 s",
                              float(np.max(np.abs(sb[:, 0]))), 1e-5,
                              f"reference moved {np.max(np.abs(sa[:, 0])):.1e} rad"))
            n = 50
            gap, sa, sb = plant_gap(IntegratedJoint(params, fr), MujocoJoint(params, dt, friction=fr),
                                    np.full(n, 1.01 * direction * level), T)
            v_end = abs(float(sa[-1, 1]))
            # the breakaway is resolved within ~1.5 dt (the slow start, (u - breakaway)/J, magnifies the lag of
            # the friction level): the gap is a time shift of <= 2 dt at the final speed
            cases.append(Case(f"{name}: breakaway at u = {sign}1.01 x breakaway, {n * T:g} s", gap, 2 * dt * v_end,
                              f"x_ref = {sa[-1, 0]:+.5f} rad, v = {sa[-1, 1]:+.3f} rad/s"))
        if name == "asymmetric":
            # the asymmetric signature: |u| between fc- and fc+ moves one way only
            u_mid = 0.5 * (asym.fc_pos + asym.fc_neg)
            _, sa, sb = plant_gap(IntegratedJoint(params, fr), MujocoJoint(params, dt, friction=fr),
                                  np.concatenate((np.full(50, u_mid), np.full(50, -u_mid))), T)
            moved_pos = max(abs(sa[49, 0]), abs(sb[49, 0]))
            moved_neg = min(-sa[-1, 0], -sb[-1, 0])
            cases.append(Case(f"asymmetric: u = +{u_mid:g} N m stays, -{u_mid:g} N m moves negative",
                              moved_pos, 1e-5, f"then x_ref = {sa[-1, 0]:+.4f}, x_mujoco = {sb[-1, 0]:+.4f} rad"
                              + ("" if moved_neg > 0.01 else " (DID NOT MOVE)")))
        for var, label in ((0.0, "no noise"), (2.5e-5, "paper noise")):
            g1 = closed_loop_gap(params, dt, var, seeds[0], friction=fr)
            g2 = closed_loop_gap(params, dt / 2, var, seeds[0], friction=fr)
            order = math.log2(g1 / g2) if g2 > 0 else math.inf
            # as for Coulomb (docs/tolerances.md M1): measured 0.16 dt without noise, 0.77 dt with the paper's noise.
            # Asymmetric: once it has broken away, the PD holds the constant part (fc+ - fc-)/2 of the friction
            # with a constant position error (fc+ - fc-)/(2 K_P), so the loop is the Coulomb loop shifted
            # by it and the gaps equal the Coulomb case's.
            note = (f"; = Coulomb loop shifted by (fc+ - fc-)/(2 K_P) = {asym.offset / ControllerParams().kp:.2e} rad"
                    if name == "asymmetric" else "")
            cases.append(Case(f"{name}: closed loop, paper episode, {label}", g1, 1e-4,
                              f"dt/2 gap {g2:.2e} rad, observed order {order:.3f}{note}"))
            cases.append(Case(f"{name}: closed loop, {label}: observed order |1 - p| (p = {order:.3f})",
                              abs(order - 1.0), 0.2, "first order in the timestep: p within [0.8, 1.2]"))
    return cases


def run_crosscheck(params: JointParams = JointParams(), timestep: float = DEFAULT_TIMESTEP,
                   seeds: tuple[int, ...] = (0, 1, 2), *, friction: bool = True, figure=None) -> list[Case]:
    """The Coulomb cases (MuJoCo against `AnalyticJoint`), then (friction=True) `friction_cases` and `lugre_cases`
    (at the LuGre element's own timestep, `LUGRE_SETTINGS`; `figure` is passed on); see `Case.passed`."""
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
        # measured 0.13 dt without noise, 0.77 dt with the paper's noise; bound 1 dt (docs/tolerances.md M1)
        cases.append(Case(f"closed loop, paper episode, {label}", g1, 1e-4,
                          f"dt/2 gap {g2:.2e} rad, observed order {order:.3f}"))
        cases.append(Case(f"closed loop, {label}: observed order |1 - p| (p = {order:.3f})", abs(order - 1.0), 0.2,
                          "first order in the timestep: p within [0.8, 1.2]"))
    if friction:
        cases += friction_cases(params, timestep, seeds=seeds)
        cases += lugre_cases(params, seed=seeds[0], figure=figure)
    return cases


def format_table(cases: list[Case], gap: str = "max |dx| [rad]") -> str:
    """The rows as a text table; `gap` heads the gap column (the arm's rows carry the unit in their names)."""
    w = max(len(c.name) for c in cases)
    g = max(10, len(gap))
    lines = [f"{'case':<{w}}  {gap:>{g}}  {'tolerance':>10}  pass  detail"]
    for c in cases:
        lines.append(f"{c.name:<{w}}  {c.gap:>{g}.3e}  {c.tolerance:>10.1e}  {'yes ' if c.passed else 'NO  '}  {c.detail}")
    return "\n".join(lines)


# --- LuGre friction (docs/lugre.md): MuJoCo's native element against the stiff integration ----------------------------

def default_lugre(params: JointParams) -> LuGre:
    """The crosscheck's LuGre plant (docs/lugre.md): f_s = 1.5 f_c, v_s = 0.1 rad/s, sigma0 for 1e-4 rad of
    pre-sliding deflection at f_c, critically damped bristles near rest, sigma2 = f_v (`LuGre.for_joint`)."""
    return LuGre.for_joint(params.J, fc=params.fc, fs=1.5 * params.fc, vs=0.1, sigma2=params.fv)


@dataclass(frozen=True)
class Trace:
    """One open-loop run: per sample n (before u[n] acts) the torque u [N m], the state x [rad], v [rad/s],
    z [rad], and the friction torque tau_F = sigma0 z + sigma1 z' + sigma2 v [N m]."""

    u: np.ndarray
    x: np.ndarray
    v: np.ndarray
    z: np.ndarray
    friction: np.ndarray


def lugre_trace(plant, torques: np.ndarray, T: float) -> Trace:
    """Drive a LuGre plant (`state()` = (x, v, z)) from rest, unloaded, with the held `torques` [N m]."""
    plant.reset(0.0, 0.0)
    rows = []
    for u in np.asarray(torques, dtype=float).tolist():
        rows.append(plant.state())
        plant.step(u, T)
    s = np.array(rows)
    fr = plant.friction
    return Trace(np.asarray(torques, dtype=float), s[:, 0], s[:, 1], s[:, 2], lugre_torque(fr, s[:, 1], s[:, 2]))


BREAKAWAY_RATE = 0.2  # [N m/s]: the torque ramp of the breakaway test (slow against the bristle mode)
BREAKAWAY_SPEED = 1e-3  # [rad/s]: "broken away" once |v| exceeds it
BREAKAWAY_T = 0.002  # [s]: the ramp's sample time (a torque resolution of 4e-4 N m)


def breakaway(plant, *, rate: float = BREAKAWAY_RATE, T: float = BREAKAWAY_T, duration: float = 2.0
              ) -> tuple[Trace, float, float]:
    """Torque ramp u = rate t from rest: (trace, breakaway torque [N m], pre-sliding displacement [rad]), the
    torque and the angle at the first sample with |v| > BREAKAWAY_SPEED (nan if it never breaks away)."""
    tr = lugre_trace(plant, rate * T * np.arange(round(duration / T)), T)
    moving = np.flatnonzero(np.abs(tr.v) > BREAKAWAY_SPEED)
    if moving.size == 0:
        return tr, math.nan, math.nan
    n = int(moving[0])
    return tr, float(tr.u[n]), float(tr.x[n])


HYSTERESIS_AMPLITUDE = 0.25  # [N m]: below f_s, so the joint stays in pre-sliding
HYSTERESIS_FREQUENCY = 1.0  # [Hz]


def hysteresis(plant, *, amplitude: float = HYSTERESIS_AMPLITUDE, frequency: float = HYSTERESIS_FREQUENCY,
               periods: int = 3, T: float = 0.001) -> Trace:
    """u = amplitude sin(2 pi frequency t) from rest for `periods` periods: friction against displacement
    traces the pre-sliding hysteresis loop (the last period is the settled loop)."""
    n = round(periods / (frequency * T))
    return lugre_trace(plant, amplitude * np.sin(2 * np.pi * frequency * T * np.arange(n)), T)


def loop_work(x: np.ndarray, f: np.ndarray) -> float:
    """The work of friction around the closed curve (x, f), the integral of f dx [J] by the trapezoidal rule
    with the last sample joined to the first: the energy friction dissipates per period (> 0)."""
    dx = np.roll(x, -1) - x
    return float(np.sum(0.5 * (f + np.roll(f, -1)) * dx))


def lugre_closed_loop_gap(params: JointParams, friction: LuGre, timestep: float, noise_variance: float,
                          seed: int = 0, *, exact: np.ndarray | None = None) -> float:
    """max |x_mujoco - x_exact| [rad] over the paper episode: MuJoCo's LuGre element (Euler at `timestep`)
    against `LuGreJoint` (or against `exact`, its x of the same episode, when given)."""
    ref = paper()
    if exact is None:
        exact = run_episode(LuGreJoint(params, friction), ref, noise_variance=noise_variance, seed=seed).x
    mj = MujocoJoint(params, friction=friction, settings=replace(LUGRE_SETTINGS, timestep=timestep))
    return float(np.max(np.abs(exact - run_episode(mj, ref, noise_variance=noise_variance, seed=seed).x)))


def lugre_cases(params: JointParams = JointParams(), timestep: float = LUGRE_SETTINGS.timestep, *,
                lugre: LuGre | None = None, seed: int = 0, figure=None) -> list[Case]:
    """The LuGre cases (docs/lugre.md): the exact side's convergence, the closed-loop gap and
    its order in the timestep, breakaway and hysteresis on both plants. `figure`: a path for the figure of
    both plants' breakaway and hysteresis curves (`mjilc.io.plots.lugre_figure`), or None."""
    fr = lugre if lugre is not None else default_lugre(params)
    ref = paper()
    cases: list[Case] = []
    settings = replace(LUGRE_SETTINGS, timestep=timestep)

    t0 = time.perf_counter()
    e_ls = run_episode(LuGreJoint(params, fr), ref, seed=seed)
    wall = time.perf_counter() - t0
    e_10 = run_episode(LuGreJoint(params, fr, rtol=1e-10, atol=1e-12), ref, seed=seed)
    # convergence in the tolerance (tests/test_lugre.py also holds it against Radau and a fixed-step RK4):
    # rtol 1e-10 is ~4e-10 rad from 1e-12, measured; the exact side's goal is 1e-9 rad
    cases.append(Case("lugre reference: LSODA rtol 1e-10 vs 1e-12, closed loop, paper noise",
                      float(np.max(np.abs(e_ls.x - e_10.x))), 1e-9, f"LSODA episode {wall:.2f} s"))

    for var, label in ((0.0, "no noise"), (2.5e-5, "paper noise")):
        x_exact = e_ls.x if var == 2.5e-5 else run_episode(LuGreJoint(params, fr), ref, noise_variance=0.0).x
        g1 = lugre_closed_loop_gap(params, fr, timestep, var, seed, exact=x_exact)
        g2 = lugre_closed_loop_gap(params, fr, timestep / 2, var, seed, exact=x_exact)
        order = math.log2(g1 / g2) if g2 > 0 else math.inf
        # the accuracy goal of docs/lugre.md; Euler at 5e-5 s measured 2.1e-5 rad (no noise), 3.9e-5 (paper noise)
        cases.append(Case(f"lugre: closed loop, paper episode, {label} (euler, dt = {timestep:g} s)", g1, 1e-4,
                          f"dt/2 gap {g2:.2e} rad, observed order {order:.3f}"))
        cases.append(Case(f"lugre: closed loop, {label}: observed order |1 - p| (p = {order:.3f})",
                          abs(order - 1.0), 0.2, "first order in the timestep: p within [0.8, 1.2]"))

    ex_b, u_ex, x_ex = breakaway(LuGreJoint(params, fr))
    mj_b, u_mj, x_mj = breakaway(MujocoJoint(params, friction=fr, settings=settings))
    # the ramp breaks the bristles away a little below f_s: measured 0.905 f_s (docs/lugre.md); the band
    # [0.8, 1.0] f_s says "near f_s" and excludes both a Coulomb-level (f_c = 0.67 f_s) and a late breakaway
    cases.append(Case("lugre: breakaway torque under a 0.2 N m/s ramp, exact side, |u_b/f_s - 0.9|",
                      abs(u_ex / fr.fs - 0.9), 0.1, f"u_b = {u_ex:.4f} N m (f_s = {fr.fs:g}, f_c = {fr.fc:g}), "
                      f"pre-sliding x = {x_ex * 1e3:.3f} mrad"))
    # both plants break away within one ramp sample of each other (4e-4 N m)
    cases.append(Case("lugre: breakaway torque, MuJoCo vs exact [N m]", abs(u_mj - u_ex),
                      BREAKAWAY_RATE * BREAKAWAY_T * 1.01, f"MuJoCo u_b = {u_mj:.4f} N m, x = {x_mj * 1e3:.3f} mrad"))
    n = int(np.flatnonzero(np.abs(ex_b.v) > BREAKAWAY_SPEED)[0])
    cases.append(Case("lugre: pre-sliding before breakaway, MuJoCo vs exact, max |dx| [rad]",
                      float(np.max(np.abs(ex_b.x[:n] - mj_b.x[:n]))), 0.01 * fr.fs / fr.sigma0,
                      f"1 % of f_s/sigma0 = {fr.fs / fr.sigma0:.1e} rad"))

    ex_h = hysteresis(LuGreJoint(params, fr))
    mj_h = hysteresis(MujocoJoint(params, friction=fr, settings=settings))
    last = slice(2 * ex_h.x.size // 3, None)
    a_ex, a_mj = loop_work(ex_h.x[last], ex_h.friction[last]), loop_work(mj_h.x[last], mj_h.friction[last])
    span = float(np.ptp(ex_h.x[last]))
    # measured 3e-4 (displacement) and 5e-4 (loop work): first-order MuJoCo error at T/200; allow 1 %
    cases.append(Case("lugre: hysteresis loop (u = 0.25 sin 2 pi t N m), MuJoCo vs exact, max |dx| / span",
                      float(np.max(np.abs(ex_h.x - mj_h.x))) / span, 0.01,
                      f"displacement span {span * 1e3:.3f} mrad"))
    cases.append(Case("lugre: hysteresis loop, dissipated energy per period, MuJoCo vs exact, relative",
                      abs(a_mj - a_ex) / abs(a_ex), 0.01, f"exact {a_ex:.3e} J, MuJoCo {a_mj:.3e} J"))
    if figure is not None:
        from ..io.plots import lugre_figure

        lugre_figure({"exact (LSODA)": ex_b, f"MuJoCo (euler, {timestep:g} s)": mj_b},
                     {"exact (LSODA)": ex_h, f"MuJoCo (euler, {timestep:g} s)": mj_h}, fr, figure)
    return cases

# --- the arm (`mjilc crosscheck --robot`): MuJoCo against Pinocchio, the table's check figure, closed forms ----------
#
# The arm in MuJoCo against the independent Pinocchio model, the table's check figure and closed forms.
#
# `run_crosscheck_robot("puma560" | "two_link")` returns `Case` rows (name, gap, tolerance, passed, detail), the
# rows of `mjilc crosscheck --robot` (`format_arm_table` prints them):
#
#   * rigid-body dynamics at the named poses plus seeded random ones within the joint limits:
#     ||M - M_ref||_F / ||M||_F and ||g - g_ref|| / max(||g||, 1 N m), MuJoCo (mj_fullM, mj_inverse) against
#     Pinocchio (CRBA, computeGeneralizedGravity), both <= 1e-9; the bias C qd + g likewise; two_link also
#     against its textbook closed form;
#   * the table's check figure: the torque that holds the PUMA 560 at qn, to the digits quoted;
#   * link 1's mass: 0 (the table), MuJoCo's minimum and 10 kg give the same M and g (its centre of mass is on
#     the fixed joint-1 axis);
#   * the tool frame: MuJoCo's site, Pinocchio's frame and the plain DH product agree to rounding;
#   * open-loop motion (no Coulomb friction, the table's viscous damping kept): the torque held over each sample
#     T = 10 ms is the rigid-body inverse dynamics of a cosine out-and-back motion from the start pose; MuJoCo
#     against Pinocchio's ABA integrated by scipy (DOP853, rtol 1e-11) over 2 s; the gap and its observed
#     order as MuJoCo's timestep halves (semi-implicit Euler: first order);
#   * creep: with the table's friction, one joint held by a torque at 90 % of its Coulomb band's edge (the
#     others by gravity alone) for 1 s; the drift, and the final velocity against the steady creep of MuJoCo's
#     soft friction constraints (`creep_velocity`);
#   * the closed loop (`mjilc.control.design`: the design-rule PID at T = 10 ms, the inverse-dynamics feed-forward
#     of the exact table, gravity preloaded into the integral, no noise), MuJoCo against the reference arm
#     (`ReferenceArm`: Pinocchio + exact stick-slip): without friction on 2 s of the cosine out-and-back, and with
#     the table's friction on 4 s of it (every joint reverses three times and rests at t = 0, 2, 4 s); the gap and
#     its observed order as MuJoCo's timestep halves;
#   * the arm at rest against gravity under the preloaded PID (a constant reference at the start pose, the
#     table's friction), on both plants, 2 s: the drift.
# Tolerances and measured gaps: docs/arm.md.

RIGID_TOL = 1e-9  # relative gap of M and g: far above rounding (~1e-16 measured), far below any modelling slip
FK_TOL = 1e-12  # [m], [rad]: rounding in a chain of 6 transforms with lengths <= 1.2 m (~1e-16 measured)
MOTION_TOL = 1e-4  # [rad] at the default timestep, the closed-loop goal of the single joint
ORDER_TOL = 0.1  # |1 - p|: the observed order p within [0.9, 1.1] (first-order integrator)
SAMPLE_TIME = 0.01  # [s]
MOTION_DURATION = 2.0  # [s]
T_QUARTER = SAMPLE_TIME / 4


def check_poses(params: ArmParams, *, extra: int = 4, seed: int = 0) -> list[tuple[str, np.ndarray]]:
    """The named poses, then `extra` seeded uniform draws within the joint limits (clipped to +-pi)."""
    out = [(k, v.copy()) for k, v in params.poses.items()]
    lim = np.clip(params.limits, -math.pi, math.pi)
    rng = np.random.default_rng(seed)
    for i in range(extra):
        out.append((f"random {i}", rng.uniform(lim[:, 0], lim[:, 1])))
    return out


def _rel(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(a), floor))


def rigid_body_cases(robot: str, *, extra_poses: int = 4, seed: int = 0) -> list[Case]:
    """M, g and the bias of MuJoCo against Pinocchio (and two_link's closed form), worst over the poses."""
    mj, ref = MujocoArm(robot, friction="none"), PinocchioArm(robot)
    poses = check_poses(mj.params, extra=extra_poses, seed=seed)
    rng = np.random.default_rng(seed + 1)
    gM = gg = gb = 0.0
    cM = cg = cc = 0.0
    closed = TwoLinkParams() if robot == "two_link" else None
    for _, q in poses:
        qd = rng.uniform(-2.0, 2.0, mj.n_joints)
        M, g, b = mj.mass_matrix(q), mj.gravity_torque(q), mj.bias(q, qd)
        gM = max(gM, _rel(M, ref.mass_matrix(q)))
        gg = max(gg, _rel(g, ref.gravity_torque(q), 1.0))
        gb = max(gb, _rel(b, ref.bias(q, qd), 1.0))
        if closed is not None:
            cM = max(cM, _rel(M, closed.mass_matrix(q)))
            cg = max(cg, _rel(g, closed.gravity_torque(q), 1.0))
            cc = max(cc, _rel(b - g, closed.coriolis(q, qd), 1.0))
    where = f"{len(poses)} poses ({', '.join(k for k, _ in poses[:len(mj.params.poses)])}, {extra_poses} random)"
    cases = [
        Case(f"{robot}: ||M - M_pin||_F / ||M||_F", gM, RIGID_TOL, where),
        Case(f"{robot}: ||g - g_pin|| / max(||g||, 1 N m)", gg, RIGID_TOL, where),
        Case(f"{robot}: ||b - b_pin|| / max(||b||, 1 N m), b = C qd + g", gb, RIGID_TOL, where + ", |qd| <= 2 rad/s"),
    ]
    if closed is not None:
        cases += [
            Case("two_link: M vs closed form (relative)", cM, RIGID_TOL, where),
            Case("two_link: g vs closed form (relative)", cg, RIGID_TOL, where),
            Case("two_link: C qd vs closed form (relative to max(., 1 N m))", cc, RIGID_TOL, where),
        ]
    return cases


def holding_torque_case() -> Case:
    """The PUMA 560's gravity load at qn against the source's figure, in half-units of each quoted last digit."""
    mj = MujocoArm("puma560", friction="none")
    g = mj.gravity_torque(mj.params.pose("qn"))
    worst = 0.0
    for value, quoted in zip(g, PUMA560_HOLDING_TORQUE_QN):
        # six significant figures quoted; an exact 0 is held to 1e-12 N m (rounding of a zero lever arm)
        half_unit = 0.5 * 10.0 ** (math.floor(math.log10(abs(quoted))) - 5) if quoted else 1e-12
        worst = max(worst, abs(value - quoted) / half_unit)
    return Case("puma560: holding torque at qn vs the table's figure (half-units of the last digit)", worst, 1.0,
                "g(qn) = " + ", ".join(f"{v:.6g}" for v in g) + " N m")


def link1_mass_case() -> Case:
    """M and g with link 1's mass 0, MuJoCo's minimum and 10 kg (Pinocchio; MuJoCo cannot take 0)."""
    base = arm_params("puma560")
    arms = [PinocchioArm(params=base.with_link_mass(0, m)) for m in (0.0, MUJOCO_MIN_MASS, 10.0)]
    worst = 0.0
    for _, q in check_poses(base):
        M0, g0 = arms[0].mass_matrix(q), arms[0].gravity_torque(q)
        for arm in arms[1:]:
            worst = max(worst, _rel(M0, arm.mass_matrix(q)), _rel(g0, arm.gravity_torque(q), 1.0))
    return Case("puma560: link-1 mass 0 / 1e-15 / 10 kg: largest relative change of M or g", worst, RIGID_TOL,
                "its centre of mass is on the fixed joint-1 axis")


def tool_frame_cases(robot: str) -> list[Case]:
    """The tool frame by MuJoCo's site, Pinocchio's frame and the DH product: worst position and angle gap."""
    mj, ref = MujocoArm(robot, friction="none"), PinocchioArm(robot)
    dp = da = 0.0
    for _, q in check_poses(mj.params):
        p_mj, R_mj = mj.tool_pose(q)
        for p, R in (ref.tool_pose(q), forward_kinematics(mj.params, q)):
            dp = max(dp, float(np.linalg.norm(p_mj - p)))
            da = max(da, abs(rotation_angle(R_mj, R)))
    return [Case(f"{robot}: tool position, MuJoCo vs Pinocchio vs DH product [m]", dp, FK_TOL),
            Case(f"{robot}: tool orientation angle, MuJoCo vs Pinocchio vs DH product [rad]", da, FK_TOL)]


def motion_amplitudes(params: ArmParams) -> np.ndarray:
    """Per-joint amplitudes [rad] of the open-loop motion (within the limits from the start pose)."""
    return np.array([0.5, 0.4, 0.4, 0.8, 0.6, 1.0])[: params.n_joints]


def motion_torques(ref: PinocchioArm, q0: np.ndarray, *, T: float = SAMPLE_TIME,
                   duration: float = MOTION_DURATION) -> np.ndarray:
    """(N, n) torques: inverse dynamics (with damping) of q0 + A (1 - cos(2 pi t / duration)) / 2 at each
    sample's midpoint, so that the arm goes out by A and back, every velocity crossing zero once."""
    A = motion_amplitudes(ref.params)
    w = 2 * math.pi / duration
    t = (np.arange(round(duration / T)) + 0.5) * T
    q = q0 + A * (1 - np.cos(w * t[:, None])) / 2
    qd = A * w * np.sin(w * t[:, None]) / 2
    qdd = A * w * w * np.cos(w * t[:, None]) / 2
    return np.array([ref.inverse_dynamics(a, b, c) for a, b, c in zip(q, qd, qdd)])


def reference_motion(ref: PinocchioArm, q0: np.ndarray, torques: np.ndarray, T: float = SAMPLE_TIME,
                     *, rtol: float = 1e-11, max_step: float = math.inf) -> np.ndarray:
    """(N + 1, n) joint angles at the samples: ABA (damping included) by DOP853, torque held per sample."""
    n = ref.n_joints
    y = np.concatenate([q0, np.zeros(n)])
    out = [q0.copy()]
    for u in torques:
        def rhs(_t, s, u=u):
            return np.concatenate([s[n:], ref.forward_dynamics(s[:n], s[n:], u)])
        sol = solve_ivp(rhs, (0.0, T), y, method="DOP853", rtol=rtol, atol=rtol * 1e-1, max_step=max_step)
        require(sol.success, f"the reference integration failed: {sol.message}")
        y = sol.y[:, -1]
        out.append(y[:n].copy())
    return np.array(out)


def mujoco_motion(robot: str, q0: np.ndarray, torques: np.ndarray, timestep: float,
                  T: float = SAMPLE_TIME) -> np.ndarray:
    params = arm_params(robot)
    arm = MujocoArm(robot, friction=FrictionTable.viscous_only(params), timestep=timestep)
    arm.reset(q0)
    return np.array([q0] + [arm.step(u, T)[0] for u in torques])


def motion_cases(robot: str, timestep: float = DEFAULT_TIMESTEP, *, halvings: int = 2,
                 verify_reference: bool = True) -> list[Case]:
    """The open-loop motion gap at `timestep` and its observed order over `halvings` halvings; with
    `verify_reference`, also the reference's own error (a 4x costlier integration)."""
    ref = PinocchioArm(robot)
    q0 = start_pose(ref.params)
    torques = motion_torques(ref, q0)
    exact = reference_motion(ref, q0, torques)
    # DOP853 meets rtol 1e-11 in one step per sample here; a run forced to 4 steps per sample at rtol 1e-13
    # bounds the reference's own error
    if verify_reference:
        fine = reference_motion(ref, q0, torques, rtol=1e-13, max_step=T_QUARTER)
        converged = float(np.abs(fine - exact).max())
    gaps = [float(np.abs(mujoco_motion(robot, q0, torques, timestep / 2 ** k) - exact).max())
            for k in range(halvings + 1)]
    orders = [math.log2(a / b) for a, b in zip(gaps, gaps[1:])]
    worst = max(abs(1.0 - p) for p in orders)
    excursion = float(np.abs(exact - q0).max())
    cases = [
        Case(f"{robot}: open-loop motion, no Coulomb, 2 s: max |q - q_pin| [rad]", gaps[0], MOTION_TOL,
             f"dt = {timestep:g} s; gaps as dt halves: " + ", ".join(f"{g:.2e}" for g in gaps)
             + f"; excursion {excursion:.2f} rad"),
        Case(f"{robot}: open-loop motion: observed order |1 - p|", worst, ORDER_TOL,
             "p = " + ", ".join(f"{p:.3f}" for p in orders)),
    ]
    if verify_reference:
        # the reference must be far more accurate than the smallest gap it judges (~1e-5 rad)
        cases.append(Case(f"{robot}: open-loop reference, DOP853 vs 4 steps per sample at rtol 1e-13 [rad]",
                          converged, 1e-7))
    return cases


def creep_velocity(arm: MujocoArm, q: np.ndarray, held: np.ndarray) -> np.ndarray:
    """The steady creep velocity qd [rad/s] of MuJoCo's soft friction constraints when, at q and with every
    joint stuck, the symmetric frictionloss must hold the torques `held` [N m].

    MuJoCo's constraint force is f = -(A + R)^-1 (a_u - a_ref) with A = M^-1 (the rows are the dofs),
    a_u = M^-1 held, R = (1 - d)/d diag(dof_invweight0) and a_ref = -b qd, b = 2 / (d_max timeconst); the
    acceleration a_u + A f vanishes at qd = (A + R) A^-1 R (A + R)^-1 a_u / b (one dof: (1 - d)/d a_u / b)."""
    timeconst = arm.settings.resolved_solref()[0]
    d0, dmax = arm.settings.solimp_friction[:2]
    b = 2.0 / (dmax * timeconst)
    A = np.linalg.inv(arm.mass_matrix(q))
    R = np.diag((1 - d0) / d0 * arm.model.dof_invweight0)
    a_u = A @ held
    return (A + R) @ np.linalg.solve(A, R @ np.linalg.solve(A + R, a_u)) / b


def creep_cases(robot: str, timestep: float = DEFAULT_TIMESTEP, *, fraction: float = 0.9,
                duration: float = 1.0) -> list[Case]:
    """Each joint in turn held at `fraction` of each edge of its band, the others by gravity alone: the worst
    drift, and the final velocity against `creep_velocity`."""
    arm = MujocoArm(robot, timestep=timestep)
    p = arm.params
    q0 = start_pose(p)
    g = arm.gravity_torque(q0)
    worst_rel, worst_drift = 0.0, 0.0
    steps = round(duration / SAMPLE_TIME)
    for j in range(arm.n_joints):
        for edge in (p.fc_pos[j], -p.fc_neg[j]):
            tau = g.copy()
            tau[j] += fraction * edge
            arm.reset(q0)
            drift = max(float(np.abs(arm.step(tau, SAMPLE_TIME)[0] - q0).max()) for _ in range(steps))
            predicted = creep_velocity(arm, q0, tau - g - arm.friction.offset)
            worst_rel = max(worst_rel, float(np.linalg.norm(arm.qd - predicted) / np.linalg.norm(predicted)))
            worst_drift = max(worst_drift, drift)
    label = f"{robot}: creep, one joint at {fraction:.0%} of a band edge, {duration:g} s"
    return [
        # the single joint's creep level with these settings is ~1e-6 rad/s; the arm's is ~1e-7 rad/s
        Case(f"{label}: drift [rad]", worst_drift, 1e-6, f"{2 * arm.n_joints} holds"),
        # the formula is the steady state at q0; the pose moves < 1e-7 rad, measured agreement ~2e-4
        Case(f"{label}: |qd - qd_creep| / |qd_creep|", worst_rel, 1e-2, "qd_creep: the soft-constraint formula"),
    ]


CLOSED_LOOP_FRICTIONLESS = 2.0  # [s]
CLOSED_LOOP_FRICTION = 4.0  # [s]: the full trial, N = 400
REST_TOL = 1e-6  # [rad]: MuJoCo's creep level with these friction settings (~1e-7 rad/s, the creep rows) over 2 s


def closed_loop_gaps(robot: str, friction: str, duration: float, timestep: float = DEFAULT_TIMESTEP, *,
                     halvings: int = 2) -> tuple[list[float], float]:
    """max |x_mujoco - x_reference| [rad] of the closed loop at timestep / 2^k, k = 0..halvings, and the
    excursion max |r - r[0]| [rad]."""
    from ..control.design import InverseDynamicsFeedForward, cosine_reference, design_pid
    from ..plants.reference import ReferenceArm

    p = arm_params(robot)
    q0 = start_pose(p)
    design = design_pid(p, q0)
    ref = cosine_reference(p, q0, duration=duration)
    ff = InverseDynamicsFeedForward(p)

    def run(plant):
        return run_episode(plant, ref, controller=design.controller(), feedforward=ff, noise_variance=0.0).x

    exact = run(ReferenceArm(robot, friction=friction))
    gaps = [float(np.abs(run(MujocoArm(robot, friction=friction, timestep=timestep / 2 ** k)) - exact).max())
            for k in range(halvings + 1)]
    return gaps, float(np.abs(ref.r - q0).max())


def closed_loop_cases(robot: str, timestep: float = DEFAULT_TIMESTEP, *, halvings: int = 2) -> list[Case]:
    """The closed loop without and with friction: gap at `timestep` and observed order (module docstring)."""
    cases = []
    for friction, duration, label in (("none", CLOSED_LOOP_FRICTIONLESS, "frictionless"),
                                      ("table", CLOSED_LOOP_FRICTION, "table friction, reversals on every joint")):
        gaps, excursion = closed_loop_gaps(robot, friction, duration, timestep, halvings=halvings)
        orders = [math.log2(a / b) for a, b in zip(gaps, gaps[1:])]
        cases += [
            Case(f"{robot}: closed loop PID + FF, {label}, {duration:g} s: max |q - q_ref| [rad]", gaps[0], MOTION_TOL,
                 f"dt = {timestep:g} s; gaps as dt halves: " + ", ".join(f"{g:.2e}" for g in gaps)
                 + f"; excursion {excursion:.2f} rad"),
            Case(f"{robot}: closed loop, {label}: observed order |1 - p|", max(abs(1.0 - p) for p in orders),
                 ORDER_TOL, "p = " + ", ".join(f"{p:.3f}" for p in orders)),
        ]
    return cases


def rest_case(robot: str, timestep: float = DEFAULT_TIMESTEP, duration: float = 2.0) -> Case:
    """The arm held at its start pose by the PID whose integral is preloaded with ĝ(q0), table friction: the
    largest drift max |x - q0| [rad] on MuJoCo and on the reference arm."""
    from ..control.design import InverseDynamicsFeedForward, design_pid
    from ..plants.reference import ReferenceArm
    from ..control.reference import Reference

    p = arm_params(robot)
    q0 = start_pose(p)
    N = round(duration / SAMPLE_TIME)
    ref = Reference(SAMPLE_TIME, np.tile(q0, (N, 1)), np.zeros((N, p.n_joints)), "rest")
    design = design_pid(p, q0)
    ff = InverseDynamicsFeedForward(p)
    drift = {}
    for name, plant in (("mujoco", MujocoArm(robot, timestep=timestep)), ("reference", ReferenceArm(robot))):
        ep = run_episode(plant, ref, controller=design.controller(), feedforward=ff, noise_variance=0.0)
        drift[name] = float(np.abs(ep.x - q0).max())
    return Case(f"{robot}: at rest against gravity under the preloaded PID, {duration:g} s: drift [rad]",
                max(drift.values()), REST_TOL, ", ".join(f"{k} {v:.2e}" for k, v in drift.items()))


def format_arm_table(cases: list[Case]) -> str:
    """The arm's rows as a text table; gaps carry the unit their name states (rad, m, relative, or a ratio)."""
    return format_table(cases, gap="gap")


def run_crosscheck_robot(robot: str = "puma560", timestep: float = DEFAULT_TIMESTEP) -> list[Case]:
    """Every arm case above for `robot`; a failure is a row with `passed` False."""
    require(robot in ROBOTS, f"unknown robot {robot!r}; choose one of {list(ROBOTS)}")
    cases = rigid_body_cases(robot)
    if robot == "puma560":
        cases += [holding_torque_case(), link1_mass_case()]
    cases += tool_frame_cases(robot)
    cases += motion_cases(robot, timestep)
    cases += creep_cases(robot, timestep)
    cases += closed_loop_cases(robot, timestep)
    cases.append(rest_case(robot, timestep))
    return cases


# --- one registry of tables -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Suite:
    """One cross-check table, named in `SUITES` by what it checks (`mjilc crosscheck --robot NAME`).

    rows: (timestep [s], figure path or None) -> the rows (each with `passed`); table: rows -> the text table;
    figure: whether the suite draws `--figure` (the single joint's LuGre breakaway and hysteresis figure)."""

    name: str
    rows: Callable[[float, Any], list]
    table: Callable[[list], str]
    figure: bool = False


def _joint_rows(timestep: float, figure: Any) -> list[Case]:
    """`run_crosscheck` of the paper's joint (`JointParams()`), `figure` its LuGre figure."""
    return run_crosscheck(JointParams(), timestep, figure=figure)


def _robot_rows(robot: str, timestep: float) -> list[Case]:
    """`run_crosscheck_robot(robot)` after the check `mjilc crosscheck --robot` makes before anything runs: the
    Pinocchio reference's extra (a one-line ConfigError naming `pip install 'mjilc[reference]'`)."""
    from ..plants.pinocchio import import_pinocchio

    import_pinocchio()
    return run_crosscheck_robot(robot, timestep)


def _servo_rows(timestep: float, figure: Any) -> list:
    """The xl330 servo's rows (docs/servo.md): MuJoCo against the scipy reference over the bench's logs."""
    from ..servo.crosscheck import run_crosscheck_servo

    return run_crosscheck_servo(timestep)


def _servo_table(cases: list) -> str:
    from ..servo.crosscheck import format_servo_table

    return format_servo_table(cases)


def _robot_suite(robot: str) -> Suite:
    """The arm `robot`'s suite (`run_crosscheck_robot`, `format_arm_table`)."""
    return Suite(robot, lambda timestep, figure: _robot_rows(robot, timestep), format_arm_table)


#: name -> its table: the paper's single joint (`mjilc crosscheck`'s default), each named arm (`ROBOTS`), the
#: xl330 servo. Each is a different set of checks against a different reference, so each has its own rows and
#: format; the choice among them is by name only.
SUITES: dict[str, Suite] = {"single_joint": Suite("single_joint", _joint_rows, format_table, figure=True),
                            **{robot: _robot_suite(robot) for robot in ROBOTS},
                            "xl330": Suite("xl330", _servo_rows, _servo_table)}
DEFAULT_SUITE = "single_joint"


def suite(name: str | None = DEFAULT_SUITE, *, figure: Any = None) -> Suite:
    """The table `name` names (`SUITES`; None, the former spelling of the default, is `DEFAULT_SUITE`, kept for
    old callers), checked before anything runs: an unknown name, or a `figure` asked of a suite that draws none,
    is a one-line ConfigError."""
    name = DEFAULT_SUITE if name is None else name
    require(isinstance(name, str) and name in SUITES, f"unknown robot {name!r}; choose one of {list(SUITES)}")
    found = SUITES[name]
    require(figure is None or found.figure, f"--figure is the single joint's LuGre figure; {name!r} draws none "
                                            f"(drop --figure, or check {DEFAULT_SUITE!r})")
    return found


def crosscheck_cases(robot: str | None = DEFAULT_SUITE, timestep: float = DEFAULT_TIMESTEP, *, figure=None) -> list:
    """The rows of `mjilc crosscheck [--robot ROBOT]`: the suite `robot` names (`SUITES`; the single joint's
    `run_crosscheck` of the paper's joint by default, `figure` its LuGre figure; a named arm's
    `run_crosscheck_robot(robot)`; the xl330 servo's)."""
    return suite(robot, figure=figure).rows(timestep, figure)


def crosscheck_table(cases: list, robot: str | None = DEFAULT_SUITE) -> str:
    """The rows as `mjilc crosscheck [--robot ROBOT]` prints them: the format of the suite `robot` names."""
    return suite(robot).table(cases)


run_crosscheck_arm = run_crosscheck_robot  # former name (docs/architecture.md, "Old paths"), kept for old callers

__all__ = ["BREAKAWAY_RATE", "BREAKAWAY_SPEED", "BREAKAWAY_T", "CLOSED_LOOP_FRICTION",
           "CLOSED_LOOP_FRICTIONLESS", "Case", "DEFAULT_SUITE", "FK_TOL", "HYSTERESIS_AMPLITUDE",
           "HYSTERESIS_FREQUENCY", "MOTION_DURATION", "MOTION_TOL", "ORDER_TOL", "OffsetCoulombJoint",
           "REST_TOL", "RIGID_TOL", "SAMPLE_TIME", "SUITES", "Suite", "T_QUARTER", "Trace", "breakaway",
           "check_poses", "closed_loop_cases", "closed_loop_gap", "closed_loop_gaps", "creep_cases",
           "creep_velocity", "crosscheck_cases", "crosscheck_table", "default_asymmetric", "default_lugre",
           "default_stribeck", "format_arm_table", "format_table", "friction_cases", "holding_torque_case",
           "hysteresis", "link1_mass_case", "loop_work", "lugre_cases", "lugre_closed_loop_gap",
           "lugre_trace", "motion_amplitudes", "motion_cases", "motion_torques", "mujoco_motion",
           "open_loop_gap", "plant_gap", "reference_motion", "rest_case", "rigid_body_cases",
           "run_crosscheck", "run_crosscheck_robot", "spin_down", "stick_slip_torques", "suite",
           "tool_frame_cases"]
