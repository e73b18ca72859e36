"""The default feed-forward of a controller object (`mjilc.control.feedforward.model_feedforward`, through
`resolve`): the plant's own model inverted along the reference with eq. 32's backward second difference. Eq. 32
in closed form for the single joint's plants (bit for bit the former default), M r'' + c + g of the plant's
`Robot` for a robot's, checked against closed forms and Pinocchio (docs/arm.md, "The default feed-forward")."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc.control.batch import run_episodes
from mjilc.control.design import cosine_reference, start_pose
from mjilc.control.feedforward import (PD, PID, InertiaFeedForward, InverseDynamicsFeedForward, NoFeedForward,
                                       model_feedforward, resolve)
from mjilc.control.loop import run_episode
from mjilc.control.reference import Reference, paper
from mjilc.errors import ConfigError
from mjilc.model.joint import JointParams
from mjilc.model.robot import TwoLinkParams, puma560, single_joint, two_link
from mjilc.plants import AnalyticJoint, MujocoArm, MujocoJoint
from mjilc.plants.drive import ClippedDrive
from mjilc.plants.integrated import IntegratedJoint
from mjilc.plants.mujoco import MujocoPlant

REF = paper(0.01, duration=1.0)


def backward_acceleration(r: np.ndarray, T: float) -> np.ndarray:
    """(r[n] - 2 r[n-1] + r[n-2])/T^2 with r[-1] = r[-2] = r[0], sample by sample (independent of the package)."""
    out = np.empty_like(r)
    for n in range(r.shape[0]):
        a, b = r[max(n - 1, 0)], r[max(n - 2, 0)]
        out[n] = (r[n] - 2 * a + b) / (T * T)
    return out


@pytest.mark.parametrize("make", [lambda p: AnalyticJoint(p), lambda p: MujocoJoint(p),
                                  lambda p: IntegratedJoint(p), lambda p: ClippedDrive(AnalyticJoint(p), -5.0, 5.0)],
                         ids=["analytic", "mujoco", "integrated", "clipped"])
def test_the_single_joints_default_is_eq_32_with_its_J(make):
    params = JointParams(J=0.02)
    plant = make(params)
    ctl, ff = resolve(PD(), None, plant)
    assert ff == InertiaFeedForward()  # eq. 32 in closed form, J* = the plant's J (the former default)
    u = ff.torque(REF, plant)
    closed = params.J * backward_acceleration(REF.r, REF.T)
    # the same three-term difference, only J multiplied before or after the division by T^2: a few ulps of the
    # peak torque (|u| ~ 0.1 N m here)
    np.testing.assert_allclose(u, closed, rtol=0, atol=1e-14 * np.abs(closed).max())
    assert ff.integral_preload(REF, plant) is None


def test_the_single_joints_episode_is_unchanged_to_the_bit():
    # the default of a controller object is the explicit eq. 32 with the plant's J, and the paper's design
    plant = AnalyticJoint()
    by_default = run_episode(plant, REF, controller=PD(), seed=3)
    explicit = run_episode(AnalyticJoint(), REF, controller=PD(), feedforward=InertiaFeedForward(JointParams().J),
                           seed=3)
    for name in ("x", "u", "u_ff", "u_fb"):
        assert np.array_equal(getattr(by_default, name), getattr(explicit, name)), name


def _two_link_closed_form(ref: Reference) -> np.ndarray:
    """M(q) q'' + C(q, q') q' + g(q) of `TwoLinkParams` (Spong's closed form, armature included), q'' eq. 32's."""
    tl = TwoLinkParams()
    acc = backward_acceleration(ref.r, ref.T)
    return np.array([tl.mass_matrix(q) @ a + tl.coriolis(q, v) + tl.gravity_torque(q)
                     for q, v, a in zip(ref.r, ref.velocity, acc)])


def test_an_arms_default_is_its_inverse_dynamics_with_eq_32s_acceleration():
    p = two_link()
    ref = cosine_reference(p, start_pose(p), duration=2.0)
    plant = MujocoArm("two_link")
    _, ff = resolve(PD((300.0, 30.0), (30.0, 3.0), 0.01), None, plant)
    assert type(ff) is InverseDynamicsFeedForward
    assert ff.describe() == {"kind": "inverse_dynamics", "robot": "two_link", "gravity_in_feedforward": True,
                             "link_masses": [2.0, 1.5], "acceleration": "backward"}
    u, closed = ff.torque(ref, plant), _two_link_closed_form(ref)
    # mj_inverse (RNE on the compiled model) against the closed form, both in doubles: rounding of sums of a
    # few dozen products, measured 8e-16 of the peak (5.4 N m); 1e-12 leaves room and still catches any term
    # missing (gravity alone is ~5 N m, the Coriolis term ~1e-2 N m)
    np.testing.assert_allclose(u, closed, rtol=0, atol=1e-12 * np.abs(closed).max())
    assert ff.integral_preload(ref, plant) is None  # gravity is in the feed-forward: the integral starts at 0


def test_the_puma560s_default_against_pinocchio():
    pytest.importorskip("pinocchio")
    from mjilc.plants.pinocchio import PinocchioArm

    p = puma560()
    ref = cosine_reference(p, start_pose(p), duration=1.0)
    plant = MujocoArm("puma560")
    ff = model_feedforward(plant)
    pin = PinocchioArm("puma560")
    acc = backward_acceleration(ref.r, ref.T)
    rnea = np.array([pin.inverse_dynamics(q, v, a, damping=False) for q, v, a in zip(ref.r, ref.velocity, acc)])
    # MuJoCo's RNE against Pinocchio's RNEA of the same table: measured 8e-16 of the peak (40 N m)
    np.testing.assert_allclose(ff.torque(ref, plant), rnea, rtol=0, atol=1e-12 * np.abs(rnea).max())


def test_an_arms_default_runs_a_pd_and_is_the_same_in_the_batch():
    p = two_link()
    ref = cosine_reference(p, start_pose(p), duration=1.0)
    pd = lambda: PD((300.0, 30.0), (30.0, 3.0), 0.01)  # noqa: E731 (a PD: no integral to hold gravity)
    ep = run_episode(MujocoArm("two_link"), ref, controller=pd(), noise_variance=0.0)
    np.testing.assert_allclose(ep.u_ff, _two_link_closed_form(ref), rtol=0, atol=1e-12 * np.abs(ep.u_ff).max())
    # on the frictionless arm the plant's own model is what the feed-forward inverts: the PD is left the
    # one-sample lag of the backward difference and the hold, measured max |e| 2.6e-3 rad against 4.8e-2 rad
    # with no feed-forward (gravity and the inertia then on the PD alone); 0.2x holds that with margin
    free = [run_episode(MujocoArm("two_link", friction="none"), ref, controller=pd(), feedforward=ff,
                        noise_variance=0.0) for ff in (None, NoFeedForward())]
    assert np.abs(free[0].e).max() < 0.2 * np.abs(free[1].e).max()
    (batched,) = run_episodes([MujocoArm("two_link")], [ref], controllers=[pd()], noise_variances=0.0)
    assert np.array_equal(batched.u_ff, ep.u_ff)
    # a wrapped arm's default is its inner plant's (the wrapper forwards params)
    clipped = ClippedDrive(MujocoArm("two_link"), -100.0, 100.0)
    assert model_feedforward(clipped).describe() == model_feedforward(MujocoArm("two_link")).describe()


def test_a_one_link_robots_default_is_eq_32_to_rounding():
    plant = MujocoPlant(single_joint(0.0094))
    ff = model_feedforward(plant)
    assert type(ff) is InverseDynamicsFeedForward  # the robot's path: a one-link robot is a robot
    closed = 0.0094 * backward_acceleration(REF.r, REF.T)
    # M = J and c = g = 0 for this body (inertia (J, J, J) on the axis, gravity 0): J r'' to rounding (measured
    # 1.5e-16 of the peak)
    np.testing.assert_allclose(ff.torque(REF, plant), closed, rtol=0, atol=1e-14 * np.abs(closed).max())
    assert ff.integral_preload(REF, plant) is None


class _PlugIn:
    """A user's plant of two decoupled axes: x'' = u / J_j, no friction (exact for held torques)."""

    n_joints = 2

    def __init__(self, params=None):
        if params is not None:
            self.params = params
        self.steps = 0

    def reset(self, q, qd):
        self.q, self.qd = np.array(q, dtype=float), np.array(qd, dtype=float)

    def step(self, torque, duration):
        self.steps += 1
        a = np.asarray(torque) / np.array([0.02, 0.05])
        self.q = self.q + self.qd * duration + 0.5 * a * duration ** 2
        self.qd = self.qd + a * duration
        return self.q.copy(), self.qd.copy()

    def state(self):
        return np.concatenate([self.q, self.qd])


class _Inertias:
    J = (0.02, 0.05)


def test_a_plug_in_plant_gets_what_it_says():
    ref2 = Reference(REF.T, np.column_stack([REF.r, -REF.r]), np.column_stack([REF.velocity, -REF.velocity]))
    plant = _PlugIn(_Inertias())
    ep = run_episode(plant, ref2, controller=PD(), noise_variance=0.0)
    closed = np.array(_Inertias.J) * backward_acceleration(ref2.r, REF.T)
    np.testing.assert_allclose(ep.u_ff, closed, rtol=0, atol=1e-14 * np.abs(closed).max())
    # no model: one line naming the fix, before any step
    bare = _PlugIn()
    with pytest.raises(ConfigError) as info:
        run_episode(bare, ref2, controller=PID(), noise_variance=0.0)
    msg = str(info.value)
    assert "\n" not in msg and "_PlugIn" in msg and "feedforward=NoFeedForward()" in msg
    assert bare.steps == 0
    assert not run_episode(bare, ref2, controller=PD(), feedforward=NoFeedForward(), noise_variance=0.0).u_ff.any()
