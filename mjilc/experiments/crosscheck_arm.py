"""The arm in MuJoCo against the independent Pinocchio model, the table's check figure and closed forms.

`run_crosscheck_arm("puma560" | "two_link")` returns `Case` rows (name, gap, tolerance, passed, detail), the
rows of `mjilc crosscheck --robot` (`format_table` prints them):

  * rigid-body dynamics at the named poses plus seeded random ones within the joint limits:
    ||M - M_ref||_F / ||M||_F and ||g - g_ref|| / max(||g||, 1 N m), MuJoCo (mj_fullM, mj_inverse) against
    Pinocchio (CRBA, computeGeneralizedGravity), both <= 1e-9; the bias C qd + g likewise; two_link also
    against its textbook closed form;
  * the table's check figure: the torque that holds the PUMA 560 at qn, to the digits quoted;
  * link 1's mass: 0 (the table), MuJoCo's minimum and 10 kg give the same M and g (its centre of mass is on
    the fixed joint-1 axis);
  * the tool frame: MuJoCo's site, Pinocchio's frame and the plain DH product agree to rounding;
  * open-loop motion (no Coulomb friction, the table's viscous damping kept): the torque held over each sample
    T = 10 ms is the rigid-body inverse dynamics of a cosine out-and-back motion from the start pose; MuJoCo
    against Pinocchio's ABA integrated by scipy (DOP853, rtol 1e-11) over 2 s; the gap and its observed
    order as MuJoCo's timestep halves (semi-implicit Euler: first order);
  * creep: with the table's friction, one joint held by a torque at 90 % of its Coulomb band's edge (the
    others by gravity alone) for 1 s; the drift, and the final velocity against the steady creep of MuJoCo's
    soft friction constraints (`creep_velocity`);
  * the closed loop (`mjilc.arm_control`: the design-rule PID at T = 10 ms, the inverse-dynamics feed-forward
    of the exact table, gravity preloaded into the integral, no noise), MuJoCo against the reference arm
    (`ReferenceArm`: Pinocchio + exact stick-slip): without friction on 2 s of the cosine out-and-back, and with
    the table's friction on 4 s of it (every joint reverses three times and rests at t = 0, 2, 4 s); the gap and
    its observed order as MuJoCo's timestep halves;
  * the arm at rest against gravity under the preloaded PID (a constant reference at the start pose, the
    table's friction), on both plants, 2 s: the drift.
Tolerances and measured gaps: docs/arm.md.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import require
from ..plants.arm import FrictionTable, MujocoArm
from ..plants.mujoco import DEFAULT_TIMESTEP
from ..plants.pinocchio_arm import PinocchioArm
from ..robots import (MUJOCO_MIN_MASS, PUMA560_HOLDING_TORQUE_QN, ROBOTS, ArmParams, TwoLinkParams, arm_params,
                      forward_kinematics)
from . import crosscheck
from .crosscheck import Case

RIGID_TOL = 1e-9  # relative gap of M and g: far above rounding (~1e-16 measured), far below any modelling slip
FK_TOL = 1e-12  # [m], [rad]: rounding in a chain of 6 transforms with lengths <= 1.2 m (~1e-16 measured)
MOTION_TOL = 1e-4  # [rad] at the default timestep, the closed-loop goal of the single joint
ORDER_TOL = 0.1  # |1 - p|: the observed order p within [0.9, 1.1] (first-order integrator)
SAMPLE_TIME = 0.01  # [s]
MOTION_DURATION = 2.0  # [s]
T_QUARTER = SAMPLE_TIME / 4


def start_pose(params: ArmParams) -> np.ndarray:
    """qn for the PUMA 560, "down" (hanging) for the two-link arm: started horizontal, the light arm's open-loop
    error grows through gravity's unstable curvature (1.6e-3 rad at dt = 1e-4 s against 3.8e-5 hanging)."""
    return params.pose("qn" if "qn" in params.poses else "down")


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


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle [rad] of Ra^T Rb, by atan2 of its skew and symmetric parts (accurate near 0)."""
    R = Ra.T @ Rb
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = 0.5 * (np.trace(R) - 1.0)
    return float(math.atan2(s, c))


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
    from ..arm_control import InverseDynamicsFeedForward, cosine_reference, design_pid, start_pose as arm_start
    from ..loop import run_episode
    from ..plants.reference_arm import ReferenceArm

    p = arm_params(robot)
    q0 = arm_start(p)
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
    from ..arm_control import InverseDynamicsFeedForward, design_pid, start_pose as arm_start
    from ..loop import run_episode
    from ..plants.reference_arm import ReferenceArm
    from ..reference import Reference

    p = arm_params(robot)
    q0 = arm_start(p)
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


def format_table(cases: list[Case]) -> str:
    """The rows as a text table; gaps carry the unit their name states (rad, m, relative, or a ratio)."""
    return crosscheck.format_table(cases, gap="gap")


def run_crosscheck_arm(robot: str = "puma560", timestep: float = DEFAULT_TIMESTEP) -> list[Case]:
    """Every case above for `robot`; a failure is a row with `passed` False."""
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


__all__ = ["check_poses", "closed_loop_cases", "closed_loop_gaps", "creep_cases", "rest_case", "creep_velocity", "format_table", "holding_torque_case", "link1_mass_case", "motion_cases",
           "rigid_body_cases", "rotation_angle", "run_crosscheck_arm", "tool_frame_cases"]
