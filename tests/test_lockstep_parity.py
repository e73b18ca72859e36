"""The lock-step batch gives every member the episode it gets alone, bit for bit, for every plant kind: the
plants offer their fast steppers through `Plant.lockstep()` (`mjilc.core.MujocoLanes`, `ExactJointLanes`) and
controllers their gains through `lockstep_gains()`; nothing is found by type or by private attributes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mjilc import reference as refs
from mjilc.control.batch import lockstep_kind as _kind, run_episodes
from mjilc.io.config import build
from mjilc.control.feedforward import PD, PID
from mjilc.core import ExactJointLanes, MujocoLanes
from mjilc.plants.drift import DriftingPlant, ScheduleDrift
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants import AnalyticJoint, IntegratedJoint, MujocoArm, MujocoJoint
from mjilc.plants.arm import MujocoPlant
from mjilc.model.robot import single_joint

SHORT = refs.paper(duration=1.0)


class UserJoint:
    """A user's plant: J x'' = u - f_v x' by explicit Euler over 100 substeps (no friction band), the protocol only."""

    n_joints = 1
    params = JointParams()

    def reset(self, q=0.0, qd=0.0):
        self.x, self.v = float(q), float(qd)

    def step(self, torque, duration):
        h = duration / 100
        for _ in range(100):
            self.x, self.v = self.x + h * self.v, self.v + h * (float(torque) - self.params.fv * self.v) / self.params.J
        return self.x, self.v

    def state(self):
        return np.array([self.x, self.v])

    def set_state(self, s):
        self.reset(*s)


def _drifting():
    plant = DriftingPlant(lambda f: AnalyticJoint(f.joint_params(JointParams.J)), Coulomb(),
                          ScheduleDrift(fc=(0.2, 0.26)))
    plant.begin_trial(1)  # the drifted trial: f_c = 0.26
    return plant


def _arm_member(b):
    exp = build({"plant": {"robot": "two_link"}, "reference": {"duration": 1.0}})
    u = 1e-3 * np.random.default_rng(b).standard_normal((exp.reference.N, 2))
    return (lambda: MujocoArm("two_link"), exp.reference, exp.arm.controller, exp.arm.feedforward, u)


def _joint_member(make, b, controller=ControllerParams()):
    u = 2e-3 * np.random.default_rng(b).standard_normal(SHORT.N)
    return (make, SHORT, lambda: controller, lambda: None, u)


MEMBERS = {
    "mujoco-coulomb": _joint_member(MujocoJoint, 0),
    "mujoco-asymmetric": _joint_member(lambda: MujocoJoint(friction=AsymmetricCoulomb()), 1),
    "mujoco-lugre": _joint_member(lambda: MujocoJoint(friction=LuGre()), 2),
    "mujoco-stribeck": _joint_member(lambda: MujocoJoint(friction=Stribeck()), 3),
    "exact": _joint_member(AnalyticJoint, 4, PID(kp=12.7, kd=0.4, ki=20.0, T=0.01)),
    "integrated": _joint_member(lambda: IntegratedJoint(friction=Stribeck()), 5),
    "arm": _arm_member(6),
    "drifting": _joint_member(_drifting, 7),
    "user": _joint_member(UserJoint, 8),
    "one-link-mujoco-plant": _joint_member(lambda: MujocoPlant(single_joint()), 9, PD(12.7, 0.4, 0.01)),
}


def _run(names, threads=2):
    ms = [MEMBERS[n] for n in names]
    plants = [m[0]() for m in ms]
    return run_episodes(plants, [m[1] for m in ms], controllers=[m[2]() for m in ms],
                        feedforwards=[m[3]() for m in ms], ilc_inputs=[m[4] for m in ms],
                        seeds=[(11, list(MEMBERS).index(n)) for n in names], threads=threads)  # a seed per member


def _assert_identical(a, b, name):
    assert not isinstance(a, Exception) and not isinstance(b, Exception), (name, a, b)
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=f"{name}: {f.name}")
        else:
            assert va == vb, (name, f.name)


def test_every_plant_kind_offers_its_stepper_publicly():
    kinds = {name: _kind(m[0]()) for name, m in MEMBERS.items()}
    assert kinds == {"mujoco-coulomb": "mujoco", "mujoco-asymmetric": "mujoco", "mujoco-lugre": "mujoco",
                     "mujoco-stribeck": "serial", "exact": "analytic", "integrated": "serial", "arm": "mujoco",
                     "drifting": "serial", "user": "serial", "one-link-mujoco-plant": "mujoco"}
    assert isinstance(MujocoJoint().lockstep(), MujocoLanes) and isinstance(AnalyticJoint().lockstep(), ExactJointLanes)

    class Overridden(MujocoJoint):  # a subclass that changes `step` is stepped through its own `step`
        def step(self, torque, duration):
            return super().step(torque, duration)

    class Slower(PD):
        def step(self, e_c):
            return super().step(e_c)

    assert Overridden().lockstep() is None and _kind(Overridden()) == "serial"
    s = Slower(1.0, 0.1, 0.01)
    s.reset(1)
    assert s.lockstep_gains() is None


def test_mixed_batch_members_equal_their_episodes_alone_bit_for_bit():
    names = list(MEMBERS)
    together = _run(names)
    for i, name in enumerate(names):
        alone = _run([name], threads=1)[0]
        _assert_identical(together[i], alone, name)


@pytest.mark.parametrize("order", [1, -1])
def test_the_order_and_the_company_do_not_matter(order):
    names = list(MEMBERS)[::order]
    a = _run(names)
    b = _run(names[::-1])[::-1]
    for x, y, name in zip(a, b, names):
        _assert_identical(x, y, name)


def test_run_episode_is_the_batch_of_one_bit_for_bit():
    from mjilc.control.loop import run_episode

    for i, (name, m) in enumerate(MEMBERS.items()):
        ep = run_episode(m[0](), m[1], controller=m[2](), feedforward=m[3](), ilc_input=m[4], seed=(11, i))
        _assert_identical(ep, _run([name], threads=1)[0], name)


def test_the_scalar_stepper_is_the_lockstep_loop():
    # a group of one single MuJoCo joint runs in Python floats (MujocoLanes.scalar); with a second member in the
    # group the same member runs in the NumPy lock-step loop: the same doubles, also for a PID with a preload
    from mjilc.control.batch import run_episodes as batch

    pid = PID(kp=12.7, kd=0.4, ki=20.0, T=0.01)
    u = 2e-3 * np.random.default_rng(3).standard_normal(SHORT.N)
    alone = batch([MujocoJoint(friction=AsymmetricCoulomb())], SHORT, controllers=[pid], ilc_inputs=[u], seeds=4)[0]
    pair = batch([MujocoJoint(friction=AsymmetricCoulomb()), MujocoJoint()], SHORT,
                 controllers=[PID(kp=12.7, kd=0.4, ki=20.0, T=0.01), ControllerParams()], ilc_inputs=[u, None],
                 seeds=4)[0]
    _assert_identical(alone, pair, "pid")
    assert np.any(alone.u_I != 0.0)
