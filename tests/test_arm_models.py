"""The arm models: closed forms first (two-link M, C, g; PUMA 560 joint inertias and tool pose by hand),
then MuJoCo against the independent Pinocchio model, the generated assets, friction, determinism, bad input."""

import math
import sys
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjilc import ConfigError
from mjilc.experiments import crosscheck as cx
from mjilc.plants.arm import FrictionTable, MujocoArm, asset_path, mjcf_text
from mjilc.plants.pinocchio import PinocchioArm
from mjilc.model.robot import (MUJOCO_MIN_MASS, PUMA560_PUBLISHED_INERTIA, ROBOTS, Link, TwoLinkParams, arm_params,
                          forward_kinematics, puma560)

ROOT = Path(__file__).resolve().parents[1]
# Rounding: every quantity below is a sum of a few dozen products of O(1) numbers; 1e-12 relative is ~1e4 eps.
ROUNDING = 1e-12


@pytest.fixture(scope="module")
def puma():
    return MujocoArm("puma560", friction="none")


@pytest.fixture(scope="module")
def two():
    return MujocoArm("two_link", friction="none")


# --- closed forms ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("q, qd", [((0.3, 0.7), (1.0, -2.0)), ((-1.2, 2.5), (0.4, 0.9)), ((2.0, -0.4), (-1.5, 0.0))])
def test_two_link_matches_its_textbook_closed_form(two, q, qd):
    t = TwoLinkParams()
    q, qd = np.array(q), np.array(qd)
    np.testing.assert_allclose(two.mass_matrix(q), t.mass_matrix(q), rtol=ROUNDING, atol=ROUNDING)
    np.testing.assert_allclose(two.gravity_torque(q), t.gravity_torque(q), rtol=ROUNDING, atol=ROUNDING)
    np.testing.assert_allclose(two.bias(q, qd) - two.gravity_torque(q), t.coriolis(q, qd), rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(two.tool_pose(q)[0], t.tool_position(q), rtol=0, atol=ROUNDING)


def test_two_link_hanging_has_no_gravity_torque_and_the_textbook_inertia(two):
    t = TwoLinkParams()
    down = np.array([-math.pi / 2, 0.0])
    np.testing.assert_allclose(two.gravity_torque(down), 0.0, atol=ROUNDING)
    # straight arm: joint 1 sees m1 lc1^2 + I1 + m2 (l1 + lc2)^2 + I2 + armature (parallel axes)
    m11 = t.m1 * t.lc1 ** 2 + t.I1 + t.m2 * (t.l1 + t.lc2) ** 2 + t.I2 + t.armature[0]
    assert two.mass_matrix(down)[0, 0] == pytest.approx(m11, rel=ROUNDING)


def _puma_qz_inertias():
    """M_11 ... M_66 of the PUMA 560 at qz by hand from the table (docs/arm.md: frames at qz).

    At qz: x1..x6 = world X; y1 = y2 = Z, z1 = z2 = -Y; frames 3, 5, 6 have the world's axes; y4 = Z, z4 = -Y.
    Origins: F2 (a2, 0, d1), F3 (a2 + a3, -d3, d1), F4..F6 (a2 + a3, -d3, d1 + d4)."""
    d1, a2, d3, a3, d4 = 0.67183, 0.4318, 0.15005, 0.0203, 0.4318
    arm = puma560()
    ar = arm.armature
    # centres of mass in the world at qz
    c2 = np.array([a2 - 0.3638, -0.2275, d1 + 0.006])
    c3 = np.array([a2 + a3 - 0.0203, -d3 - 0.0141, d1 + 0.070])
    c4 = np.array([a2 + a3, -d3, d1 + d4 + 0.019])
    c5 = np.array([a2 + a3, -d3, d1 + d4])
    c6 = np.array([a2 + a3, -d3, d1 + d4 + 0.032])
    m = (17.4, 4.8, 0.82, 0.34, 0.09)
    # joint 1: axis world Z through the origin; moments about Z: link1 I_yy, link2 I_yy, link3 I_zz, link4 I_yy,
    # link5 I_zz, link6 I_zz, plus m r_perp^2 with r_perp^2 = x^2 + y^2
    about_z = (0.524, 0.0125, 1.3e-3, 0.3e-3, 0.04e-3)
    M11 = ar[0] + 0.35 + sum(I + mk * (c[0] ** 2 + c[1] ** 2) for I, mk, c in zip(about_z, m, (c2, c3, c4, c5, c6)))
    # joint 2: axis world -Y through (0, 0, d1); moments about Y: link2 I_zz, link3 I_yy, link4 I_zz, link5 I_yy,
    # link6 I_yy, plus m ((x)^2 + (z - d1)^2)
    about_y = (0.539, 0.086, 1.8e-3, 0.4e-3, 0.15e-3)
    M22 = ar[1] + sum(I + mk * (c[0] ** 2 + (c[2] - d1) ** 2) for I, mk, c in zip(about_y, m, (c2, c3, c4, c5, c6)))
    # joint 3: axis z2 = -Y through (a2, ., d1); moments about Y as for joint 2, lever in x from a2
    M33 = ar[2] + sum(I + mk * ((c[0] - a2) ** 2 + (c[2] - d1) ** 2)
                      for I, mk, c in zip(about_y[1:], m[1:], (c3, c4, c5, c6)))
    # joint 4: axis z3 = Z through the wrist centre; links 4-6 have their centres of mass on it
    # (moments about Z: link4 I_yy, link5 I_zz, link6 I_zz)
    M44 = ar[3] + 1.3e-3 + 0.3e-3 + 0.04e-3
    # joint 5: axis z4 = -Y through the wrist centre; link 6's centre of mass 0.032 above it
    M55 = ar[4] + 0.4e-3 + 0.15e-3 + 0.09 * 0.032 ** 2
    # joint 6: axis z5 = Z through the wrist centre, link 6's centre of mass on it
    M66 = ar[5] + 0.04e-3
    return M11, M22, M33, M44, M55, M66


def test_puma_joint_inertias_at_qz_by_hand(puma):
    M = puma.mass_matrix(np.zeros(6))
    # each joint alone, the others locked, is a single joint of inertia M_jj
    np.testing.assert_allclose(np.diag(M), _puma_qz_inertias(), rtol=ROUNDING)


def test_puma_tool_pose_at_qz_by_hand(puma):
    p, R = puma.tool_pose(np.zeros(6))
    # a2 + a3 along X, -d3 along Y, d1 + d4 + 0.1 (tool) up; at qz the tool frame has the world's axes
    np.testing.assert_allclose(p, [0.4318 + 0.0203, -0.15005, 0.67183 + 0.4318 + 0.1], atol=ROUNDING)
    np.testing.assert_allclose(R, np.eye(3), atol=ROUNDING)


def test_puma_wrist_centre_does_not_move_with_joints_4_to_6(puma):
    q = puma.params.pose("qn")
    p0, R0 = puma.tool_pose(q)
    wrist = p0 - R0[:, 2] * 0.1
    for j in (3, 4, 5):
        q2 = q.copy()
        q2[j] += 0.7
        p, R = puma.tool_pose(q2)
        np.testing.assert_allclose(p - R[:, 2] * 0.1, wrist, atol=ROUNDING)


def test_holding_torque_at_qn_is_the_tables_check_figure():
    case = cx.holding_torque_case()
    assert case.passed, case
    assert "31.6399" in cx.format_arm_table([case])


# --- MuJoCo against Pinocchio ---------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
def test_mujoco_matches_pinocchio_rigid_body_and_tool_frame(robot):
    for case in cx.rigid_body_cases(robot) + cx.tool_frame_cases(robot):
        assert case.passed, case


_PUMA_LIMITS = puma560().limits
_REF = {}


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=12, max_size=12))
def test_mujoco_and_pinocchio_agree_anywhere_within_the_limits(u):
    """Property: at any pose within the limits and any |qd| <= 3 rad/s, M is symmetric positive definite and
    MuJoCo and Pinocchio agree on M, g and the bias to 1e-9, a million times the rounding (~1e-15 measured; docs/arm.md)."""
    lo, hi = _PUMA_LIMITS[:, 0], _PUMA_LIMITS[:, 1]
    q = lo + (hi - lo) * np.array(u[:6])
    qd = 6.0 * np.array(u[6:]) - 3.0
    if not _REF:
        _REF["mj"], _REF["pin"] = MujocoArm("puma560", friction="none"), PinocchioArm("puma560")
    mj, ref = _REF["mj"], _REF["pin"]
    M = mj.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.17  # >= the smallest armature (joint 5, 0.1707 kg m^2)
    assert np.linalg.norm(M - ref.mass_matrix(q)) <= 1e-9 * np.linalg.norm(M)
    g = mj.gravity_torque(q)
    assert np.linalg.norm(g - ref.gravity_torque(q)) <= 1e-9 * max(np.linalg.norm(g), 1.0)
    b = mj.bias(q, qd)
    assert np.linalg.norm(b - ref.bias(q, qd)) <= 1e-9 * max(np.linalg.norm(b), 1.0)


def test_pinocchio_crba_includes_the_armature():
    ref = PinocchioArm("puma560")
    q = ref.params.pose("qn")
    M = ref.mass_matrix(q)
    ref.model.armature[:] = 0.0
    np.testing.assert_allclose(M, ref.mass_matrix(q) + np.diag(ref.params.armature), rtol=0, atol=ROUNDING)


def test_link1_mass_changes_nothing(puma):
    assert cx.link1_mass_case().passed
    # in MuJoCo too: its minimum against 10 kg, same model otherwise
    heavy = MujocoArm("puma560", friction="none")
    heavy.model.body_mass[1] = 10.0
    assert puma.model.body_mass[1] == MUJOCO_MIN_MASS
    for _, q in cx.check_poses(puma.params):
        np.testing.assert_allclose(heavy.mass_matrix(q), puma.mass_matrix(q), rtol=0, atol=ROUNDING)
        np.testing.assert_allclose(heavy.gravity_torque(q), puma.gravity_torque(q), rtol=0, atol=ROUNDING)


def test_open_loop_motion_is_first_order_close_to_pinocchio_aba():
    cases = cx.motion_cases("two_link", halvings=1, verify_reference=False)  # crosscheck verifies the reference
    for case in cases:
        assert case.passed, case


# --- the assets -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
def test_committed_mjcf_equals_the_table(robot):
    assert (ROOT / "assets" / f"{robot}.xml").read_text() == mjcf_text(arm_params(robot)), \
        "run scripts/make_puma560_xml.py"
    assert asset_path(robot).read_text() == (ROOT / "assets" / f"{robot}.xml").read_text()


@pytest.mark.parametrize("robot", ROBOTS)
def test_compiled_model_carries_the_table(robot):
    m = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / f"{robot}.xml"))
    p = arm_params(robot)
    masses = [max(lk.mass, MUJOCO_MIN_MASS) for lk in p.links]
    np.testing.assert_array_equal(m.body_mass[1:], masses)
    np.testing.assert_allclose(m.dof_armature, p.armature, rtol=1e-15)
    np.testing.assert_allclose(m.dof_damping, p.damping, rtol=1e-15)
    np.testing.assert_allclose(m.dof_frictionloss, (p.fc_pos + p.fc_neg) / 2, rtol=1e-15)
    np.testing.assert_allclose(m.numeric("coulomb_offset").data, -(p.fc_pos - p.fc_neg) / 2, rtol=1e-15)
    np.testing.assert_array_equal(m.geom_contype, 0)
    np.testing.assert_array_equal(m.geom_conaffinity, 0)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], 1.0)
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -9.81])
    # principal inertias as tabulated (MuJoCo may reorder axes; compare the sorted sets)
    for i, lk in enumerate(p.links):
        np.testing.assert_allclose(np.sort(m.body_inertia[i + 1]), np.sort(lk.inertia), rtol=1e-12)


def test_puma_table_values():
    p = puma560()
    # the data file's joint-side table (5 significant figures)
    np.testing.assert_allclose(p.armature, [0.78403, 2.3248, 0.57687, 0.19079, 0.17071, 0.19406], rtol=5e-5)
    np.testing.assert_allclose(p.damping, [5.8018, 9.4969, 3.9804, 0.41165, 0.42728, 0.21582], rtol=5e-5)
    np.testing.assert_allclose(p.fc_pos, [24.731, 13.585, 7.0892, 0.85161, 0.66601, 0.30368], rtol=5e-5)
    np.testing.assert_allclose(p.fc_neg, [27.236, 7.6549, 5.6392, 1.2850, 1.0429, 0.80520], rtol=5e-5)
    assert p.links[2].inertia == (0.0735, 0.086, 0.0125)  # the consistent variant
    # friction opposing the joint motion: -(f_v qd + f_c+) moving positive, -(f_v qd - f_c-) moving negative
    qd = np.array([1.0, -1.0, 0.0, 2.0, -2.0, 0.0])
    np.testing.assert_allclose(p.friction_torque(qd), -(p.damping * qd + np.array(
        [p.fc_pos[0], -p.fc_neg[1], 0.0, p.fc_pos[3], -p.fc_neg[4], 0.0])), rtol=1e-15)
    for i, published in PUMA560_PUBLISHED_INERTIA.items():
        with pytest.raises(ConfigError, match="A \\+ B >= C"):
            from dataclasses import replace
            links = list(p.links)
            links[i] = replace(links[i], inertia=published)
            replace(p, links=tuple(links))


def test_pyproject_ships_the_assets_and_the_reference_extra():
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = py["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    for robot in ROBOTS:
        assert include[f"assets/{robot}.xml"] == f"mjilc/assets/{robot}.xml"
    extras = py["project"]["optional-dependencies"]
    assert any(d.startswith("pin") for d in extras["reference"])
    assert any(d.startswith("pin") for d in extras["test"])


# --- friction -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("j", [0, 1, 5])
def test_asymmetric_coulomb_band_and_sliding_levels(j):
    arm = MujocoArm("puma560")
    p = arm.params
    q0 = p.pose("qn")
    g = arm.gravity_torque(q0)
    for edge, sign in ((p.fc_pos[j], 1), (-p.fc_neg[j], -1)):
        for factor, moves in ((0.97, False), (1.03, True)):
            tau = g.copy()
            tau[j] += factor * edge
            arm.reset(q0)
            for _ in range(20):
                q, _ = arm.step(tau, 0.01)
            # inside the band: creep ~1e-7 rad/s (docs/arm.md); outside: 3 % of the band over 0.2 s on an
            # inertia <= 5 kg m^2 moves the joint by >= 3e-2 * 0.3 N m * 0.04 s^2 / 2 / 5 > 1e-6 rad
            if moves:
                assert sign * (q[j] - q0[j]) > 1e-6
            else:
                assert abs(q[j] - q0[j]) < 1e-6
    # sliding: qfrc_constraint saturates at the symmetric level; with the offset the friction is -f_c+ / +f_c-
    for v, level in ((1.0, -p.fc_pos[j]), (-1.0, p.fc_neg[j])):
        qd = np.zeros(6)
        qd[j] = v
        arm.reset(q0, qd)
        arm.step(g, 1e-3)
        assert arm.friction_torque[j] == pytest.approx(level, rel=1e-9)


def test_creep_matches_the_soft_constraint_formula():
    for case in cx.creep_cases("puma560", duration=0.2):
        assert case.passed, case


def test_friction_none_and_custom():
    arm = MujocoArm("two_link", friction=FrictionTable((0.1, 0.2), (0.3, 0.4), (0.5, 0.6)))
    np.testing.assert_allclose(arm.model.dof_frictionloss, [0.4, 0.5])
    np.testing.assert_allclose(arm.data.qfrc_applied, [0.1, 0.1])
    none = MujocoArm("two_link", friction="none")
    assert not none.model.dof_frictionloss.any() and not none.model.dof_damping.any()
    assert not none.data.qfrc_applied.any()


# --- determinism and the plant protocol -----------------------------------------------------------------

def _run(arm, torques, q0):
    arm.reset(q0)
    return np.array([np.concatenate(arm.step(u, 0.01)) for u in torques])


def test_deterministic_and_state_round_trip():
    arm = MujocoArm("puma560")
    q0 = arm.params.pose("qn")
    rng = np.random.default_rng(0)
    torques = arm.gravity_torque(q0) + rng.uniform(-1, 1, (40, 6)) * np.array([30, 30, 10, 1.5, 1.5, 1])
    a = _run(arm, torques, q0)
    b = _run(MujocoArm("puma560"), torques, q0)
    np.testing.assert_array_equal(a, b)
    _run(arm, torques[:20], q0)
    s = arm.state()
    assert s.shape == (12,)
    other = MujocoArm("puma560")
    other.set_state(s)
    rest = np.array([np.concatenate(other.step(u, 0.01)) for u in torques[20:]])
    # set_state restarts the constraint solver's warm start; its result differs by rounding (5e-16 measured)
    np.testing.assert_allclose(rest, a[20:], rtol=0, atol=1e-12)


def test_inverse_dynamics_round_trip_through_forward(puma):
    q = puma.params.pose("qn")
    qd = np.linspace(-1, 1, 6)
    qdd = np.linspace(2, -2, 6)
    tau = puma.inverse_dynamics(q, qd, qdd)
    ref = PinocchioArm("puma560")
    np.testing.assert_allclose(ref.inverse_dynamics(q, qd, qdd, damping=False), tau, rtol=0, atol=1e-11)
    np.testing.assert_allclose(ref.forward_dynamics(q, qd, tau, damping=False), qdd, rtol=0, atol=1e-11)


# --- bad input ------------------------------------------------------------------------------------------

def _one_line(exc):
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_unknown_robot():
    for make in (MujocoArm, PinocchioArm, arm_params):
        with pytest.raises(ConfigError, match="unknown robot 'ur5'") as exc:
            make("ur5")
        _one_line(exc)


def test_mjcf_without_the_expected_joints():
    with pytest.raises(ConfigError, match="must have exactly the hinge joints") as exc:
        MujocoArm("two_link", mjcf=ROOT / "assets" / "robot_joint.xml")
    _one_line(exc)
    with pytest.raises(ConfigError, match="does not load"):
        MujocoArm("two_link", mjcf=ROOT / "pyproject.toml")


def test_bad_plant_inputs(two):
    with pytest.raises(ConfigError, match=r"torque must have shape \(2,\)"):
        two.step([1.0, 2.0, 3.0], 0.01)
    with pytest.raises(ConfigError, match="torque must be finite"):
        two.step([math.nan, 0.0], 0.01)
    with pytest.raises(ConfigError, match="not a whole number"):
        two.step([0.0, 0.0], 0.01005)
    with pytest.raises(ConfigError, match="friction must be"):
        MujocoArm("two_link", friction="coulomb")
    with pytest.raises(ConfigError, match="state must have shape"):
        two.set_state(np.zeros(3))
    with pytest.raises(ConfigError, match="link mass must be >= 0"):
        Link(d=0, a=0, alpha=0, mass=-1, com=(0, 0, 0), inertia=(1, 1, 1))


def test_missing_pinocchio_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)  # makes `import pinocchio` raise ImportError
    with pytest.raises(ConfigError, match=r"needs Pinocchio: pip install 'mjilc\[reference\]'") as exc:
        PinocchioArm("puma560")
    _one_line(exc)


def test_forward_kinematics_helper_matches_pinocchio():
    ref = PinocchioArm("puma560")
    for _, q in cx.check_poses(ref.params):
        p, R = forward_kinematics(ref.params, q)
        pr, Rr = ref.tool_pose(q)
        np.testing.assert_allclose(p, pr, atol=ROUNDING)
        np.testing.assert_allclose(R, Rr, atol=ROUNDING)


# --- the learner's nominal model ------------------------------------------------------------------------

def _tool_jacobian(params, q, h=1e-6):
    """Position Jacobian of the tool by central differences of the plain DH product (error ~h^2 ~ 1e-12)."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros(len(q))
        dq[j] = h
        cols.append((forward_kinematics(params, q + dq)[0] - forward_kinematics(params, q - dq)[0]) / (2 * h))
    return np.array(cols).T


@pytest.mark.parametrize("robot", ROBOTS)
def test_payload_is_a_point_mass_at_the_tool(robot):
    base = arm_params(robot)
    mp = 1.5
    nominal = MujocoArm(robot, friction="none")
    loaded = MujocoArm(robot, params=base.with_model_error(1.0, mp), friction="none")
    for _, q in cx.check_poses(base, extra=2):
        Jp = _tool_jacobian(base, q)
        # a point mass mp at the tool adds mp Jp' Jp to M and mp g Jp' e_z to the holding torque; the
        # difference quotient's error (~1e-10 in Jp) bounds the tolerance
        np.testing.assert_allclose(loaded.mass_matrix(q) - nominal.mass_matrix(q), mp * Jp.T @ Jp, atol=1e-8)
        np.testing.assert_allclose(loaded.gravity_torque(q) - nominal.gravity_torque(q),
                                   mp * base.gravity * Jp.T @ np.array([0, 0, 1.0]), atol=1e-8)
        ref = PinocchioArm(params=base.with_model_error(1.0, mp))
        np.testing.assert_allclose(loaded.mass_matrix(q), ref.mass_matrix(q), rtol=ROUNDING, atol=ROUNDING)


def test_mass_scale_scales_the_rigid_body_part_linearly():
    base = puma560()
    q = base.pose("qn")
    nominal = MujocoArm("puma560", friction="none")
    scaled = MujocoArm("puma560", params=base.with_model_error(1.3), friction="none")
    # every link mass and inertia times 1.3: g and M - armature scale by 1.3 exactly (up to rounding)
    np.testing.assert_allclose(scaled.gravity_torque(q), 1.3 * nominal.gravity_torque(q), rtol=ROUNDING, atol=ROUNDING)
    arm = np.diag(base.armature)
    np.testing.assert_allclose(scaled.mass_matrix(q) - arm, 1.3 * (nominal.mass_matrix(q) - arm), atol=ROUNDING)


def test_model_error_outside_its_range():
    base = puma560()
    for kwargs, match in (({"mass_scale": 0.0}, r"mass_scale\[0\] = 0.0 is outside \(0, 10\]"),
                          ({"mass_scale": 11.0}, "outside"), ({"mass_scale": [1.0] * 5}, "must have 6 entries"),
                          ({"payload": -1.0}, r"payload = -1.0 kg is outside"), ({"payload": 100.0}, "outside")):
        with pytest.raises(ConfigError, match=match) as exc:
            base.with_model_error(**kwargs)
        _one_line(exc)
    with pytest.raises(ConfigError, match="params must be an ArmParams of two_link"):
        MujocoArm("two_link", params=base)


def test_inverse_dynamics_includes_the_viscous_damping_not_the_coulomb_friction():
    arm = MujocoArm("puma560")  # the table's friction
    ref = PinocchioArm("puma560")
    q, qd, qdd = arm.params.pose("qr"), np.linspace(1, -1, 6), np.linspace(-3, 3, 6)
    np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd), rtol=0,
                               atol=1e-11)  # rounding of torques up to ~100 N m


def test_mjcf_without_motors(tmp_path):
    text = mjcf_text(arm_params("two_link"))
    start, end = text.index("  <actuator>"), text.index("</actuator>") + len("</actuator>\n")
    path = tmp_path / "no_motors.xml"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(ConfigError, match='needs a motor on each joint; add <motor joint="joint1"') as exc:
        MujocoArm("two_link", mjcf=path)
    _one_line(exc)


def test_generator_script_check_mode_agrees():
    import subprocess

    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "make_puma560_xml.py"), "--check"],
                         capture_output=True, text=True, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert run.returncode == 0, run.stderr
