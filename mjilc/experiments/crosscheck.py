"""MuJoCo against the exact plant (eq. 28-29): open-loop torque sequences and the paper's closed loop.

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

import numpy as np

from ..loop import run_episode
from ..params import ControllerParams, JointParams
from ..plants import AnalyticJoint, MujocoJoint, Plant
from ..plants.joint_friction import AsymmetricCoulomb, LuGre, PlantFriction, Stribeck
from ..plants.integrated import IntegratedJoint
from ..plants.lugre import LuGreJoint, lugre_torque
from ..plants.mujoco import DEFAULT_TIMESTEP, LUGRE_SETTINGS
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
    both plants' breakaway and hysteresis curves (`mjilc.plots.lugre_figure`), or None."""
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
        from ..plots import lugre_figure

        lugre_figure({"exact (LSODA)": ex_b, f"MuJoCo (euler, {timestep:g} s)": mj_b},
                     {"exact (LSODA)": ex_h, f"MuJoCo (euler, {timestep:g} s)": mj_h}, fr, figure)
    return cases


__all__ = ["BREAKAWAY_RATE", "BREAKAWAY_SPEED", "BREAKAWAY_T", "Case", "HYSTERESIS_AMPLITUDE",
           "HYSTERESIS_FREQUENCY", "OffsetCoulombJoint", "Trace", "breakaway", "closed_loop_gap",
           "default_asymmetric", "default_lugre", "default_stribeck", "format_table", "friction_cases",
           "hysteresis", "loop_work", "lugre_cases", "lugre_closed_loop_gap", "lugre_trace", "open_loop_gap",
           "plant_gap", "run_crosscheck", "spin_down", "stick_slip_torques"]
