"""StickSlipArm: the n-joint arm with exact per-joint Coulomb stick-slip. The exact single joints first, then two
decoupled joints, then coupled joints against an independent fine time-stepping integration, then properties
of the stick QP and of the motion, then bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

from mjilc import AnalyticJoint, ConfigError, JointParams
from mjilc.experiments.crosscheck import stick_slip_torques
from mjilc.plants import AsymmetricCoulomb, IntegratedJoint
from mjilc.model.friction import PerJointFriction
from mjilc.plants.stickslip import ArmFriction, StickSlipArm, stick_qp

T = 0.01
J = 0.0094


def const_mass(M):
    M = np.array(M, dtype=float)
    return lambda q: M


def no_bias(n):
    z = np.zeros(n)
    return lambda q, qd: z


def run(arm, torques, duration=T):
    """The states (q, qd) after each held torque, shape (N, 2n)."""
    return np.array([np.r_[arm.step(u, duration)] for u in torques])


# --- the exact single joint -----------------------------------------------------------------------------------

# The arm's DOP853 runs at rtol 1e-10, atol 1e-12 on |q| <= ~6 rad over these sequences, a local error budget of
# ~6e-10 rad per step; on this linear ODE the measured gap is ~1e-14 rad (docs/stickslip.md), so 1e-9 rad is
# the brief's bound with ample margin, not a fit to the measurement.
SINGLE_TOL = 1e-9


@pytest.mark.parametrize("seed, fv", [(0, 0.01), (1, 0.0)])
def test_one_joint_equals_the_analytic_joint(seed, fv):
    p = JointParams(fv=fv)
    exact = AnalyticJoint(p)
    arm = StickSlipArm(const_mass([[p.J]]), no_bias(1), p.fv, p.fc, p.fc)
    u = stick_slip_torques(seed)
    x = np.array([exact.step(uk, T) for uk in u])
    y = run(arm, u)
    assert np.max(np.abs(y[:, 0] - x[:, 0])) <= SINGLE_TOL
    assert np.max(np.abs(y[:, 1] - x[:, 1])) <= SINGLE_TOL
    # the sequence really sticks and slips, and the arm sticks exactly where the closed form does
    assert 20 <= np.sum(x[:, 1] == 0.0) <= len(u) - 20
    np.testing.assert_array_equal(y[:, 1] == 0.0, x[:, 1] == 0.0)
    assert arm.stats["stops"] >= 4


@pytest.mark.parametrize("seed", [3])
def test_one_asymmetric_joint_equals_the_integrated_joint(seed):
    fr = AsymmetricCoulomb(fc_pos=0.25, fc_neg=0.15, fv=0.01)
    exact = IntegratedJoint(JointParams(J=J), fr)  # DOP853 with its own stop events, ~1e-11 rad
    arm = StickSlipArm(const_mass([[J]]), no_bias(1), fr.fv, fr.fc_pos, fr.fc_neg)
    u = stick_slip_torques(seed)
    x = np.array([exact.step(uk, T) for uk in u])
    y = run(arm, u)
    assert np.max(np.abs(y[:, :1] - x[:, :1])) <= SINGLE_TOL  # as above; IntegratedJoint adds ~1e-11 rad
    assert np.max(np.abs(y[:, 1:] - x[:, 1:])) <= SINGLE_TOL
    np.testing.assert_array_equal(y[:, 1] == 0.0, x[:, 1] == 0.0)


def test_one_joint_takes_floats_and_breaks_away_only_beyond_the_band():
    arm = StickSlipArm(const_mass([[J]]), no_bias(1), 0.01, 0.25, 0.15)
    for u in (0.25, -0.15, 0.0, 0.1):  # on or inside the band's edges: stuck
        assert arm.step(u, 1.0) == (0.0, 0.0)  # floats in, floats out for one joint
    q, qd = arm.step(0.25 * (1 + 1e-6), 1.0)
    assert qd > 0
    arm.reset(0.0, 0.0)
    q, qd = arm.step(np.array([-0.15 * (1 + 1e-6)]), 1.0)  # an array in, arrays out
    assert q.shape == qd.shape == (1,) and qd[0] < 0


def test_two_decoupled_joints_equal_two_single_joints():
    p1 = JointParams(J=0.0094, fc=0.2, fv=0.01)
    fr2 = AsymmetricCoulomb(fc_pos=0.1, fc_neg=0.3, fv=0.02)
    J2 = 0.02
    a1, a2 = AnalyticJoint(p1), IntegratedJoint(JointParams(J=J2), fr2)
    arm = StickSlipArm(const_mass(np.diag([p1.J, J2])), no_bias(2), [p1.fv, fr2.fv], [p1.fc, fr2.fc_pos],
                       [p1.fc, fr2.fc_neg])
    u = np.c_[stick_slip_torques(4, segments=12), stick_slip_torques(5, segments=12, peak=0.6)]
    x1 = np.array([a1.step(uk, T) for uk in u[:, 0]])
    x2 = np.array([a2.step(uk, T) for uk in u[:, 1]])
    y = run(arm, u)
    assert np.max(np.abs(y[:, [0, 2]] - x1)) <= SINGLE_TOL  # each joint is its single joint (reason above)
    assert np.max(np.abs(y[:, [1, 3]] - x2)) <= SINGLE_TOL
    # both joints stick and slip, at different times
    assert (y[:, 2] == 0).any() and (y[:, 3] == 0).any() and ((y[:, 2] == 0) != (y[:, 3] == 0)).any()


def test_simultaneous_stops_and_frictionless_joints():
    # two identical decoupled joints with the same motion stop at the same instant (two events at one time), and
    # a joint without Coulomb friction (band [0, 0]) reverses through zero velocity without sticking
    p = JointParams()
    arm = StickSlipArm(const_mass(np.diag([p.J, p.J])), no_bias(2), [p.fv] * 2, [p.fc] * 2, [p.fc] * 2)
    exact = AnalyticJoint(p)
    u = stick_slip_torques(6, segments=10)
    x = np.array([exact.step(uk, T) for uk in u])
    y = run(arm, np.c_[u, u])
    assert np.max(np.abs(y[:, [0, 1]] - x[:, [0]])) <= SINGLE_TOL  # each is the single joint (reason above)
    assert np.max(np.abs(y[:, [2, 3]] - x[:, [1]])) <= SINGLE_TOL
    np.testing.assert_array_equal(y[:, 2] == 0, x[:, 1] == 0)  # both stuck exactly when the closed form is
    np.testing.assert_array_equal(y[:, 3] == 0, x[:, 1] == 0)
    p0 = JointParams(fc=0.0)
    arm = StickSlipArm(const_mass([[p0.J]]), no_bias(1), p0.fv, 0.0, 0.0)
    exact = AnalyticJoint(p0)
    u = np.sin(np.arange(200) * 0.1) * 0.05
    x = np.array([exact.step(uk, T) for uk in u])
    y = run(arm, u)
    assert np.max(np.abs(y - x)) <= SINGLE_TOL


# --- coupled joints against an independent integration ------------------------------------------------------------

def time_stepping(mass, bias, fv, hi, lo, q0, torques, dt):
    """Independent reference for two joints: Moreau's event-free time stepping, first order in dt.

    Each substep solves the velocity-level friction problem M (v+ - v) = dt (tau - h - f_v v+ - f),
    f_i = f_c+ (v+_i > 0), -f_c- (v+_i < 0), in the band (v+_i = 0), by trying the nine sign patterns of v+
    in closed form (2x2), then q+ = q + dt v+. Plain floats; shares nothing with StickSlipArm's QP or events.
    Returns the states (q1, q2, v1, v2) at the end of each held torque, shape (N, 4)."""
    m = int(round(T / dt))
    q1, q2 = q0
    v1 = v2 = 0.0
    out = []
    for tau1, tau2 in torques:
        for _ in range(m):
            (M11, M12), (_, M22) = mass((q1, q2))
            h1, h2 = bias((q1, q2), (v1, v2))
            A11, A12, A22 = M11 + dt * fv[0], M12, M22 + dt * fv[1]
            r1 = M11 * v1 + M12 * v2 + dt * (tau1 - h1)
            r2 = M12 * v1 + M22 * v2 + dt * (tau2 - h2)
            new = None
            if lo[0] <= r1 / dt <= hi[0] and lo[1] <= r2 / dt <= hi[1]:
                new = (0.0, 0.0)  # both stuck
            for s2 in (1, -1):  # joint 1 stuck, joint 2 moving in direction s2
                w2 = (r2 - dt * (hi[1] if s2 > 0 else lo[1])) / A22
                if new is None and w2 * s2 > 0 and lo[0] <= (r1 - A12 * w2) / dt <= hi[0]:
                    new = (0.0, w2)
            for s1 in (1, -1):  # joint 2 stuck, joint 1 moving
                w1 = (r1 - dt * (hi[0] if s1 > 0 else lo[0])) / A11
                if new is None and w1 * s1 > 0 and lo[1] <= (r2 - A12 * w1) / dt <= hi[1]:
                    new = (w1, 0.0)
            det = A11 * A22 - A12 * A12
            for s1 in (1, -1):  # both moving
                for s2 in (1, -1):
                    b1 = r1 - dt * (hi[0] if s1 > 0 else lo[0])
                    b2 = r2 - dt * (hi[1] if s2 > 0 else lo[1])
                    w1, w2 = (A22 * b1 - A12 * b2) / det, (A11 * b2 - A12 * b1) / det
                    if new is None and w1 * s1 > 0 and w2 * s2 > 0:
                        new = (w1, w2)
            assert new is not None  # the velocity problem is strictly convex: one pattern always fits
            v1, v2 = new
            q1 += dt * v1
            q2 += dt * v2
        out.append((q1, q2, v1, v2))
    return np.array(out)


# Two-link planar arm in a vertical plane (q1 from the horizontal, q2 relative), textbook closed form:
M1, M2, L1, LC1, LC2, I1, I2, G = 1.0, 0.8, 0.5, 0.25, 0.2, 0.02, 0.012, 9.81


def two_link_mass(q):
    c2 = math.cos(q[1])
    a = M2 * L1 * LC2 * c2
    m22 = M2 * LC2 ** 2 + I2
    return ((M1 * LC1 ** 2 + I1 + M2 * L1 ** 2 + m22 + 2 * a, m22 + a), (m22 + a, m22))


def two_link_bias(q, qd, g=G):
    k = M2 * L1 * LC2 * math.sin(q[1])
    g2 = M2 * LC2 * g * math.cos(q[0] + q[1])
    return (-k * (2 * qd[0] * qd[1] + qd[1] ** 2) + (M1 * LC1 + M2 * L1) * g * math.cos(q[0]) + g2,
            k * qd[0] ** 2 + g2)


def two_link_arm(fv, hi, lo, g=G):
    return StickSlipArm(lambda q: np.array(two_link_mass(q)), lambda q, qd: np.array(two_link_bias(q, qd, g)),
                        fv, hi, [-x for x in lo])


def assert_first_order_convergence(arm, mass, bias, fv, hi, lo, q0, u, bound):
    """The reference at dt and dt/2 approaches the arm at its first order: the gap halves with dt (a bias in
    the arm would leave a floor, and the ratio would fall towards 1)."""
    y = run(arm, u)
    gaps = []
    for dt in (2e-5, 1e-5):
        ref = time_stepping(mass, bias, fv, hi, lo, q0, u, dt)
        gaps.append(np.max(np.abs(ref[:, :2] - y[:, :2])))
    assert gaps[1] <= bound
    assert 1.6 <= gaps[0] / gaps[1] <= 2.4  # measured 2.00 in both cases (docs/stickslip.md)
    return y


def test_coupled_constant_inertia_against_time_stepping():
    Mc = ((0.02, 0.006), (0.006, 0.01))
    fv, hi, lo = (0.01, 0.005), (0.2, 0.1), (-0.15, -0.12)
    rng = np.random.default_rng(1)
    u = np.repeat(rng.uniform(-0.4, 0.4, (8, 2)), 10, axis=0)
    arm = StickSlipArm(const_mass(Mc), no_bias(2), fv, hi, [-x for x in lo])
    # Moreau's scheme is first order: its gap here is 5.6e-5 rad at dt = 2e-5 s and 2.8e-5 rad at 1e-5 s
    # over a 1.2 rad motion (measured); 4e-5 rad bounds the finer one
    y = assert_first_order_convergence(arm, lambda q: Mc, lambda q, qd: (0.0, 0.0), fv, hi, lo, (0.0, 0.0), u,
                                       4e-5)
    assert arm.stats["stops"] >= 4 and (y[:, 2] == 0).sum() >= 5


def test_two_link_arm_with_gravity_against_time_stepping():
    fv, hi, lo = (0.05, 0.03), (1.0, 0.5), (-0.8, -0.6)
    q0 = (-0.6, 0.4)
    g0 = np.array(two_link_bias(q0, (0.0, 0.0)))
    # joint 1 swings while joint 2 is held, until gravity and the coupling pull joint 2's holding torque out of
    # its band within a sample; then reversals that stop joint 2 again
    u = np.array([g0 + (4.97, 1.44)] * 25 + [g0 + (-2.0, -0.5)] * 20 + [g0 + (-1.64, -1.05)] * 25)
    arm = two_link_arm(fv, hi, lo)
    arm.reset(q0)
    # first order again: 1.9e-5 rad at dt = 2e-5 s, 9.3e-6 rad at 1e-5 s (measured); 1.5e-5 rad bounds the latter
    y = assert_first_order_convergence(arm, two_link_mass, two_link_bias, fv, hi, lo, q0, u, 1.5e-5)
    assert arm.stats["breakaways"] >= 2 and arm.stats["stops"] >= 2  # both kinds of event inside samples
    assert (y[:, 3] == 0).sum() >= 20


# --- the stick QP --------------------------------------------------------------------------------------------

def test_stick_qp_coupling_decides_by_hand():
    # M = [[1, .5], [.5, 1]], both at rest, bands [-1, 1], b = (3.5, 0). Joint 2 alone feels no torque, but with
    # joint 2 held, joint 1 slips with a1 = 2.5 and joint 2's holding torque is -0.5*2.5 = -1.25, outside its
    # band: both slip, M a = b - (1, -1) = (2.5, 1), a = (8/3, -1/3) (a2 < 0 agrees with f2 = -1).
    sol = stick_qp(np.array([[1.0, 0.5], [0.5, 1.0]]), np.array([3.5, 0.0]), np.array([True, True]),
                   np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(sol.accel, [8 / 3, -1 / 3], rtol=1e-14)
    assert sol.friction.tolist() == [1.0, -1.0] and sol.direction.tolist() == [1, -1]
    # with b2 = -1.25 + 1.0 joint 2's holding torque is -0.25 N m: it sticks, a = (2.5, 0)
    sol = stick_qp(np.array([[1.0, 0.5], [0.5, 1.0]]), np.array([3.5, 1.0]), np.array([True, True]),
                   np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(sol.accel, [2.5, 0.0], rtol=1e-14)
    assert sol.accel[1] == 0.0 and sol.direction.tolist() == [1, 0]
    np.testing.assert_allclose(sol.friction, [1.0, -0.25], rtol=1e-14)


@settings(max_examples=80)
@given(st.integers(1, 6), st.integers(0, 2 ** 32 - 1))
def test_stick_qp_satisfies_its_optimality_conditions(n, seed):
    rng = np.random.default_rng(seed)
    R = rng.normal(size=(n, n))
    M = R @ R.T + 0.1 * np.eye(n)
    b = rng.normal(scale=2.0, size=n)
    at_rest = rng.random(n) < 0.7
    lo, hi = -rng.uniform(0, 1.5, n), rng.uniform(0, 1.5, n)
    sol = stick_qp(M, b, at_rest, lo, hi)
    a, f = sol.accel, sol.friction
    scale = 1.0 + np.max(np.abs(b))
    # Newton's law with the friction found: M a = b - f (rounding of a 6x6 solve, ~1e-13 of the scale)
    assert np.max(np.abs(M @ a - (b - f))) <= 1e-10 * scale
    assert np.all(f[~at_rest] == 0.0)
    stuck = at_rest & (sol.direction == 0)
    assert np.all(a[stuck] == 0.0)  # stuck joints: exactly no acceleration ...
    assert np.all((lo[stuck] <= f[stuck]) & (f[stuck] <= hi[stuck]))  # ... held inside their band
    up, down = sol.direction == 1, sol.direction == -1
    assert np.all(f[up] == hi[up]) and np.all(a[up] > 0)  # slipping joints: on the band's edge, moving with it
    assert np.all(f[down] == lo[down]) and np.all(a[down] < 0)
    # the dual box QP solved independently (scipy's bounded-variable least squares) gives the same torques:
    # 1/2 f'A f - f'c = 1/2 |L'f - L^-1 c|^2 + const with A = (M^-1)_ZZ = L L'
    Z = np.flatnonzero(at_rest)
    if Z.size:
        W = np.linalg.inv(M)
        A, c = W[np.ix_(Z, Z)], (W @ b)[Z]
        L = np.linalg.cholesky(A)
        ref = lsq_linear(L.T, np.linalg.solve(L, c), bounds=(lo[Z], hi[Z]), method="bvls", tol=1e-14)
        # bvls stops at its own KKT tolerance; the QP's conditioning (M's eigenvalues >= 0.1) keeps both within 1e-8
        np.testing.assert_allclose(f[Z], ref.x, atol=1e-8 * scale)


# --- properties of the motion ----------------------------------------------------------------------------------

def kinetic_energy(mass, y, n):
    q, qd = y[:n], y[n:]
    return 0.5 * qd @ np.asarray(mass(q)) @ qd


@settings(max_examples=20)
@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2), st.booleans())
def test_kinetic_energy_never_grows_without_torque(qd0, two_link):
    if two_link:  # Coriolis only (no gravity): M' - 2C is skew, so only friction changes the energy
        arm = two_link_arm((0.01, 0.005), (5.0, 1.0), (-4.0, -0.8), g=0.0)
        mass = two_link_mass
    else:
        Mc = ((0.02, 0.006), (0.006, 0.01))
        arm = StickSlipArm(const_mass(Mc), no_bias(2), (0.01, 0.0), (0.2, 0.15), (0.3, 0.12))
        mass = const_mass(Mc)
    arm.reset((0.3, -0.2), qd0)
    e = [kinetic_energy(mass, arm.state(), 2)]
    for _ in range(60):  # 0.6 s: on a grid of |qd0| <= 3 rad/s both arms came to rest within 0.5 s (measured)
        arm.step(np.zeros(2), T)
        e.append(kinetic_energy(mass, arm.state(), 2))
    e = np.array(e)
    # DOP853 at rtol 1e-10 perturbs the velocities by ~1e-10 relative, the energy by ~2e-10 of e[0]; friction
    # removes orders more per sample while anything moves
    assert np.all(np.diff(e) <= 1e-9 * e[0] + 1e-300)
    assert e[-1] == 0.0 and np.all(arm.qd == 0.0)  # the friction brought everything to rest, exactly


def test_torques_inside_the_bands_hold_the_arm_exactly():
    q0 = np.array([-0.6, 0.4])
    arm = two_link_arm((0.05, 0.03), (1.0, 0.5), (-0.8, -0.6))
    g0 = np.array(two_link_bias(q0, (0.0, 0.0)))
    arm.reset(q0)
    s0 = arm.state()
    for offset in ([0.99, 0.49], [-0.79, -0.59], [0.0, 0.0], [1.0, -0.6]):  # inside or on the band's edge
        for _ in range(20):
            arm.step(g0 + offset, T)
        np.testing.assert_array_equal(arm.state(), s0)  # bit for bit
    assert arm.stats["segments"] == 0  # nothing was integrated


def test_a_stuck_joint_stays_exactly_stuck_while_the_other_moves():
    # joint 2 has a wide band (20 N m), so the coupling torques from joint 1's motion never break it away
    arm = two_link_arm((0.05, 0.03), (1.0, 20.0), (-0.8, -20.0))
    q0 = np.array([-0.6, 0.4])
    arm.reset(q0)
    g0 = np.array(two_link_bias(q0, (0.0, 0.0)))
    u = [g0 + (3.0, 0.0)] * 20 + [g0 + (-3.0, 0.0)] * 20
    y = run(arm, u)
    assert np.abs(y[:, 2]).max() > 0.5  # joint 1 really moves (0.6 rad/s)
    assert np.all(y[:, 1] == q0[1]) and np.all(y[:, 3] == 0.0)


def test_state_round_trip_and_determinism():
    Mc = ((0.02, 0.006), (0.006, 0.01))
    u = np.repeat(np.random.default_rng(2).uniform(-0.4, 0.4, (4, 2)), 10, axis=0)

    def make():
        return StickSlipArm(const_mass(Mc), no_bias(2), (0.01, 0.005), (0.2, 0.1), (0.15, 0.12))

    a, b = make(), make()
    ya = run(a, u)
    np.testing.assert_array_equal(run(b, u), ya)  # deterministic, bit for bit
    b.reset()
    run(b, u[:20])
    s = b.state()
    c = make()
    c.set_state(s)
    np.testing.assert_array_equal(run(c, u[20:]), ya[20:])
    assert s.shape == (4,) and c.n_joints == 2
    assert isinstance(c.params, PerJointFriction) and c.params.fc_neg == (0.15, 0.12)


def test_runs_in_the_closed_loop_as_a_plant():
    # the core's loop drives the two-link arm with a PID whose integral is preloaded with gravity at r[0]: the arm
    # starts at rest in the right state, tracks, and the joint that reverses sticks at its turning point
    from mjilc.control.feedforward import PID
    from mjilc.core import Plant
    from mjilc.control.loop import run_episode
    from mjilc.control.reference import Reference

    class GravityPreload:
        def torque(self, reference, plant):
            return np.zeros_like(reference.r)

        def integral_preload(self, reference, plant):
            return np.array(two_link_bias(reference.r[0], (0.0, 0.0)))

    arm = two_link_arm((0.05, 0.03), (1.0, 0.5), (-0.8, -0.6))
    assert isinstance(arm, Plant)
    t = np.arange(100) * T
    r = np.c_[-0.6 + 0.2 * (1 - np.cos(2 * np.pi * t)), 0.4 + 0.1 * np.sin(np.pi * t)]
    ref = Reference(T, r, np.gradient(r, T, axis=0))
    ep = run_episode(arm, ref, controller=PID(60.0, 3.0, 150.0, T),
                     feedforward=GravityPreload(), noise_variance=0.0)
    assert ep.x.shape == (100, 2) and np.array_equal(ep.x[0], r[0])
    assert np.all(ep.velocity[:2] == 0.0)  # the preload holds the arm: it starts exactly at rest
    assert np.max(np.abs(ep.e)) <= 0.15  # measured 0.10 rad on joint 1: a PID alone lags (no inertia feed-forward)
    assert arm.stats["stops"] >= 5 and (ep.velocity[2:, 1] == 0.0).sum() >= 5  # joint 2 sticks at its reversals


# --- bad input ---------------------------------------------------------------------------------------------------

def one_line(excinfo, *words):
    msg = str(excinfo.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_non_positive_definite_mass():
    with pytest.raises(ConfigError) as e:
        StickSlipArm(const_mass([[1.0, 2.0], [2.0, 1.0]]), no_bias(2), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    one_line(e, "positive definite", "eigenvalues")
    with pytest.raises(ConfigError) as e:
        StickSlipArm(const_mass([[1.0, 0.1], [0.0, 1.0]]), no_bias(2), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    one_line(e, "symmetric")
    # positive definite at q = 0 only: caught along the motion
    arm = StickSlipArm(lambda q: np.array([[math.cos(q[0])]]), no_bias(1), 0.0, 0.1, 0.1)
    arm.reset([1.5], [10.0])
    with pytest.raises(ConfigError) as e:
        arm.step(0.0, 0.1)
    one_line(e, "positive definite")


@pytest.mark.parametrize("kwargs, words", [
    (dict(fv=[0.01, -0.1], fc_pos=[0.1, 0.1], fc_neg=[0.1, 0.1]), ["fv[1]", ">= 0"]),
    (dict(fv=[0.01, 0.1], fc_pos=[0.1, -0.1], fc_neg=[0.1, 0.1]), ["fc_pos[1]", ">= 0"]),
    (dict(fv=[0.01, 0.1], fc_pos=[0.1, 0.1], fc_neg=[-0.1, 0.1]), ["fc_neg[0]", ">= 0"]),
    (dict(fv=[0.01, 0.1], fc_pos=[0.1, 0.1, 0.1], fc_neg=[0.1, 0.1]), ["fc_pos has 3 values", "2 joints"]),
    (dict(fv=[0.01, math.nan], fc_pos=[0.1, 0.1], fc_neg=[0.1, 0.1]), ["fv[1]", "finite"]),
    (dict(fv=[[0.01, 0.1]], fc_pos=[0.1, 0.1], fc_neg=[0.1, 0.1]), ["fv", "1-D"]),
])
def test_bad_friction(kwargs, words):
    with pytest.raises(ConfigError) as e:
        StickSlipArm(const_mass(np.eye(2)), no_bias(2), **kwargs)
    one_line(e, *words)


def test_wrong_shapes():
    with pytest.raises(ConfigError) as e:
        StickSlipArm(const_mass(np.eye(3)), no_bias(2), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    one_line(e, "mass(q) must return shape (2, 2)")
    with pytest.raises(ConfigError) as e:
        StickSlipArm(const_mass(np.eye(2)), no_bias(3), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    one_line(e, "bias(q, qd) must return shape (2,)")
    with pytest.raises(ConfigError) as e:
        StickSlipArm(np.eye(2), no_bias(2), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    one_line(e, "mass must be a callable")
    arm = StickSlipArm(const_mass(np.eye(2)), no_bias(2), [0.0, 0.0], [0.1, 0.1], [0.1, 0.1])
    for call, words in [(lambda: arm.step([1.0, 2.0, 3.0], T), ["torque", "(2,)"]),
                        (lambda: arm.step(1.0, T), ["torque", "(2,)"]),
                        (lambda: arm.step([1.0, math.inf], T), ["torque", "finite"]),
                        (lambda: arm.step(["a", "b"], T), ["torque must be 2 real numbers"]),
                        (lambda: arm.step([1.0, 1.0], 0.0), ["duration"]),
                        (lambda: arm.reset([0.0], [0.0, 0.0]), ["q must have shape (2,)"]),
                        (lambda: arm.set_state(np.zeros(3)), ["state must have shape (4,)"])]:
        with pytest.raises(ConfigError) as e:
            call()
        one_line(e, *words)
