"""The sensor in the one closed loop (mjilc.model.sensors, docs/sensors.md): every stepper (the scalar single joint, the
vectorised exact joint, mujoco.batch, the plant's own `step`) forms the encoder's reading y = q round((x + v)/q)
the same way, the controller sees it, the Gaussian sensor is the former noise path bit for bit, and an encoder
without its Gaussian part makes seeds irrelevant."""

import math

import numpy as np
import pytest

from mjilc import AnalyticJoint, MujocoJoint
from mjilc import reference as refs
from mjilc.control.batch import lockstep_kind, run_episodes
from mjilc.control.episode import serial_episode
from mjilc.control.loop import measurement_noise, run_episode
from mjilc.control.feedback import ControllerParams
from mjilc.plants import AsymmetricCoulomb, LuGre, Stribeck
from mjilc.model.sensors import Encoder, GaussianNoise, measure

SHORT = refs.paper(duration=1.0)
C = ControllerParams()
# 2000 counts per revolution: q = 3.1 mrad, the size of the paper's sigma, so the quantisation shapes the loop
# (the PD answers ~ kp q = 3 N m per count) and a wrong reading would show in every sample
COARSE = Encoder(counts_per_rev=2000, noise_counts=0.3)
Q = 2 * math.pi / 2000


class UserJoint(AnalyticJoint):
    """A user's plant: a subclass is offered no fast stepper (`lockstep_kind` "serial"), it runs its own `step`."""


MAKERS = {
    "mujoco-coulomb": lambda: MujocoJoint(),
    "mujoco-asymmetric": lambda: MujocoJoint(friction=AsymmetricCoulomb()),
    "mujoco-lugre": lambda: MujocoJoint(friction=LuGre()),
    "mujoco-stribeck": lambda: MujocoJoint(friction=Stribeck()),
    "exact": lambda: AnalyticJoint(),
    "user": lambda: UserJoint(),
}


def ilc_input(b, N=SHORT.N):
    return 2e-3 * np.random.default_rng(b).standard_normal(N)


def pd_output(e, kp, kd, T):
    """The paper's PD (eq. 31) on a control error e, from rest: kp e[n] + (kd/T)(e[n] - e[n-1]), e[-1] = 0."""
    return kp * e + kd / T * np.diff(e, prepend=0.0)


@pytest.mark.parametrize("name", list(MAKERS))
def test_the_controller_sees_the_encoder_reading_on_every_plant_kind(name):
    ep = run_episode(MAKERS[name](), SHORT, ilc_input=ilc_input(1), seed=4, sensor=COARSE)
    v = measurement_noise(SHORT.N, (0.3 * Q) ** 2, 4)  # the Gaussian part: eq. 30's draws at the seed
    # the reading is the nearest count of x + v (closed form), so it lies on the grid within half a count
    np.testing.assert_array_equal(ep.y, Q * np.round((ep.x + v) / Q))
    assert np.all(np.abs(ep.y - (ep.x + v)) <= Q / 2 * (1 + 1e-12))
    assert np.unique(np.round(ep.y / Q)).size > 10  # the joint crossed many counts
    # the PD acted on e_c = r + u_ilc - y: its output recomputed from the reading (PD on floats: the loop's
    # (kp + kd/T) e - (kd/T) e_prev differs from this form by rounding, ~1e-13 N m at |u| ~ 10 N m)
    expect = pd_output(SHORT.r + ilc_input(1) - ep.y, C.kp, C.kd, C.T)
    np.testing.assert_allclose(ep.u_fb, expect, rtol=0, atol=1e-9)
    # and not on x + v: the two differ by the PD's answer to a quantisation error of up to q/2
    assert np.max(np.abs(ep.u_fb - pd_output(SHORT.r + ilc_input(1) - ep.x - v, C.kp, C.kd, C.T))) > 0.1 * C.kp * Q


def test_every_stepper_quantises_the_same_way():
    # one mixed batch (mujoco.batch for the MuJoCo groups, the vectorised exact joint, serial members) against each
    # plant alone (the scalar steppers) and against the plain serial loop (`serial_episode`, the plant's `step`)
    names = list(MAKERS)
    kinds = {lockstep_kind(MAKERS[n]()) for n in names}
    assert kinds == {"mujoco", "analytic", "serial"}
    u = [ilc_input(b) for b in range(len(names))]
    batched = run_episodes([MAKERS[n]() for n in names] + [MujocoJoint(), AnalyticJoint()], SHORT,
                           ilc_inputs=u + u[:1] + u[4:5], seeds=list(range(len(names))) + [0, 4],
                           sensors=COARSE, threads=2)
    for b, n in enumerate(names):
        alone = run_episodes([MAKERS[n]()], SHORT, ilc_inputs=[u[b]], seeds=[b], sensors=[COARSE])[0]
        plain = serial_episode(MAKERS[n](), SHORT, ilc_input=u[b], seed=b, sensor=COARSE)
        assert not isinstance(batched[b], Exception), batched[b]
        # every stepper forms e = r_c - q round((x + v)/q) from its x and the same v; the steppers' x agree to
        # the rounding of their PD and MuJoCo paths (measured <= 3e-15 rad, bounded at 1e-9 in docs/batch.md).
        # A count read differently would move y by q = 3.1e-3 rad, six decades above that bound: so the counts
        # must be the same in every sample.
        for other in (alone, plain):
            np.testing.assert_allclose(batched[b].x, other.x, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(np.round(batched[b].y / Q), np.round(other.y / Q))
    # the members stepped twice (MuJoCo Coulomb and exact, in their batched groups) equal their twins
    np.testing.assert_array_equal(batched[6].y, batched[0].y)
    np.testing.assert_array_equal(batched[7].y, batched[4].y)


def test_the_arm_quantises_each_joint_by_its_own_counts():
    from mjilc.io.config import build
    from mjilc.plants import MujocoArm
    from mjilc.model.robot import puma560

    exp = build({"plant": {"robot": "puma560"}, "reference": {"duration": 0.5}})
    enc = puma560().sensor
    assert isinstance(enc, Encoder) and exp.sensor == enc
    q = enc.quanta(6)
    trial = dict(controller=exp.arm.controller(), feedforward=exp.arm.feedforward(), seed=(2, 0), sensor=enc)
    one = run_episode(MujocoArm("puma560"), exp.reference, **trial)
    pair = run_episodes([MujocoArm("puma560"), MujocoJoint()], [exp.reference, SHORT],
                        controllers=[exp.arm.controller(), C], feedforwards=[exp.arm.feedforward(), None],
                        seeds=[(2, 0), 0], sensors=[enc, None])
    v = measurement_noise(exp.reference.N, (enc.noise_counts * q) ** 2, (2, 0), 6)
    np.testing.assert_array_equal(one.y, q * np.round((one.x + v) / q))  # joint j on its own grid q_j
    np.testing.assert_allclose(pair[0].x, one.x, rtol=0, atol=1e-9)  # mujoco.batch with a Gaussian neighbour
    np.testing.assert_array_equal(np.round(pair[0].y / q), np.round(one.y / q))  # (x to rounding, as above)
    np.testing.assert_array_equal(pair[1].y, pair[1].x + measurement_noise(SHORT.N, 2.5e-5, 0))  # eq. 30 there


@pytest.mark.parametrize("name", ["mujoco-coulomb", "exact", "user"])
def test_the_gaussian_sensor_is_the_noise_variance_path_bit_for_bit(name):
    a = run_episode(MAKERS[name](), SHORT, ilc_input=ilc_input(2), seed=3, noise_variance=1e-5)
    b = run_episode(MAKERS[name](), SHORT, ilc_input=ilc_input(2), seed=3, sensor=GaussianNoise(1e-5))
    c = run_episode(MAKERS[name](), SHORT, ilc_input=ilc_input(2), seed=3)
    d = run_episode(MAKERS[name](), SHORT, ilc_input=ilc_input(2), seed=3, sensor=GaussianNoise())
    for k in ("x", "y", "u_fb"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
        np.testing.assert_array_equal(getattr(c, k), getattr(d, k))


@pytest.mark.parametrize("name", ["mujoco-coulomb", "exact", "user"])
def test_an_encoder_without_its_gaussian_part_makes_seeds_irrelevant(name):
    enc = Encoder(counts_per_rev=2000)
    a = run_episode(MAKERS[name](), SHORT, seed=0, sensor=enc)
    b = run_episode(MAKERS[name](), SHORT, seed=17, sensor=enc)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.y, measure(enc, a.x, np.zeros_like(a.x)))
    c = run_episode(MAKERS[name](), SHORT, seed=17, sensor=COARSE)  # with a Gaussian part they differ
    assert np.max(np.abs(c.x - a.x)) > 0


def test_a_learner_takes_the_sensor_into_every_trial():
    from mjilc.learning.driver import learn

    res = [learn("combined", plant=AnalyticJoint(), reference=SHORT, iterations=3, seed=s, sensor=Encoder(2000))
           for s in (0, 1)]
    # deterministic reading: the seeds change nothing (the friction estimate, from the quantised y, included)
    np.testing.assert_array_equal(res[0].error_norms, res[1].error_norms)
    ep = res[0].episodes[-1]
    np.testing.assert_array_equal(ep.y, measure(Encoder(2000), ep.x, np.zeros_like(ep.x)))


def test_a_sensor_that_is_not_one_is_refused():
    from mjilc.errors import ConfigError

    with pytest.raises(ConfigError, match="sensor must be an mjilc.model.sensors"):
        run_episode(AnalyticJoint(), SHORT, sensor=2.5e-5)
    with pytest.raises(ConfigError, match="one per joint"):
        run_episode(AnalyticJoint(), SHORT, sensor=Encoder(counts_per_rev=(1000.0, 2000.0)))
