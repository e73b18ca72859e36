"""ILC updates against closed forms and independent matrix constructions."""

import numpy as np
import pytest
from scipy.signal import butter, sosfilt

from mjilc import ConfigError
from mjilc.learning.ilc import ConventionalILC, NormOptimalILC


def test_lead_is_a_shift_with_zero_tail():
    ilc = ConventionalILC(cutoff=None, gamma=0.5, delta=2)
    e = np.arange(6.0)
    np.testing.assert_array_equal(ilc.l_apply(e), [1.0, 1.5, 2.0, 2.5, 0.0, 0.0])
    np.testing.assert_array_equal(ilc.l_matrix(4), 0.5 * np.eye(4, k=2))
    np.testing.assert_array_equal(ilc.update(np.ones(6), e), np.ones(6) + ilc.l_apply(e))  # Q = 1


def test_q_is_h_transpose_h_of_the_causal_filter():
    ilc = ConventionalILC()
    N = 200
    sos = butter(2, 15.0 * 0.01 / np.pi, output="sos")
    impulse = sosfilt(sos, np.r_[1.0, np.zeros(N - 1)])
    H = np.array([[impulse[i - j] if i >= j else 0.0 for j in range(N)] for i in range(N)])
    Q = ilc.q_matrix(N)
    np.testing.assert_allclose(Q, H.T @ H, atol=1e-14)
    assert np.allclose(Q, Q.T, atol=1e-14)
    assert np.linalg.norm(Q, 2) <= 1 + 1e-12  # ||H||^2 <= max|H(e^iw)|^2 = 1 for a Butterworth filter


def test_q_response_is_squared_butterworth():
    ilc = ConventionalILC(cutoff=15.0)
    # digital Butterworth (bilinear, pre-warped): |H| = 1 at DC and 1/sqrt(2) exactly at the cut-off
    np.testing.assert_allclose(ilc.q_response(np.array([0.0, 15.0])), [1.0, 0.5], rtol=1e-12)


def test_update_equals_lifted_matrices():
    ilc = ConventionalILC()
    rng = np.random.default_rng(0)
    u, e = rng.standard_normal(300), rng.standard_normal(300)
    np.testing.assert_allclose(ilc.q_matrix(300) @ (u + ilc.l_matrix(300) @ e), ilc.update(u, e), atol=1e-13)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"cutoff": 400.0}, r"cutoff = 400.0 rad/s must be below the Nyquist frequency pi/T = 314.159"),
        ({"cutoff": -1.0}, "cutoff = -1.0 rad/s must be below the Nyquist frequency .* and > 0"),
        ({"delta": -1}, "delta must be an integer >= 0"),
        ({"delta": 1.5}, "delta must be an integer >= 0"),
        ({"order": 0}, "order must be an integer in 1..12"),
        ({"gamma": float("nan")}, "gamma must be finite"),
        ({"T": 0.0}, "T must be > 0"),
    ],
)
def test_conventional_rejects(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ConventionalILC(**kwargs)


def test_update_rejects_bad_arrays():
    ilc = ConventionalILC()
    with pytest.raises(ConfigError, match=r"e_k must have shape \(10,\)"):
        ilc.update(np.zeros(10), np.zeros(9))
    with pytest.raises(ConfigError, match="delta = 2 must be < N = 2"):
        ilc.update(np.zeros(2), np.zeros(2))
    with pytest.raises(ConfigError, match="e_k has a non-finite value at index 0"):
        ilc.update(np.zeros(3), np.array([np.nan, 0, 0]))


def random_lower(N, rng):
    G = np.tril(rng.standard_normal((N, N)), -1)
    return G


def test_norm_optimal_equals_explicit_formula():
    rng = np.random.default_rng(1)
    N = 30
    G = random_lower(N, rng) + np.eye(N)
    Qw = np.diag(rng.uniform(0.5, 2, N))
    R1, R2 = 0.3, np.diag(rng.uniform(0.1, 1, N))
    u, e = rng.standard_normal(N), rng.standard_normal(N)
    M = G.T @ Qw @ G + R1 * np.eye(N) + R2
    expected = np.linalg.solve(M, (G.T @ Qw @ G + R2) @ u + G.T @ Qw @ e)
    np.testing.assert_allclose(NormOptimalILC(G, Q=Qw, R1=R1, R2=R2).update(u, e), expected, rtol=1e-10, atol=1e-12)


def test_norm_optimal_is_the_minimiser():
    """eq. 15: no perturbation of the update lowers the cost."""
    rng = np.random.default_rng(2)
    N = 20
    G = random_lower(N, rng) + 0.5 * np.eye(N)
    u, e = rng.standard_normal(N), rng.standard_normal(N)
    no = NormOptimalILC(G, Q=2.0, R1=0.1, R2=0.5)
    u1 = no.update(u, e)

    def cost(v):
        e1 = e - G @ (v - u)
        return 2.0 * e1 @ e1 + 0.1 * v @ v + 0.5 * (v - u) @ (v - u)

    c = cost(u1)
    for _ in range(20):
        assert cost(u1 + 1e-4 * rng.standard_normal(N)) >= c


def test_norm_optimal_singular_uses_minimum_norm():
    rng = np.random.default_rng(3)
    N = 12
    G = 0.1 * np.tril(rng.standard_normal((N, N)), -1)  # strictly proper: last column zero
    G[np.arange(1, N), np.arange(N - 1)] += 1.0  # dominant subdiagonal: the reachable part is well conditioned
    e = np.r_[0.0, rng.standard_normal(N - 1)]  # e[0] is unreachable
    u1 = NormOptimalILC(G).update(np.zeros(N), e)
    # normal equations square the condition number (~2 here): rounding ~ cond^2 x eps
    assert np.linalg.norm(e - G @ u1) <= 1e-12 * np.linalg.norm(e)
    assert u1[-1] == pytest.approx(0.0, abs=1e-12)


def test_norm_optimal_rejects():
    with pytest.raises(ConfigError, match=r"G must be a square \(N, N\) matrix"):
        NormOptimalILC(np.zeros((3, 2)))
    with pytest.raises(ConfigError, match="R2 must be >= 0"):
        NormOptimalILC(np.eye(3), R2=-1.0)
    with pytest.raises(ConfigError, match=r"Q must be a scalar or an \(3, 3\) matrix"):
        NormOptimalILC(np.eye(3), Q=np.eye(2))
    with pytest.raises(ConfigError, match=r"u_k must have shape \(3,\) to match G"):
        NormOptimalILC(np.eye(3)).update(np.zeros(4), np.zeros(4))
