"""One controller design for the joint and the arm (`ControllerDesign`), and eq. 32 as the one-link case of the
inverse-dynamics feed-forward (docs/architecture.md, "One controller design")."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc import reference as refs
from mjilc.control.design import PIDDesign, cosine_reference, design_pid, start_pose
from mjilc.control.feedforward import PD, PID, InertiaFeedForward, InverseDynamicsFeedForward, resolve
from mjilc.errors import ConfigError
from mjilc.control.feedback import ControllerDesign, ControllerParams, JointParams
from mjilc.model.robot import puma560, single_joint, two_link


def test_the_former_names_are_the_one_class():
    assert ControllerParams is ControllerDesign
    assert PIDDesign is ControllerDesign
    assert issubclass(InertiaFeedForward, InverseDynamicsFeedForward)


def test_the_paper_design_is_the_pd_of_eq_31_with_eq_32():
    d = ControllerDesign()
    assert (d.kp, d.kd, d.T, d.J_ff, d.ki) == (12.7, 0.4, 0.01, None, 0.0)  # the paper's Section 6
    ctl = d.controller()
    assert type(ctl) is PD and (ctl.kp, ctl.kd, ctl.T) == (12.7, 0.4, 0.01)
    assert resolve(d, None, 1)[1] == InertiaFeedForward(None)  # eq. 32 with the plant's J
    assert d.feedforward_inertia(JointParams(J=0.5)) == 0.5
    assert ControllerDesign(J_ff=0.3).feedforward_inertia(JointParams(J=0.5)) == 0.3
    assert d.describe() == {"kind": "pd", "kp": 12.7, "kd": 0.4, "ki": 0.0, "T": 0.01, "J_ff": None}
    # the former positional order (kp, kd, T, J_ff, ki) is kept
    assert ControllerDesign(1.0, 2.0, 0.02, 0.1, 3.0) == ControllerDesign(kp=1.0, kd=2.0, T=0.02, J_ff=0.1, ki=3.0)
    pid = ControllerDesign(ki=0.5).controller()
    assert type(pid) is PID and pid.ki == 0.5
    ctl, ff = resolve(ControllerDesign(ki=0.5, J_ff=0.2), None, 1)
    assert type(ctl) is PID and ff == InertiaFeedForward(0.2)


def test_per_joint_gains_are_a_pid():
    d = ControllerDesign(kp=(1.0, 2.0), kd=(0.1, 0.2), ki=(0.0, 0.0))
    assert d.per_joint and d.integral  # per joint: a PID even at ki = 0, so a gravity preload can be given
    ctl = d.controller()
    assert type(ctl) is PID and ctl.kp == (1.0, 2.0) and ctl.ki == (0.0, 0.0)
    ctl.reset(2, integral=[0.5, -0.5])  # accepted by the PID (a PD would refuse a preload)
    assert not ControllerDesign().per_joint


@pytest.mark.parametrize("kwargs, words", [
    ({"kp": (1.0, 2.0), "kd": (1.0, 2.0, 3.0)}, "different lengths"),
    ({"ki": -1.0}, "ki must be >= 0, got -1.0"),
    ({"ki": (0.0, -2.0)}, "ki must be >= 0, got [0.0, -2.0]"),
    ({"kp": float("nan")}, "kp"),
    ({"T": 0.0}, "T must be > 0"),
    ({"J_ff": -1.0}, "J_ff must be >= 0"),
    ({"kp": ()}, "non-empty"),
])
def test_bad_designs_are_one_clear_error(kwargs, words):
    with pytest.raises(ConfigError) as info:
        ControllerDesign(**kwargs)
    assert words in str(info.value)


def test_the_arm_design_rule_returns_a_controller_design():
    p = two_link()
    q0 = start_pose(p)
    d = design_pid(p, q0)
    assert isinstance(d, ControllerDesign) and d.per_joint
    m, w, z = (np.array(getattr(d, k)) for k in ("inertia", "bandwidth", "damping_ratio"))
    # the rule of docs/arm.md, recomputed: kd = (1 + 2 zeta) m w, kp = (1 + 2 zeta) m w^2, ki = m w^3
    np.testing.assert_array_equal(d.kd, (1 + 2 * z) * m * w)
    np.testing.assert_array_equal(d.kp, (1 + 2 * z) * m * w * w)
    np.testing.assert_array_equal(d.ki, m * w ** 3)
    assert 0 < d.spectral_radius < 1
    ctl = d.controller()
    assert type(ctl) is PID and ctl.kp == d.kp and ctl.kd == d.kd and ctl.ki == d.ki and ctl.T == d.T
    desc = d.describe()
    assert list(desc) == ["rule", "inertia", "bandwidth", "damping_ratio", "kp", "kd", "ki", "T", "spectral_radius"]
    assert desc["kp"] == list(d.kp) and desc["spectral_radius"] == d.spectral_radius


@pytest.mark.parametrize("J", [0.0094, 0.37])
def test_eq_32_is_the_one_link_inverse_dynamics(J):
    """MuJoCo's mj_inverse of `single_joint(J)` with the backward second difference equals eq. 32's closed form.
    Tolerance: the two differ only in where J multiplies ((J d)/T^2 against J (d/T^2)) and in MuJoCo's assembly of
    M = J (one product and one sum per sample, each rounding by <= 1.1e-16 relative), so a few 1e-16 of
    max |u_ff|; 1e-14 leaves room and still catches any other acceleration (a one-sample shift moves it by ~5 %)."""
    ref = refs.paper()
    closed = InertiaFeedForward(J).torque(ref, None)
    inv = InverseDynamicsFeedForward(single_joint(J), acceleration="backward")
    u = inv.torque(ref)
    assert u.shape == closed.shape == (ref.N,)
    scale = np.max(np.abs(closed))
    assert np.max(np.abs(u - closed)) <= 1e-14 * scale
    assert np.all(inv.integral_preload(ref) == 0.0)  # no gravity about a vertical axis
    # the closed form against an independent sum: J/T^2 (r[n] - 2 r[n-1] + r[n-2]), r[-1] = r[-2] = r[0]
    r = np.concatenate(([ref.r[0]] * 2, ref.r))
    np.testing.assert_allclose(closed, J * (r[2:] - 2 * r[1:-1] + r[:-2]) / ref.T ** 2, rtol=0, atol=1e-15 * scale)


def test_the_arm_feedforward_is_unchanged_by_the_option():
    p = puma560()
    q0 = start_pose(p)
    ref = cosine_reference(p, q0, duration=1.0)
    a = InverseDynamicsFeedForward(p).torque(ref)
    b = InverseDynamicsFeedForward("puma560", acceleration="reference").torque(ref)
    np.testing.assert_array_equal(a, b)
    assert "acceleration" not in InverseDynamicsFeedForward(p).describe()  # the records' descriptions stay
    with pytest.raises(ConfigError, match="acceleration must be one of"):
        InverseDynamicsFeedForward(p, acceleration="central")
