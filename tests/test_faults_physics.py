""""physics sanity": a trial MuJoCo flagged unstable, or whose position left the reference by more than
100 x its span, ends the run "failed" naming the approach and the sample, never "completed" (mjilc.sanity,
docs/faults.md, "Physics sanity")."""

import numpy as np
import pytest

import mjilc
from mjilc import learn, reference
from mjilc.control.feedback import ControllerParams
from mjilc.sanity import MIN_SPAN, SPAN_FACTOR, state_bound


def test_the_bound_is_100_spans_of_the_reference():
    ref = reference.paper()
    span = float(ref.r.max() - ref.r.min())  # the closed form of the bound: 100 (max - min)
    assert state_bound(ref.r) == pytest.approx(SPAN_FACTOR * span, rel=0, abs=0)
    assert state_bound(np.full(10, 3.0)) == SPAN_FACTOR * MIN_SPAN  # a constant reference: 1 rad
    two = np.column_stack([np.linspace(0, 1, 5), np.linspace(0, 4, 5)])
    assert state_bound(two) == SPAN_FACTOR * 4.0  # the largest joint's span


def test_an_unstable_mujoco_simulation_fails_the_run_naming_the_approach():
    # K_P = 1e7 N m/rad at T = 10 ms: the PD torque passes MuJoCo's mjMAXVAL = 1e10 within a few samples, MuJoCo
    # warns "Nan, Inf or huge value in CTRL" and resets the joint; this run was once "completed"
    res = learn("conventional", plant=mjilc.MujocoJoint(), reference=reference.paper(), iterations=2,
                controller=ControllerParams(kp=1e7, kd=0.0))
    assert res.status == "failed"
    assert "approach 'conventional', trial 0: MuJoCo flagged the simulation unstable" in res.message
    assert "BADCTRL" in res.message


class _Runaway:
    """A user's plant that follows the exact joint, then from call `at` on adds 1000 rad to its position: finite
    but 10 x beyond the bound of the paper reference (100 x its span of ~1 rad)."""

    def __init__(self, at):
        self.inner, self.at, self.calls, self.n_joints = mjilc.AnalyticJoint(), at, 0, 1
        self.params = self.inner.params

    def reset(self, q=0.0, qd=0.0):
        self.inner.reset(q, qd)

    def state(self):
        return self.inner.state()

    def step(self, torque, duration):
        self.calls += 1
        q, qd = self.inner.step(torque, duration)
        return (q + 1000.0 if self.calls >= self.at else q), qd


def test_a_state_beyond_100_spans_fails_the_run_naming_the_sample():
    ref = reference.paper()
    # in trial 0: a later trial whose error grows is "diverged" (10 x iteration 0's norm) first, as before; the
    # bound catches what that test cannot, a trial 0 that has blown up (it is the divergence test's baseline)
    res = learn("conventional", plant=_Runaway(at=8), reference=ref, iterations=3)
    assert res.status == "failed"
    # step call 8 returns the state of sample 8 (x[0] is the reset state)
    assert "approach 'conventional', trial 0: at sample 8 the position is" in res.message
    assert "beyond 100 x its span" in res.message
