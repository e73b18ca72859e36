"""SignedBSplineBasis: B-splines in |v| switched by the direction, so the Coulomb step is built in."""

import numpy as np
import pytest

from mjilc import ConfigError
from mjilc import friction as fr

V = np.r_[np.linspace(-3, -1e-3, 200), 0.0, np.linspace(1e-3, 3, 200)]


def test_symmetric_is_odd_and_sums_to_sign():
    b = fr.SignedBSplineBasis(fr.speed_breakpoints())
    Phi = b.regressors(V)
    assert Phi.shape == (V.size, 6)
    np.testing.assert_allclose(Phi.sum(axis=1), np.sign(V), atol=1e-12)  # partition of unity times sign(v)
    np.testing.assert_allclose(b.regressors(-V), -Phi, atol=1e-15)


def test_coulomb_and_stribeck_are_representable():
    b = fr.SignedBSplineBasis(fr.speed_breakpoints(2.0, 8, v_min=0.02))
    # Coulomb: theta = f_c (all ones) reproduces f_c sign(v) exactly, jump included
    np.testing.assert_allclose(b.regressors(V) @ np.full(b.n, 0.2), 0.2 * np.sign(V), atol=1e-12)
    # Stribeck (eq. 6) on 0.05 <= |v| <= 2 by least squares: smooth in |v|, so a cubic spline fits it closely
    fc, fs, vs, fv = 0.2, 0.3, 0.1, 0.01
    v = V[(np.abs(V) >= 0.05) & (np.abs(V) <= 2)]
    tau = (fc + (fs - fc) * np.exp(-(v / vs) ** 2)) * np.sign(v) + fv * v
    theta = fr.estimate(b.regressors(v), tau, np.zeros(b.n))
    assert np.max(np.abs(b.regressors(v) @ theta - tau)) <= 5e-3  # 2.5 % of f_s: 8 breakpoints over a 100:1 range


def test_asymmetric_branches_are_independent():
    b = fr.SignedBSplineBasis([0.1, 0.5, 1.6], degree=1, symmetric=False)
    assert b.n == 6
    theta = np.r_[np.full(3, 0.25), np.full(3, 0.15)]  # f_c+ = 0.25, f_c- = 0.15
    np.testing.assert_allclose(b.regressors(V) @ theta, np.where(V > 0, 0.25, np.where(V < 0, -0.15, 0.0)))


def test_speed_breakpoints():
    s = fr.speed_breakpoints(1.6, 4, v_min=0.1)
    np.testing.assert_allclose(s, [0.1, 0.1 * 16 ** (1 / 3), 0.1 * 16 ** (2 / 3), 1.6])
    with pytest.raises(ConfigError, match="0 < v_min < v_max"):
        fr.speed_breakpoints(0.1, 4, v_min=0.2)
    with pytest.raises(ConfigError, match="n must be an integer >= 2"):
        fr.speed_breakpoints(1.0, 1)
    with pytest.raises(ConfigError, match="speeds .* must be >= 0"):
        fr.SignedBSplineBasis([-0.1, 0.5])
    with pytest.raises(ConfigError, match="strictly increasing"):
        fr.SignedBSplineBasis([0.5, 0.1])
