"""The structured (Riccati) norm-optimal solver against the dense lifted formula (eq. 15).

Tolerances: both solvers are backward stable; their difference is rounding, ~eps x cond. The dense solve
goes through M = G'QG + R1 + R2 (Cholesky; cond(M) <= ~1e8 for the weights here) or, for R1 = R2 = 0,
through the pseudo-inverse of G (cond(G) ~ 1e4 on the reachable samples at N = 400): 1e-8 relative leaves
a margin of >= 100 over the worst case observed (~1e-11).
"""

import numpy as np
import pytest
from scipy.linalg import solve_triangular

from mjilc import ConfigError
from mjilc.analysis import lifted_tu, loop_model
from mjilc.learning.ilc import DENSE_MAX_N, NormOptimalILC, lifted_matrix
from mjilc.control.feedback import ControllerParams

N = 400
WEIGHTS = [  # (Q, R1, R2)
    (1.0, 0.0, 10.0),  # the learner's default
    (1.0, 0.1, 0.0),  # forgetting only (r1 > 0, r2 = 0)
    (1.0, 0.1, 1.0),
    (2.5, 1e-3, 1e-2),
    (1.0, 0.0, 1e-6),  # nearly the exact inverse: the gains never become stationary within N
    (1.0, 0.0, 0.0),  # the exact inverse (singular M: minimum-norm)
    (0.0, 1.0, 0.0),  # no error weight: u_{k+1} = 0
]


def rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


def data(n, seed):
    rng = np.random.default_rng(seed)
    return 0.01 * rng.standard_normal(n), 0.01 * rng.standard_normal(n)


@pytest.mark.parametrize("injection", ["reference", "torque"])
@pytest.mark.parametrize("q, r1, r2", WEIGHTS)
def test_riccati_equals_dense_on_the_loop(injection, q, r1, r2):
    structured = NormOptimalILC.from_loop(N, injection=injection, Q=q, R1=r1, R2=r2)
    dense = NormOptimalILC.from_loop(N, injection=injection, Q=q, R1=r1, R2=r2, solver="dense")
    assert structured.solver == "riccati" and dense.solver == "dense"
    u, e = data(N, 1)
    np.testing.assert_array_equal(dense.G, lifted_tu(N, injection=injection))
    assert rel(structured.update(u, e), dense.update(u, e)) <= 1e-8
    # the second iteration too (u_k now a learned input)
    u1 = dense.update(u, e)
    assert rel(structured.update(u1, e - dense.G @ (u1 - u)), dense.update(u1, e - dense.G @ (u1 - u))) <= 1e-8


def test_the_stationary_block_path_is_exercised_at_n_400():
    """With R2 = 10 the gains settle within ~50 samples: most of the horizon runs as a fixed system."""
    no = NormOptimalILC.from_loop(N, R2=10.0)
    assert 0 < no.riccati_tail_length < 100


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_exact_inverse_is_the_minimum_norm_solution(injection):
    """R1 = R2 = 0: e_{k+1} = 0 on samples 1..N-1 (e[0] is unreachable) and u_{k+1}[N-1] = 0 (it reaches no
    output; the minimum-norm choice). That is the triangular solve G[1:, :-1] Delta = e[1:]."""
    no = NormOptimalILC.from_loop(N, injection=injection)
    G = lifted_tu(N, injection=injection)
    u, e = data(N, 2)
    u1 = no.update(u, e)
    exact = np.zeros(N)
    exact[:-1] = u[:-1] + solve_triangular(G[1:, :-1], e[1:], lower=True)
    assert u1[-1] == 0.0
    # cond(G[1:, :-1]) ~ 2e3 (reference) / 9e3 (torque): rounding <= cond x eps x a few ~ 1e-11
    assert rel(u1, exact) <= 1e-10
    e1 = e - G @ (u1 - u)
    assert np.linalg.norm(e1[1:]) <= 1e-10 * np.linalg.norm(e)
    dense = NormOptimalILC(G)  # dense, minimum-norm through the pseudo-inverse
    assert rel(u1, dense.update(u, e)) <= 1e-8


def hand_built_G(A, B, C, n):
    G = np.zeros((n, n))
    for i in range(n):
        for j in range(i):
            G[i, j] = C @ np.linalg.matrix_power(A, i - j - 1) @ B
    return G


def random_stable(seed, n=4):
    """A random minimum-phase model (poles and zeros inside |z| < 0.9, relative degree 1) in random
    coordinates: (T A T^-1, T B, C T^-1) of the controllable canonical form of its transfer function."""
    from scipy.signal import tf2ss

    rng = np.random.default_rng(seed)

    def roots(k):
        r = 0.9 * np.sqrt(rng.uniform(size=k)) * np.exp(1j * rng.uniform(0, np.pi, size=k))
        return np.concatenate((r[: k // 2], np.conj(r[: k // 2]), r.real[k // 2 * 2 : k]))

    num = rng.uniform(0.5, 2) * np.real(np.poly(roots(n - 1)))
    A, B, C, _ = tf2ss(num, np.real(np.poly(roots(n))))
    T = rng.standard_normal((n, n)) + n * np.eye(n)
    Ti = np.linalg.inv(T)
    return T @ A @ Ti, (T @ B).ravel(), (C @ Ti).ravel()


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("q, r1, r2", [(1.0, 0.0, 0.5), (1.0, 0.3, 0.0), (3.0, 0.2, 0.7), (1.0, 0.0, 0.0)])
def test_riccati_equals_dense_on_a_random_state_space(seed, q, r1, r2):
    A, B, C = random_stable(seed)
    n = 120
    G = hand_built_G(A, B, C, n)
    structured = NormOptimalILC.from_state_space(A, B, C, n, Q=q, R1=r1, R2=r2, solver="riccati")
    np.testing.assert_allclose(structured.G, G, rtol=1e-12, atol=1e-14)
    u, e = data(n, seed + 10)
    assert rel(structured.update(u, e), NormOptimalILC(G, Q=q, R1=r1, R2=r2).update(u, e)) <= 1e-8


@pytest.mark.parametrize("n", [1, 2, 3])
def test_tiny_horizons(n):
    A, B, C = random_stable(5, n=2)
    G = hand_built_G(A, B, C, n)
    u, e = data(n, 3)
    for q, r1, r2 in [(1.0, 0.0, 0.0), (1.0, 0.2, 0.3), (0.0, 0.0, 0.0)]:
        structured = NormOptimalILC.from_state_space(A, B, C, n, Q=q, R1=r1, R2=r2)
        assert rel(structured.update(u, e), NormOptimalILC(G, Q=q, R1=r1, R2=r2).update(u, e)) <= 1e-10


@pytest.mark.parametrize("q, r1, r2", [(1.0, 0.0, 10.0), (1.0, 0.1, 0.0), (1.0, 0.0, 0.0)])
def test_stationary_shortcut_equals_the_time_varying_recursion_on_a_long_horizon(q, r1, r2):
    """N = 20,000 at T = 0.2 ms (too large for dense): the blocked stationary part against the plain
    time-varying Riccati recursion over the whole horizon. The difference is rounding in the gains'
    convergence test (16 eps relative, amplified by 1/(1 - |closed-loop pole|^2) ~ 1e3) and in the blocks."""
    n = 20_000
    m = loop_model(controller=ControllerParams(T=4.0 / n))
    fast = NormOptimalILC.from_state_space(m.A, m.B, m.C, n, Q=q, R1=r1, R2=r2)
    plain = NormOptimalILC.from_state_space(m.A, m.B, m.C, n, Q=q, R1=r1, R2=r2, stationary=False)
    assert fast.riccati_tail_length < n and plain.riccati_tail_length == n
    u, e = data(n, 4)
    assert rel(fast.update(u, e), plain.update(u, e)) <= 1e-9


def test_long_horizon_never_forms_the_lifted_matrix():
    n = 40_000  # the dense G alone would be 12.8 GB
    no = NormOptimalILC.from_loop(n, controller=ControllerParams(T=4.0 / n), R2=10.0)
    u, e = data(n, 5)
    u1 = no.update(u, e)
    assert u1.shape == (n,) and np.all(np.isfinite(u1))
    assert no._G is None
    with pytest.raises(ConfigError, match=r"G would be a dense 40000 x 40000 matrix \(12\.8 GB\)"):
        no.G
    with pytest.raises(ConfigError, match="error_map"):
        no.error_map()
    assert n > DENSE_MAX_N


def test_apply_G_is_the_lifted_product():
    no = NormOptimalILC.from_loop(N, injection="torque", R2=1.0)
    v = data(N, 6)[0]
    np.testing.assert_allclose(no.apply_G(v), lifted_tu(N, injection="torque") @ v, rtol=1e-12, atol=1e-15)
    dense = NormOptimalILC(lifted_tu(N), R2=1.0)
    np.testing.assert_allclose(dense.apply_G(v), dense.G @ v)


def test_lazy_G_and_error_map_match_dense():
    n = 60
    structured = NormOptimalILC.from_loop(n, R1=0.0, R2=2.0)
    dense = NormOptimalILC.from_loop(n, R1=0.0, R2=2.0, solver="dense")
    assert structured._G is None
    np.testing.assert_allclose(structured.error_map(), dense.error_map(), rtol=1e-12, atol=1e-13)
    assert structured.describe() == {**dense.describe(), "solver": "riccati"}


def test_minimiser_of_the_cost():
    """eq. 15: no perturbation of the structured update lowers the cost."""
    rng = np.random.default_rng(7)
    n = 80
    A, B, C = random_stable(3)
    G = hand_built_G(A, B, C, n)
    q, r1, r2 = 2.0, 0.1, 0.5
    u, e = rng.standard_normal(n), rng.standard_normal(n)
    u1 = NormOptimalILC.from_state_space(A, B, C, n, Q=q, R1=r1, R2=r2).update(u, e)

    def cost(v):
        e1 = e - G @ (v - u)
        return q * e1 @ e1 + r1 * v @ v + r2 * (v - u) @ (v - u)

    c = cost(u1)
    for _ in range(20):
        assert cost(u1 + 1e-4 * rng.standard_normal(n)) >= c


def test_solver_choice():
    assert NormOptimalILC.from_loop(50).solver == "riccati"
    assert NormOptimalILC.from_loop(50, solver="dense").solver == "dense"
    assert NormOptimalILC.from_loop(50, Q=np.eye(50)).solver == "dense"  # "auto" with a matrix weight
    assert NormOptimalILC(lifted_tu(50)).solver == "dense"  # an explicit G
    with pytest.raises(ConfigError, match="solver must be one of"):
        NormOptimalILC.from_loop(50, solver="fast")
    with pytest.raises(ConfigError, match="solver='riccati' needs scalar Q, R1, R2"):
        NormOptimalILC.from_loop(50, R2=np.eye(50), solver="riccati")
    with pytest.raises(ConfigError, match="R1 must be >= 0"):
        NormOptimalILC.from_loop(50, R1=-1.0)


def test_relative_degree_two_with_no_input_weight():
    """C B = 0 and R1 = R2 = 0: more than the last input is undetermined. riccati refuses; auto uses dense."""
    A = np.array([[0.5, 1.0], [0.0, 0.3]])
    B = np.array([0.0, 1.0])
    C = np.array([1.0, 0.0])
    with pytest.raises(ConfigError, match=r"needs C B != 0 .* got C B = 0\.0"):
        NormOptimalILC.from_state_space(A, B, C, 30, solver="riccati")
    auto = NormOptimalILC.from_state_space(A, B, C, 30)
    assert auto.solver == "dense"
    np.testing.assert_allclose(auto.G, lifted_matrix(A, B, C, 30))
    # with any input weight the Riccati recursion is regular again
    G = lifted_matrix(A, B, C, 30)
    u, e = data(30, 8)
    structured = NormOptimalILC.from_state_space(A, B, C, 30, R2=0.01, solver="riccati")
    assert rel(structured.update(u, e), NormOptimalILC(G, R2=0.01).update(u, e)) <= 1e-8


def test_exact_inverse_of_a_non_minimum_phase_model():
    """A zero at z = 2: the exact inverse grows like 2^N. riccati refuses; auto falls back to dense, whose
    pseudo-inverse truncates the unbounded direction."""
    from scipy.signal import tf2ss

    A, B, C, _ = tf2ss([1.0, -2.0], np.poly([0.5, 0.3]))
    A, B, C = A, B.ravel(), C.ravel()
    with pytest.raises(ConfigError, match=r"non-minimum-phase model: the exact inverse grows like 2\^N"):
        NormOptimalILC.from_state_space(A, B, C, 50, solver="riccati")
    assert NormOptimalILC.from_state_space(A, B, C, 50).solver == "dense"
    assert NormOptimalILC.from_state_space(A, B, C, 50, R2=0.1).solver == "riccati"


def test_bad_state_space():
    with pytest.raises(ConfigError, match=r"B must have n = 2 entries"):
        NormOptimalILC.from_state_space(np.eye(2), np.ones(3), np.ones(2), 10)
    with pytest.raises(ConfigError, match="N must be an integer >= 1"):
        NormOptimalILC.from_state_space(np.eye(2), np.ones(2), np.ones(2), 0)
    no = NormOptimalILC.from_loop(10)
    with pytest.raises(ConfigError, match=r"u_k must have shape \(10,\) to match G"):
        no.update(np.zeros(9), np.zeros(9))
