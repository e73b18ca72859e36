"""The closed loop (eq. 30-32): the equations it records, an independent linear simulation, determinism,
and input validation."""

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from mjilc import AnalyticJoint, ConfigError, ControllerParams, JointParams, MujocoJoint
from mjilc import reference as refs
from mjilc.control.loop import run_episode

C = ControllerParams()


def test_recorded_signals_satisfy_eq_30_to_32():
    rng = np.random.default_rng(5)
    ref = refs.paper()
    u_ilc = 0.01 * rng.standard_normal(ref.N)
    fric = 0.2 * np.sign(ref.velocity)
    ep = run_episode(AnalyticJoint(), ref, ilc_input=u_ilc, friction_torque=fric, seed=3)
    ec = ep.r + ep.u_ilc - ep.y
    u_fb = C.kp * ec + C.kd / C.T * np.diff(ec, prepend=0.0)
    rr = np.concatenate(([ep.r[0]] * 2, ep.r))
    u_ff = 0.0094 * (rr[2:] - 2 * rr[1:-1] + rr[:-2]) / C.T**2
    np.testing.assert_allclose(ep.u_fb, u_fb, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ep.u_ff, u_ff, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ep.u, ep.u_fb + ep.u_ff + ep.u_fric, rtol=0, atol=1e-14)  # summation order only
    np.testing.assert_array_equal(ep.e, ep.r - ep.y)
    assert ep.x[0] == ep.r[0] and ep.N == 400 and ep.T == pytest.approx(0.01)
    assert all(a.shape == (400,) and not a.flags.writeable for a in ep.arrays().values())


def linear_loop(ref, T, p, c, u_ilc, injection, noise):
    """Independent simulation of the friction-free loop: ZOH discretisation of 1/(J s^2 + f_v s) by scipy, the
    PD and FF written out as difference equations."""
    A = np.array([[0.0, 1.0], [0.0, -p.fv / p.J]])
    B = np.array([[0.0], [1.0 / p.J]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    z = np.array([ref.r[0], 0.0])
    r = ref.r
    xs, ec_prev = [], 0.0
    for n in range(ref.N):
        xs.append(z[0])
        y = z[0] + noise[n]
        ec = r[n] + (u_ilc[n] if injection == "reference" else 0.0) - y
        rm1 = r[n - 1] if n >= 1 else r[0]
        rm2 = r[n - 2] if n >= 2 else r[0]
        u = c.kp * ec + c.kd / T * (ec - ec_prev) + p.J * (r[n] - 2 * rm1 + rm2) / T**2
        u += u_ilc[n] if injection == "torque" else 0.0
        ec_prev = ec
        z = Ad @ z + Bd[:, 0] * u
    return np.array(xs)


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_friction_free_loop_equals_independent_linear_simulation(injection):
    p = JointParams(fc=0.0)
    ref = refs.paper()
    rng = np.random.default_rng(1)
    u_ilc = 0.05 * rng.standard_normal(ref.N)
    noise = 0.005 * rng.standard_normal(ref.N)
    ep = run_episode(AnalyticJoint(p), ref, ilc_input=u_ilc, injection=injection, noise=noise)
    x = linear_loop(ref, C.T, p, C, u_ilc, injection, noise)
    # both exact; they differ by rounding in 400 steps of a stable loop
    assert np.max(np.abs(ep.x - x)) <= 1e-10


def test_paper_episode_scale():
    # measured 0.312-0.322 over seeds 0-4 on the exact plant with noise (docs/tolerances.md P2)
    ep = run_episode(AnalyticJoint(), refs.paper())
    assert 0.30 <= ep.error_norm <= 0.34


@pytest.mark.parametrize("make", [AnalyticJoint, MujocoJoint])
def test_same_seed_same_episode(make):
    ref = refs.paper()
    a = run_episode(make(), ref, seed=7)
    b = run_episode(make(), ref, seed=7)
    c = run_episode(make(), ref, seed=8)
    for k, arr in a.arrays().items():
        np.testing.assert_array_equal(arr, b.arrays()[k])
    assert not np.array_equal(a.y, c.y)


def test_seed_sequences_name_noise_realisations():
    ref = refs.paper()
    a = run_episode(AnalyticJoint(), ref, seed=(0, 3))
    b = run_episode(AnalyticJoint(), ref, seed=(0, 3), noise_variance=0.0)
    np.testing.assert_allclose((a.y - a.x) / math.sqrt(2.5e-5), np.random.default_rng((0, 3)).standard_normal(400),
                               rtol=1e-9)
    assert np.array_equal(b.y, b.x)


def test_torque_injection_adds_to_torque():
    ref = refs.paper()
    u_ilc = np.full(ref.N, 0.05)
    ep = run_episode(AnalyticJoint(), ref, ilc_input=u_ilc, injection="torque", noise_variance=0)
    np.testing.assert_allclose(ep.u, ep.u_fb + ep.u_ff + ep.u_fric + u_ilc, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ep.u_fb, C.kp * ep.e + C.kd / C.T * np.diff(ep.e, prepend=0), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ilc_input": np.zeros(399)}, r"ilc_input must have shape \(400,\) to match the reference, got \(399,\)"),
        ({"ilc_input": np.zeros((400, 1))}, r"ilc_input must have shape \(400,\)"),
        ({"friction_torque": np.r_[np.zeros(399), np.nan]}, "friction_torque has a non-finite value at index 399"),
        ({"injection": "state"}, "injection must be one of"),
        ({"noise_variance": -1.0}, r"noise_variance must be >= 0, got -1.0 rad\^2"),
        ({"noise_variance": math.inf}, "noise_variance must be finite"),
        ({"controller": ControllerParams(T=0.02)}, "reference sample time 0.01 s differs from controller T = 0.02 s"),
        ({"noise": np.zeros(3)}, r"noise must have shape \(400,\)"),
    ],
)
def test_bad_episode_input_rejected(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        run_episode(AnalyticJoint(), refs.paper(), **kwargs)


def test_references():
    p = refs.paper()
    assert p.N == 400 and p.r[0] == 0 and p.r.max() == pytest.approx(1.0) and p.velocity.max() == pytest.approx(
        math.pi / 2, rel=1e-4)
    q = refs.point_to_point(distance=0.5, move_time=1.0, dwell=0.5)
    assert q.N == 350 and q.r[0] == 0 and q.r[-1] == pytest.approx(0.0, abs=1e-12) and q.r.max() == pytest.approx(0.5)
    # the velocity is the derivative of the position: central differences agree to O(T^2)
    np.testing.assert_allclose(np.gradient(q.r, q.T)[1:-1], q.velocity[1:-1], atol=2e-3)
    s = refs.from_samples(np.linspace(0, 1, 11), 0.1)
    np.testing.assert_allclose(s.velocity, 1.0)
    with pytest.raises(ConfigError, match="duration = 4.005 s is not a whole number"):
        refs.paper(duration=4.005)
    with pytest.raises(ConfigError, match="reference samples must be finite"):
        refs.from_samples(np.array([0.0, np.nan]), 0.01)


def test_reference_csv(tmp_path):
    f = tmp_path / "r.csv"
    f.write_text("t,r\n0,0\n0.01,0.1\n0.02,0.2\n")
    r = refs.load_csv(str(f))
    assert r.N == 3 and r.T == pytest.approx(0.01)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,r\n0,0\n0.01,x\n")
    with pytest.raises(ConfigError, match=r"line 3: r = 'x' is not a number"):
        refs.load_csv(str(bad))
    with pytest.raises(ConfigError, match="cannot be read"):
        refs.load_csv(str(tmp_path / "missing.csv"))
