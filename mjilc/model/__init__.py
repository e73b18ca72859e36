"""What the robot is: data only, nothing simulated. `robot` the serial robot of n revolute joints (`Robot`,
`single_joint`, `puma560`, `two_link`, forward kinematics), `joint` the paper's joint parameters (eq. 28-29),
`friction` the plant's friction laws, one per joint, with one sign convention, `sensors` what the loop
measures (docs/architecture.md)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'AsymmetricCoulomb': 'friction',
    'Coulomb': 'friction',
    'Drive': 'robot',
    'GaussianNoise': 'sensors',
    'JointParams': 'joint',
    'LuGre': 'friction',
    'PerJointFriction': 'friction',
    'PlantFriction': 'friction',
    'Robot': 'robot',
    'Sensor': 'sensors',
    'Stribeck': 'friction',
    'forward_kinematics': 'robot',
    'plant_friction': 'friction',
    'puma560': 'robot',
    'single_joint': 'robot',
    'two_link': 'robot',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['AsymmetricCoulomb', 'Coulomb', 'Drive', 'GaussianNoise', 'JointParams', 'LuGre', 'PerJointFriction', 'PlantFriction', 'Robot', 'Sensor', 'Stribeck', 'forward_kinematics', 'plant_friction', 'puma560', 'single_joint', 'two_link']
