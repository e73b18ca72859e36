"""One reference family for one joint and n: `reference.paper` and `reference.point_to_point` take per-joint
amplitudes and a start pose, and the arm's `cosine_reference` / `quintic_reference` are those plus the limit check
and the acceleration."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc import reference as refs
from mjilc.control.design import cosine_reference, quintic_reference, start_pose
from mjilc.errors import ConfigError
from mjilc.model.robot import puma560, two_link


def test_per_joint_paper_is_the_single_joints_columns_bit_for_bit():
    A = [0.5, -0.4, 1.0]
    many = refs.paper(amplitude=A)
    assert many.r.shape == (400, 3) and many.n_joints == 3
    for j, a in enumerate(A):
        one = refs.paper(amplitude=a)
        # (A/2) x and (A x)/2 are the same double (halving is exact); 0 + y = y
        np.testing.assert_array_equal(many.r[:, j], one.r + 0.0)
        np.testing.assert_array_equal(many.velocity[:, j], one.velocity)


def test_per_joint_point_to_point_matches_the_single_joint():
    many = refs.point_to_point(distance=[0.8, -0.3], start=[0.1, 0.2], move_time=0.8, dwell=0.4)
    for j, (d, x0) in enumerate(((0.8, 0.1), (-0.3, 0.2))):
        one = refs.point_to_point(distance=d, start=x0, move_time=0.8, dwell=0.4)
        # two groupings of x0 + D p: a few ulps of 1 rad
        np.testing.assert_allclose(many.r[:, j], one.r, rtol=0, atol=4e-16)
        np.testing.assert_allclose(many.velocity[:, j], one.velocity, rtol=0, atol=4e-15)


@pytest.mark.parametrize("params", [puma560(), two_link()], ids=lambda p: p.name)
def test_the_arm_references_are_the_family(params):
    q0 = start_pose(params)
    c = cosine_reference(params, q0)
    fam = refs.paper(0.01, amplitude=c.params["amplitudes"], start=q0, period=2.0, duration=4.0)
    np.testing.assert_array_equal(c.r, fam.r)
    np.testing.assert_array_equal(c.velocity, fam.velocity)
    q = quintic_reference(params, q0)
    fam = refs.point_to_point(0.01, distance=q.params["amplitudes"], start=q0)
    np.testing.assert_array_equal(q.r, fam.r)
    np.testing.assert_array_equal(q.velocity, fam.velocity)
    # the acceleration is the derivative of the velocity: a central difference errs by T^2/6 max|v'''| =
    # T^2/6 A w^4/2 <= 1e-4/6 * 1.0 * pi^4/2 = 8.1e-4 rad/s^2 (A <= 1 rad, w = pi rad/s)
    dv = np.gradient(c.velocity, 0.01, axis=0)[1:-1]
    np.testing.assert_allclose(c.acceleration[1:-1], dv, rtol=0, atol=1e-3)


def test_bad_per_joint_values_are_one_line():
    with pytest.raises(ConfigError, match=r"amplitude has 2 values and start 3; give one per joint"):
        refs.paper(amplitude=[1.0, 2.0], start=[0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match=r"distance\[1\] must be finite"):
        refs.point_to_point(distance=[1.0, float("nan")])
    assert refs.paper(start=0.5).r[0] == 0.5 and refs.paper(start=0.5).params["start"] == 0.5
