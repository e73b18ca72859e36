"""Parameters are validated once, at construction, with messages naming field, value and unit."""

import math

import pytest

from mjilc import ConfigError, ControllerParams, JointParams


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"J": 0.0}, r"J must be > 0, got 0.0 kg m\^2"),
        ({"J": -1.0}, r"J must be > 0, got -1.0 kg m\^2"),
        ({"J": math.nan}, r"J must be finite, got nan kg m\^2"),
        ({"fc": -0.1}, r"fc must be >= 0, got -0.1 N m"),
        ({"fc": math.inf}, r"fc must be finite, got inf N m"),
        ({"fv": -0.01}, r"fv must be >= 0, got -0.01 N m s/rad"),
        ({"fv": "0.01"}, r"fv must be a real number, got '0.01' N m s/rad"),
        ({"J": True}, r"J must be a real number, got True"),
    ],
)
def test_joint_params_rejected(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        JointParams(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"T": 0.0}, r"T must be > 0, got 0.0 s"),
        ({"T": -0.01}, r"T must be > 0, got -0.01 s"),
        ({"T": math.nan}, r"T must be finite, got nan s"),
        ({"kp": math.inf}, r"kp must be finite, got inf N m/rad"),
        ({"kd": None}, r"kd must be a real number, got None N m s/rad"),
        ({"J_ff": -1.0}, r"J_ff must be >= 0"),
        ({"J_ff": math.nan}, r"J_ff must be finite"),
    ],
)
def test_controller_params_rejected(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ControllerParams(**kwargs)


def test_defaults_are_the_papers_and_frozen():
    j, c = JointParams(), ControllerParams()
    assert (j.J, j.fc, j.fv) == (0.0094, 0.2, 0.01)
    assert (c.kp, c.kd, c.T, c.J_ff) == (12.7, 0.4, 0.01, None)
    assert c.feedforward_inertia(j) == 0.0094
    assert ControllerParams(J_ff=0.01).feedforward_inertia(j) == 0.01
    assert isinstance(JointParams(J=1).J, float)
    with pytest.raises(AttributeError):
        j.J = 1.0  # type: ignore[misc]
    assert issubclass(ConfigError, ValueError)
