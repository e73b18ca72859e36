"""Beyond the paper: plant friction from experiment files, and what a B-spline model buys over Coulomb."""

import numpy as np
import pytest

from mjilc import ConfigError, config
from mjilc.experiments.runner import make_plant, simulate, true_friction
from mjilc.plants import IntegratedJoint, MujocoJoint


def build(friction, approaches, seed=0, iterations=6, **plant):
    return config.build({"experiment": {"iterations": iterations, "seed": seed},
                         "plant": {"kind": "analytic", "friction": friction, **plant}, "approach": approaches})


def test_plant_friction_from_file():
    exp = build("stribeck", [{"kind": "conventional"}], fs=0.35, vs=0.2)
    assert isinstance(make_plant(exp, "analytic"), IntegratedJoint)
    assert isinstance(make_plant(exp, "mujoco"), MujocoJoint) and make_plant(exp, "mujoco").friction == exp.friction
    assert true_friction(exp)(np.array([1e-9]))[0] == pytest.approx(0.35)  # f_s at 0+
    asym = build("asymmetric", [{"kind": "conventional"}], fc_pos=0.3, fc_neg=0.1)
    np.testing.assert_allclose(true_friction(asym)(np.array([-1.0, 1.0])), [-0.11, 0.31])
    with pytest.raises(ConfigError, match="plant.fs must be >= fc"):
        build("stribeck", [{"kind": "conventional"}], fs=0.1)
    with pytest.raises(ConfigError, match="plant.friction = \"dahl\" must be one of"):
        build("dahl", [{"kind": "conventional"}])


APPROACHES = [{"name": "coulomb", "kind": "parametric", "estimations": 2},
              {"name": "bspline", "kind": "parametric", "estimations": 2, "basis": "signed_bspline"}]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_sided_bspline_beats_coulomb_on_asymmetric_friction(seed):
    two_sided = [APPROACHES[0], {**APPROACHES[1], "symmetric": False}]
    r = simulate(build("asymmetric", two_sided, seed=seed))
    c, b = r["coulomb"].error_norms[2:].mean(), r["bspline"].error_norms[2:].mean()
    # a symmetric model leaves (f_c+ - f_c-)/2 = 0.05 N m uncompensated in each direction: measured 0.112 vs 0.080
    assert b < 0.85 * c


def test_bspline_against_coulomb_on_stribeck_friction():
    """The suggested Stribeck plant (f_s = 0.3, v_s = 0.1 rad/s): the B-spline feed-forward ends level with
    Coulomb's, a little below on average (a deterministic regression of the measured finding: 5 seeds,
    iterations 2-5, B-spline lower in 4 of 5). The hump lives below 0.2 rad/s, where the velocity estimate
    smears the stick-slip at reversals and the learned curve underestimates the friction."""
    cs, bs = [], []
    for seed in range(5):
        r = simulate(build("stribeck", APPROACHES, seed=seed))
        cs.append(r["coulomb"].error_norms[2:].mean())
        bs.append(r["bspline"].error_norms[2:].mean())
    assert np.mean(bs) < np.mean(cs) and sum(b < c for b, c in zip(bs, cs)) >= 3
