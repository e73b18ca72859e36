"""The lifted model against the simulated loop, and the convergence figures of the paper's design."""

import numpy as np
import pytest

from mjilc import AnalyticJoint, JointParams
from mjilc import reference as refs
from mjilc.analysis import analyze_conventional, lifted_tr, lifted_tu, loop_model
from mjilc.learning.ilc import ConventionalILC
from mjilc.control.loop import run_episode

P0 = JointParams(fc=0.0)


@pytest.mark.parametrize("injection", ["reference", "torque"])
def test_lifted_model_equals_simulation(injection):
    ref = refs.paper()
    u = 0.05 * np.random.default_rng(0).standard_normal(ref.N)
    ep = run_episode(AnalyticJoint(P0), ref, ilc_input=u, injection=injection, noise_variance=0.0)
    Tu = lifted_tu(ref.N, params=P0, injection=injection)
    Tr = lifted_tr(ref.N, params=P0, injection=injection)
    assert np.all(np.triu(Tu) == 0)  # strictly lower triangular: x[n] is sampled before u[n] acts
    # both are exact; they differ by rounding only
    assert np.max(np.abs(Tr @ ref.r + Tu @ u - ep.x)) <= 1e-10


def test_frequency_response_matches_markov_parameters():
    m = loop_model()
    h = m.markov(3000)  # the loop is stable (|eig| < 1), so the impulse response has decayed
    w = np.array([1.0, 10.0, 100.0])
    dft = np.array([np.sum(h * np.exp(-1j * wi * m.T * np.arange(h.size))) for wi in w])
    np.testing.assert_allclose(m.frequency_response(w), dft, rtol=1e-10)
    assert np.max(np.abs(np.linalg.eigvals(m.A))) < 1


@pytest.mark.parametrize("injection, expected", [("reference", 0.50), ("torque", 0.96)])
def test_paper_design_frequency_criterion(injection, expected):
    c = analyze_conventional(ConventionalILC(), refs.paper(), injection=injection)
    # derived 1 - gamma = 0.50 (reference injection), 1 - gamma/K_P = 0.9606 (torque): docs/tolerances.md P1
    assert c.frequency_criterion_max == pytest.approx(expected, abs=0.005)
    assert c.spectral_radius < 1 and c.max_singular_value < 1


def test_measured_norms_equal_lifted_prediction():
    """Friction-free plant, no noise: five iterations of conventional ILC equal the lifted recursion
    u_{k+1} = Q(u_k + L(e0 - T_u u_k)) to 1e-9 relative."""
    ref = refs.paper()
    ilc = ConventionalILC()
    plant = AnalyticJoint(P0)
    N = ref.N
    Tu = lifted_tu(N, params=P0)
    Q, L = ilc.q_matrix(N), ilc.l_matrix(N)
    u = np.zeros(N)
    e0 = run_episode(plant, ref, noise_variance=0.0).e
    e_pred, u_pred = e0, np.zeros(N)
    for _ in range(5):
        ep = run_episode(plant, ref, ilc_input=u, noise_variance=0.0)
        assert np.linalg.norm(ep.e - e_pred) <= 1e-9 * np.linalg.norm(e_pred)
        u = ilc.update(u, ep.e)
        u_pred = Q @ (u_pred + L @ e_pred)
        e_pred = e0 - Tu @ u_pred
