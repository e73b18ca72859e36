"""Tests of mjilc.learning.friction_model, strongest reference first: closed forms (paper eq. 19-27), B-spline identities,
twin experiments that recover known friction, the velocity estimator on the paper's setting, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjilc.errors import ConfigError
from mjilc.learning.friction_model import (
    AsymmetricCoulombBasis,
    BSplineBasis,
    CoulombBasis,
    CoulombViscousBasis,
    FrictionModel,
    estimate,
    estimate_update,
    estimate_velocity,
    symmetric_breakpoints,
    update_matrices,
)

EPS = np.finfo(float).eps
T = 0.01  # paper sample time [s]
N = 400  # paper trial: 4 s at T
NOISE_STD = 0.005  # sqrt(2.5e-5) rad, paper eq. 30


def paper_reference() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t, r = 0.5(1 - cos(pi t)) and its exact derivative r' on the paper's sample grid."""
    t = np.arange(N) * T
    return t, 0.5 * (1 - np.cos(np.pi * t)), 0.5 * np.pi * np.sin(np.pi * t)


def spd(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random symmetric positive definite matrix with condition number below ~10."""
    A = rng.normal(size=(n, n))
    return A @ A.T / n + np.eye(n)


def coulomb_data(rng: np.random.Generator, n_samples: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Nonzero velocities (so Phi' Phi = N_s exactly, as eq. 24-27 assume) and noisy torques."""
    v = rng.uniform(0.05, 2.0, n_samples) * rng.choice([-1.0, 1.0], n_samples)
    return CoulombBasis().regressors(v), 0.2 * np.sign(v) + 0.01 * v + rng.normal(0, 0.02, n_samples)


# ---------------------------------------------------------------- closed forms: paper eq. 19-27


@pytest.mark.parametrize("rho, lam", [(0.0, 0.0), (0.0, 30.0), (5.0, 0.0), (5.0, 30.0)])
def test_coulomb_update_is_eq_24_25(rho: float, lam: float) -> None:
    rng = np.random.default_rng(1)
    Phi, Y = coulomb_data(rng)
    Ns, theta_prev = len(Y), np.array([0.13])
    E = Y - Phi @ theta_prev
    expected = (lam + Ns) / (rho + lam + Ns) * (theta_prev + Phi.T @ E / (lam + Ns))
    Q, L = update_matrices(Phi, V=1.0, W1=rho, W2=lam)
    # a handful of flops on O(1) numbers: a few ulp
    np.testing.assert_allclose(Q, [[(lam + Ns) / (rho + lam + Ns)]], rtol=8 * EPS)  # eq. 24
    np.testing.assert_allclose(L, Phi.T / (lam + Ns), rtol=8 * EPS)  # eq. 25
    np.testing.assert_allclose(estimate(Phi, Y, theta_prev, W1=rho, W2=lam), expected, rtol=64 * EPS)
    np.testing.assert_allclose(estimate_update(Phi, Y, theta_prev, W1=rho, W2=lam), expected, rtol=64 * EPS)


def test_coulomb_no_regularisation_is_eq_26() -> None:
    rng = np.random.default_rng(2)
    Phi, Y = coulomb_data(rng)
    lam, theta_prev = 12.0, np.array([0.5])
    eq26 = theta_prev + Phi.T @ (Y - Phi @ theta_prev) / (lam + len(Y))
    np.testing.assert_allclose(estimate(Phi, Y, theta_prev, W2=lam), eq26, rtol=64 * EPS)  # a few ulp


def test_coulomb_one_step_is_eq_27_mean_of_sign_times_y() -> None:
    rng = np.random.default_rng(3)
    Phi, Y = coulomb_data(rng)
    eq27 = np.mean(Phi[:, 0] * Y)
    # theta_prev must not matter with W2 = 0; summation order differs from np.mean: a few ulp
    for theta_prev in ([0.0], [7.0]):
        np.testing.assert_allclose(estimate(Phi, Y, theta_prev), [eq27], rtol=64 * EPS)


def test_w2_slows_the_change_of_theta_geometrically_as_eq_26_says() -> None:
    # Repeating eq. 26 on the same data: theta_k - theta* = (lam/(lam+N_s))^k (theta_0 - theta*),
    # theta* = Phi'Y/N_s (eq. 27).
    rng = np.random.default_rng(4)
    Phi, Y = coulomb_data(rng)
    lam, Ns = 40.0, len(Y)
    theta_star, theta = np.mean(Phi[:, 0] * Y), np.array([1.0])
    for k in range(1, 21):
        theta = estimate(Phi, Y, theta, W2=lam)
        expected = theta_star + (lam / (lam + Ns)) ** k * (1.0 - theta_star)
        # rounding of k contracting steps accumulates to at most ~k ulp
        assert abs(theta[0] - expected) <= 64 * k * EPS


@pytest.mark.parametrize("n", [1, 3, 6])
def test_direct_equals_update_form_and_stacked_least_squares(n: int) -> None:
    rng = np.random.default_rng(10 + n)
    Ns = 30
    Phi, Y, theta_prev = rng.normal(size=(Ns, n)), rng.normal(size=Ns), rng.normal(size=n)
    V, W1, W2 = spd(rng, Ns), spd(rng, n), spd(rng, n)
    direct = estimate(Phi, Y, theta_prev, V=V, W1=W1, W2=W2)
    update = estimate_update(Phi, Y, theta_prev, V=V, W1=W1, W2=W2)
    # independent reference: ||Y - Phi th||_V^2 = ||Cv'(Y - Phi th)||^2 with V = Cv Cv' (Cholesky), etc.
    Cv, C1, C2 = (np.linalg.cholesky(M) for M in (V, W1, W2))
    A = np.vstack([Cv.T @ Phi, C1.T, C2.T])
    b = np.concatenate([Cv.T @ Y, np.zeros(n), C2.T @ theta_prev])
    stacked = np.linalg.lstsq(A, b, rcond=None)[0]
    # backward-stable solves with cond <= ~1e3 here: error ~cond*eps ~1e-13; 1e-10 leaves margin
    np.testing.assert_allclose(direct, stacked, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(update, direct, rtol=1e-10, atol=1e-12)


def test_scalar_and_diagonal_weights_equal_their_matrices() -> None:
    rng = np.random.default_rng(20)
    Phi, Y, theta_prev = rng.normal(size=(25, 3)), rng.normal(size=25), rng.normal(size=3)
    v, w1, w2 = rng.uniform(0.5, 2, 25), rng.uniform(0.1, 1, 3), 2.5
    dense = estimate(Phi, Y, theta_prev, V=np.diag(v), W1=np.diag(w1), W2=w2 * np.eye(3))
    # identical arithmetic up to summation order: a few ulp
    np.testing.assert_allclose(estimate(Phi, Y, theta_prev, V=v, W1=w1, W2=w2), dense, rtol=1e-13)


def test_singular_normal_matrix_falls_back_to_minimum_norm() -> None:
    # the last B-spline has no sample in its support: all-zero column of Phi
    basis = BSplineBasis([-2.0, -1.0, 0.0, 1.0, 2.0], degree=1)
    v = np.linspace(-2.0, 0.5, 60)
    Phi = basis.regressors(v)
    assert np.all(Phi[:, -1] == 0) and Phi[:, :-1].any(axis=0).all()
    Y, theta_prev = 0.3 * v + 0.1, np.full(basis.n, 9.0)
    theta = estimate(Phi, Y, theta_prev)
    assert np.all(np.isfinite(theta)) and theta[-1] == pytest.approx(0.0, abs=1e-12)  # min norm: exactly 0
    # the supported coefficients interpolate the line at the breakpoints (degree 1 is exact on lines)
    np.testing.assert_allclose(theta[:-1], 0.3 * np.array([-2.0, -1.0, 0.0, 1.0]) + 0.1, atol=1e-12)
    # with W2 > 0 and W1 = 0 the unsupported coefficient keeps theta_prev (row: W2 th = W2 th_prev)
    assert estimate(Phi, Y, theta_prev, W2=1e-3)[-1] == pytest.approx(9.0, rel=1e-12)
    # with no data at all and no weights: theta = 0, no exception
    np.testing.assert_array_equal(estimate(np.zeros((5, 2)), np.ones(5), [1.0, 2.0]), 0.0)


# ---------------------------------------------------------------- B-spline identities

BP = [-2.0, -0.7, -0.1, 0.0, 0.1, 0.7, 2.0]


@pytest.mark.parametrize("degree", [0, 1, 2, 3, 5])
def test_bspline_partition_of_unity_count_and_sign(degree: int) -> None:
    basis = BSplineBasis(BP, degree=degree)
    assert basis.n == len(BP) + degree - 1
    v = np.concatenate([np.linspace(-2, 2, 1001), BP])
    Phi = basis.regressors(v)
    assert Phi.shape == (len(v), basis.n)
    np.testing.assert_allclose(Phi.sum(axis=1), 1.0, atol=1e-12)  # de Boor recursion rounding, ~1e-16
    assert np.all(Phi >= 0)
    assert basis.regressors([2.0])[0, -1] == pytest.approx(1.0, abs=1e-12)  # right end point included
    assert basis.regressors([-2.0])[0, 0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("degree", [0, 1, 3])
def test_bspline_clamps_outside_the_breakpoints(degree: int) -> None:
    basis = BSplineBasis(BP, degree=degree)
    np.testing.assert_array_equal(basis.regressors([-50.0, -2.0001]), basis.regressors([-2.0, -2.0]))
    np.testing.assert_array_equal(basis.regressors([2.0001, 1e6]), basis.regressors([2.0, 2.0]))


@pytest.mark.parametrize("degree", [0, 1, 3])
def test_bspline_support(degree: int) -> None:
    basis = BSplineBasis(BP, degree=degree)
    t = basis.knots
    v = np.linspace(-2, 2, 4001)
    Phi = basis.regressors(v)
    for i in range(basis.n):
        lo, hi = t[i], t[i + degree + 1]
        assert np.all(Phi[(v < lo) | (v > hi), i] == 0), f"function {i} nonzero outside [{lo}, {hi}]"
        inside = (v > lo) & (v < hi)
        assert np.all(Phi[inside, i] > 0), f"function {i} not positive inside ({lo}, {hi})"


def test_bspline_degree_0_and_1_closed_forms() -> None:
    b = np.array(BP)
    # degree 0: indicator of [b_j, b_{j+1}); degree 1: hat functions, Phi(breakpoints) = I
    np.testing.assert_array_equal(BSplineBasis(BP, degree=0).regressors(0.5 * (b[1:] + b[:-1])), np.eye(6))
    np.testing.assert_allclose(BSplineBasis(BP, degree=1).regressors(b), np.eye(7), atol=1e-15)


def test_cubic_splines_reproduce_a_cubic_polynomial() -> None:
    basis = BSplineBasis(symmetric_breakpoints(2.0), degree=3)
    v = np.linspace(-2, 2, 801)
    p = 0.3 - 1.2 * v + 0.5 * v**2 + 0.7 * v**3
    Phi = basis.regressors(v)
    theta = np.linalg.lstsq(Phi, p, rcond=None)[0]
    # the spline space contains cubics: residual is rounding only, amplified by cond(Phi) ~1e2
    assert np.max(np.abs(Phi @ theta - p)) <= 1e-10


@settings(max_examples=60, deadline=None)
@given(
    gaps=st.lists(st.floats(0.01, 5.0), min_size=1, max_size=8),
    start=st.floats(-5.0, 5.0),
    degree=st.integers(0, 5),
    u=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20),
)
def test_property_partition_of_unity_at_random_points(gaps, start, degree, u) -> None:
    b = start + np.concatenate([[0.0], np.cumsum(gaps)])
    basis = BSplineBasis(b, degree=degree)
    Phi = basis.regressors(b[0] + np.array(u) * (b[-1] - b[0]))
    assert np.all(Phi >= 0)
    np.testing.assert_allclose(Phi.sum(axis=1), 1.0, atol=1e-12)  # rounding of the recursion, ~1e-15


def test_symmetric_breakpoints() -> None:
    b = symmetric_breakpoints(2.0)
    assert b[0] == -2.0 and b[-1] == 2.0 and 0.0 in b
    np.testing.assert_array_equal(b, -b[::-1])
    gaps = np.diff(b)
    assert np.all(gaps > 0)
    half = gaps[len(gaps) // 2:]
    assert np.all(np.diff(half) > 0)  # spacing grows away from 0
    assert 0.015 < b[len(b) // 2 + 1] < 0.03  # the documented ~0.022 rad/s innermost breakpoint
    u = symmetric_breakpoints(1.0, 7, concentration=1e-6)  # c -> 0: uniform grid
    np.testing.assert_allclose(u, np.linspace(-1, 1, 7), atol=1e-9)


# ---------------------------------------------------------------- twin experiments: recover known friction

FC, FV = 0.2, 0.01  # paper Section 6 [N m], [N m s/rad]


def true_friction(v: np.ndarray) -> np.ndarray:
    return FC * np.sign(v) + FV * v


def test_twin_coulomb_viscous_recovered_exactly() -> None:
    _, _, rd = paper_reference()
    basis = CoulombViscousBasis()
    theta = estimate(basis.regressors(rd), true_friction(rd), np.zeros(2))
    np.testing.assert_allclose(theta, [FC, FV], rtol=1e-12)  # noise-free, well conditioned: rounding only
    model = FrictionModel(basis, theta)
    np.testing.assert_allclose(model.torque([-1.0, 0.0, 1.5]), true_friction(np.array([-1.0, 0.0, 1.5])),
                               atol=1e-13)
    assert model.describe() == {"basis": {"kind": "coulomb_viscous"}, "theta": theta.tolist()}


def test_twin_asymmetric_coulomb_recovered_exactly() -> None:
    v = np.linspace(-2, 2, 101)
    Y = np.where(v > 0, 0.25, np.where(v < 0, -0.15, 0.0))
    theta = estimate(AsymmetricCoulombBasis().regressors(v), Y, np.zeros(2))
    np.testing.assert_allclose(theta, [0.25, 0.15], rtol=1e-13)  # exact model, rounding only


def test_twin_linear_splines_exact_away_from_the_step() -> None:
    # degree 1 is piecewise linear, so it represents f_c sign(v) + f_v v exactly on |v| >= b_1 when no
    # sample falls inside the step interval (-b_1, b_1)
    b = symmetric_breakpoints(2.0)
    b1 = b[len(b) // 2 + 1]
    v = np.linspace(-2, 2, 2001)
    v = v[np.abs(v) >= b1]
    model = FrictionModel(BSplineBasis(b, degree=1), np.zeros(len(b)))
    theta = estimate(model.basis.regressors(v), true_friction(v), model.theta)
    np.testing.assert_allclose(FrictionModel(model.basis, theta).torque(v), true_friction(v), atol=1e-12)


def test_twin_cubic_splines_within_gibbs_tolerance() -> None:
    b = symmetric_breakpoints(2.0)
    b1 = b[len(b) // 2 + 1]
    v = np.linspace(-2, 2, 2001)
    basis = BSplineBasis(b)
    theta = estimate(basis.regressors(v), true_friction(v), np.zeros(basis.n))
    err = np.abs(FrictionModel(basis, theta).torque(v) - true_friction(v))
    # a least-squares cubic spline rings next to the step (Gibbs-like); measured on these knots:
    # 0.042 N m for |v| >= b_1 = 0.022 rad/s and 0.0067 N m for |v| >= 0.2 rad/s
    assert err[np.abs(v) >= b1].max() <= 0.05  # 25 % of f_c
    assert err[np.abs(v) >= 0.2].max() <= 0.01  # 5 % of f_c


def test_twin_coulomb_from_estimated_velocity_on_the_paper_setting() -> None:
    _, r, rd = paper_reference()
    y = r + np.random.default_rng(0).normal(0, NOISE_STD, N)
    v_hat = estimate_velocity(y, T)
    Y = true_friction(rd)
    fc_hat = estimate(CoulombBasis().regressors(v_hat), Y, [0.0])[0]
    # with the exact signs eq. 27 gives mean(sign(r') Y) (Coulomb absorbs f_v mean|r'|); each sign error
    # (only near reversals) moves the sum by at most 2 max|Y|
    exact_signs = np.mean(np.sign(rd) * Y)
    wrong = np.sum(np.sign(v_hat) != np.sign(rd))
    assert wrong <= 10
    assert abs(fc_hat - exact_signs) <= 2 * np.abs(Y).max() * wrong / N + 1e-15


# ---------------------------------------------------------------- velocity estimator


def test_velocity_on_the_paper_setting() -> None:
    _, r, rd = paper_reference()
    for seed in range(5):
        y = r + np.random.default_rng(seed).normal(0, NOISE_STD, N)
        v_hat = estimate_velocity(y, T)
        assert v_hat.shape == y.shape
        rms = np.sqrt(np.mean((v_hat - rd) ** 2))
        rms_diff = np.sqrt(np.mean((np.diff(y) / T - rd[1:]) ** 2))
        # measured over 200 seeds: mean 0.018, worst 0.027 rad/s; plain difference ~0.70 rad/s
        assert rms <= 0.03
        assert rms * 5 <= rms_diff
        # worst |error| over 200 seeds was 0.17 rad/s, so the sign is right wherever |r'| > 0.2 rad/s
        fast = np.abs(rd) > 0.2
        np.testing.assert_array_equal(np.sign(v_hat[fast]), np.sign(rd[fast]))


@pytest.mark.parametrize("n_samples", [400, 41, 20, 5])
def test_velocity_exact_on_ramp_and_cubic(n_samples: int) -> None:
    # Savitzky-Golay of degree 3 is exact on polynomials up to degree 3, interior and (mode='interp') ends;
    # short trials shrink the window; rounding of O(100)-sized coefficients times O(1) data ~1e-12
    t = np.arange(n_samples) * T
    np.testing.assert_allclose(estimate_velocity(0.3 + 1.7 * t, T), 1.7, atol=1e-9)
    cubic = 0.1 + 0.5 * t - 2.0 * t**2 + 0.8 * t**3
    np.testing.assert_allclose(estimate_velocity(cubic, T), 0.5 - 4.0 * t + 2.4 * t**2, atol=1e-9)
    np.testing.assert_allclose(estimate_velocity(0.3 + 1.7 * t, T, method="gradient"), 1.7, atol=1e-9)


BASES = [CoulombBasis(), CoulombViscousBasis(), AsymmetricCoulombBasis(), BSplineBasis(BP)]


def test_describe_is_json() -> None:
    for basis in BASES:
        model = FrictionModel(basis, np.full(basis.n, 0.1))
        assert json.loads(json.dumps(model.describe())) == model.describe()
    assert BSplineBasis(BP, degree=2).describe() == {"kind": "bspline", "degree": 2, "breakpoints": BP}


# ---------------------------------------------------------------- bad input: type and message

@pytest.mark.parametrize("basis", BASES, ids=lambda b: type(b).__name__)
@pytest.mark.parametrize("v, match", [(np.zeros((3, 2)), r"v must be a 1-D"), ([0.1, np.nan], r"v must be finite"),
                                      ([np.inf], r"v must be finite")])
def test_bad_velocities(basis, v, match) -> None:
    with pytest.raises(ConfigError, match=match):
        basis.regressors(v)


@pytest.mark.parametrize("kwargs, match", [
    ({"breakpoints": [1.0]}, r"breakpoints must be a 1-D sequence of >= 2"),
    ({"breakpoints": [[0.0, 1.0]]}, r"breakpoints must be a 1-D"),
    ({"breakpoints": [0.0, 1.0, 1.0]}, r"breakpoints must be strictly increasing"),
    ({"breakpoints": [1.0, 0.0]}, r"breakpoints must be strictly increasing"),
    ({"breakpoints": [0.0, np.nan]}, r"breakpoints must be finite"),
    ({"breakpoints": [0.0, 1.0], "degree": -1}, r"degree must be an integer >= 0"),
    ({"breakpoints": [0.0, 1.0], "degree": 2.5}, r"degree must be an integer >= 0"),
    ({"breakpoints": [0.0, 1.0], "degree": True}, r"degree must be an integer >= 0"),
])
def test_bad_bspline(kwargs, match) -> None:
    with pytest.raises(ConfigError, match=match):
        BSplineBasis(**kwargs)


@pytest.mark.parametrize("args, kwargs, match", [
    ((0.0,), {}, r"v_max must be > 0"),
    ((np.nan,), {}, r"v_max must be finite"),
    ((2.0, 10), {}, r"n must be an odd integer >= 3"),
    ((2.0, 1), {}, r"n must be an odd integer >= 3"),
    ((2.0, 11), {"concentration": 0.0}, r"concentration must be > 0"),
])
def test_bad_symmetric_breakpoints(args, kwargs, match) -> None:
    with pytest.raises(ConfigError, match=match):
        symmetric_breakpoints(*args, **kwargs)


@pytest.mark.parametrize("theta, match", [([0.1, 0.2], r"theta must have shape \(1,\)"),
                                          (0.2, r"theta must have shape \(1,\)"),
                                          ([np.nan], r"theta must be finite")])
def test_bad_model(theta, match) -> None:
    with pytest.raises(ConfigError, match=match):
        FrictionModel(CoulombBasis(), theta)


GOOD = {"Phi": np.ones((4, 2)), "Y": np.ones(4), "theta_prev": np.zeros(2)}


@pytest.mark.parametrize("estimator", [estimate, estimate_update])
@pytest.mark.parametrize("change, match", [
    ({"Phi": np.ones(4)}, r"Phi must be a 2-D \(N, n\)"),
    ({"Phi": np.full((4, 2), np.nan)}, r"Phi must be finite"),
    ({"Y": np.ones(3)}, r"Y must have shape \(4,\)"),
    ({"Y": [1.0, np.inf, 1.0, 1.0]}, r"Y must be finite"),
    ({"theta_prev": np.zeros(3)}, r"theta_prev must have shape \(2,\)"),
    ({"V": np.ones(3)}, r"V must be a scalar, shape \(4,\) or \(4, 4\)"),
    ({"V": np.eye(2)}, r"V must be a scalar, shape \(4,\) or \(4, 4\)"),
    ({"V": np.nan}, r"V must be finite"),
    ({"V": -1.0}, r"V must be >= 0"),
    ({"W1": np.ones((2, 3))}, r"W1 must be a scalar, shape \(2,\) or \(2, 2\)"),
    ({"W1": [1.0, -1.0]}, r"W1 must be >= 0"),
    ({"W2": np.array([[1.0, 1.0], [0.0, 1.0]])}, r"W2 must be symmetric"),
    ({"W2": np.array([[1.0, 2.0], [2.0, 1.0]])}, r"W2 must be positive semi-definite"),
])
def test_bad_estimate(estimator, change, match) -> None:
    args = {**GOOD, **change}
    with pytest.raises(ConfigError, match=match):
        estimator(args.pop("Phi"), args.pop("Y"), args.pop("theta_prev"), **args)


@pytest.mark.parametrize("y, Ts, kwargs, match", [
    (np.zeros((10, 2)), T, {}, r"y must be a 1-D"),
    ([0.0, np.nan, 0.0, 0.0, 0.0], T, {}, r"y must be finite"),
    (np.zeros(50), 0.0, {}, r"T must be > 0"),
    (np.zeros(50), -0.01, {}, r"T must be > 0"),
    (np.zeros(50), np.inf, {}, r"T must be finite"),
    (np.zeros(50), T, {"method": "euler"}, r"method must be 'savgol' or 'gradient'"),
    (np.zeros(50), T, {"window": 0.02}, r"window = 0.02 s spans 3 samples"),
    (np.zeros(50), T, {"window": np.nan}, r"window must be finite"),
    (np.zeros(50), T, {"polyorder": 0}, r"polyorder must be an integer >= 1"),
    (np.zeros(4), T, {}, r"y has 4 samples; .* needs at least 5"),
    (np.zeros(1), T, {"method": "gradient"}, r"y has 1 samples"),
])
def test_bad_velocity_input(y, Ts, kwargs, match) -> None:
    with pytest.raises(ConfigError, match=match):
        estimate_velocity(y, Ts, **kwargs)
