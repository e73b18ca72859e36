"""B-spline fits where the data end: the smoothness penalty acts only on poorly supported coefficients."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from mjilc import ConfigError, config
from mjilc import friction as fr
from mjilc.experiments.runner import simulate

ROOT = Path(__file__).resolve().parents[1]
T = 0.01
t = np.arange(400) * T


def _cosine_speeds(peak: float) -> np.ndarray:
    """The paper reference's velocity shape, peak [rad/s]: v = peak sin(pi t), two periods of 2 s."""
    return peak * np.sin(np.pi * t)


def test_support_closed_forms():
    basis = fr.SignedBSplineBasis(fr.speed_breakpoints())  # 0.1, 0.25, 0.63, 1.6 rad/s; 6 cubic functions
    # the end functions peak at 1; the peaks are the functions' maxima over [0.1, 1.6]
    assert basis.peaks[0] == 1.0 and basis.peaks[-1] == 1.0 and np.all(basis.peaks <= 1.0)
    # data reaching 1.6 rad/s support every coefficient; the paper's 1.571 rad/s reach 0.91 of the last one's peak
    assert fr.supported(basis, basis.regressors(_cosine_speeds(1.6))).all()
    assert fr.supported(basis, basis.regressors(_cosine_speeds(np.pi / 2))).all()
    # the PUMA 560's joint 2 (0.628 rad/s) reaches 0.15 of the fifth function's peak and none of the sixth
    assert fr.supported(basis, basis.regressors(_cosine_speeds(0.628))).tolist() == [True] * 4 + [False] * 2
    asym = fr.SignedBSplineBasis(fr.speed_breakpoints(), symmetric=False)
    s = np.sin(np.pi * t)
    v = np.where(s > 0, 1.6, 0.628) * s  # fast forwards, slow backwards: the branches apart
    assert fr.supported(asym, asym.regressors(v)).tolist() == [True] * 6 + [True] * 4 + [False] * 2
    assert [list(b) for b in asym.branches()] == [list(range(6)), list(range(6, 12))]


def test_no_penalty_and_the_same_arithmetic_where_the_data_cover_every_knot():
    basis = fr.SignedBSplineBasis(fr.speed_breakpoints())
    Phi = basis.regressors(_cosine_speeds(np.pi / 2))
    W1 = 0.0
    assert fr.smoothness_penalty(basis, Phi) is None
    assert fr.penalised(W1, basis, Phi) is W1  # the very same weight: estimate() runs the arithmetic as before
    for other in (fr.CoulombBasis(), fr.CoulombViscousBasis()):  # laws extrapolate by themselves: never penalised
        assert fr.smoothness_penalty(other, other.regressors(_cosine_speeds(0.3))) is None
    assert fr.smoothness_penalty(fr.SignedBSplineBasis(fr.speed_breakpoints(), smoothing=0.0),
                                 basis.regressors(_cosine_speeds(0.628))) is None


def test_an_unsupported_coefficient_is_held_at_its_neighbour_so_the_curve_is_flat_beyond_the_data():
    basis = fr.SignedBSplineBasis(fr.speed_breakpoints())
    v = _cosine_speeds(0.628)
    rng = np.random.default_rng(0)
    Y = 10.0 * np.sign(v) + 8.0 * v + rng.normal(0, 0.5, v.size)  # Coulomb-viscous, noisy [N m]
    Phi = basis.regressors(v)
    W = fr.smoothness_penalty(basis, Phi)
    # rows (3, 4) and (4, 5): theta_4 - theta_3 and theta_5 - theta_4, weight trace(Phi'Phi)/6
    lam = float(np.sum(Phi * Phi)) / 6
    D = np.array([[0, 0, 0, -1, 1, 0], [0, 0, 0, 0, -1, 1]], dtype=float)
    np.testing.assert_allclose(W, lam * D.T @ D, rtol=1e-15, atol=0)
    theta = fr.estimate(Phi, Y, np.zeros(6), W1=fr.penalised(0.0, basis, Phi))
    # theta_5 has no data at all: the penalty alone sets it, equal to theta_4 to rounding (the normal matrix's
    # condition ~1e4 times eps)
    assert abs(theta[5] - theta[4]) <= 1e-9 * abs(theta[4])
    # over the data the curve fits the law to the noise's level (0.5 N m / sqrt(samples per coefficient) ~ 0.1;
    # 0.5 allows the smoothing's bias where data are thin, near 0.628 rad/s)
    model = fr.FrictionModel(basis, theta)
    inside = np.linspace(0.12, 0.6, 50)
    assert np.max(np.abs(model.torque(inside) - (10 + 8 * inside))) <= 0.5
    # beyond the data the curve stays between its value at the data's edge and theta_5: no ringing
    beyond = model.torque(np.linspace(0.628, 2.0, 50))
    edge = model.torque([0.628])[0]
    assert np.all(beyond >= min(edge, theta[5]) - 1e-9) and np.all(beyond <= max(edge, theta[5]) + 1e-9)
    # without the penalty the minimum-norm solution sets the data-free theta_5 to 0: the curve falls to 0 at
    # 1.6 rad/s, beyond the data, instead of being held near its edge value (~15 N m)
    raw = fr.FrictionModel(basis, fr.estimate(Phi, Y, np.zeros(6)))
    assert abs(raw.torque([1.6])[0]) <= 1e-9 and abs(model.torque([1.6])[0] - edge) <= 0.2 * abs(edge)


def test_bad_smoothing_is_refused():
    with pytest.raises(ConfigError, match="smoothing must be >= 0"):
        fr.BSplineBasis((0.0, 1.0), smoothing=-1.0)
    with pytest.raises(ConfigError, match="smoothing must be finite"):
        fr.SignedBSplineBasis((0.1, 1.0), smoothing=float("nan"))
    assert "smoothing" not in fr.SignedBSplineBasis((0.1, 1.0)).describe()  # the default is not written
    assert fr.SignedBSplineBasis((0.1, 1.0), smoothing=0.5).describe()["smoothing"] == 0.5


def _two_step_on_the_arm(extra: dict):
    raw = tomllib.loads((ROOT / "examples" / "puma560.toml").read_text())
    raw["experiment"]["iterations"] = 3  # two-step estimates after trials 0 and 1; then its curves are final
    raw["approach"] = [a for a in raw["approach"] if a["name"] == "two-step"]
    raw.update(extra)
    exp = config.build(raw)
    return exp, simulate(exp)["two-step"]


@pytest.mark.parametrize("extra, joints", [
    ({}, range(6)),  # the example as written: encoder readings
    # the paper's noise (docs/arm-learning.md's second row): there, before the penalty, joint 2's curve reached
    # -4,500 x the table at 1.1 v_max. Joints 4 and 6 reach every knot (no penalty) and their low-speed
    # coefficients ring in this noise (2.6 and 1.1 x): the penalty does not touch fits whose data cover every knot
    ({"sensor": {"kind": "noise", "variance": [2.5e-5]}}, (0, 1, 2, 4)),
])
def test_the_two_step_curve_on_the_arm_stays_within_twice_the_table(extra, joints):
    exp, res = _two_step_on_the_arm(extra)
    robot = exp.arm.params
    for j in joints:
        # the range friction_joints.png draws: 1.1 x the reference's peak speed of the joint
        v_max = 1.1 * np.abs(exp.reference.velocity[:, j]).max()
        v = np.linspace(-v_max, v_max, 801)
        learned = np.abs(res.friction_model[j].torque(v)).max()
        table = np.abs(robot.friction[j].torque(v)).max()
        assert learned <= 2 * table, (j + 1, learned, table)
