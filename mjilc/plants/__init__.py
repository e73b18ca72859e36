"""Plants: what produces the data. One protocol; the exact eq. 28-29 (`AnalyticJoint`), MuJoCo (`MujocoJoint`,
`MujocoPlant` for n joints) and, for richer plant friction (`mjilc.model.friction`: Stribeck, asymmetric Coulomb),
an accurate numerical integration with stick/slip events (`IntegratedJoint`); for LuGre friction (a bristle
state) a stiff integration (`LuGreJoint`); the exact arms (`StickSlipArm`, `ReferenceArm` over `pinocchio`), the
drifting plant (`drift`) and `plant_for`, the one place that chooses the class (`choice`)."""

from __future__ import annotations

from .._lazy import exports as _exports

_EXPORTS = {
    'AnalyticJoint': 'analytic',
    'AsymmetricCoulomb': '..model.friction',
    'Coulomb': '..model.friction',
    'DriftingPlant': 'drift',
    'IntegratedJoint': 'integrated',
    'LuGre': '..model.friction',
    'LuGreJoint': 'lugre',
    'MujocoArm': 'arm',
    'MujocoJoint': 'mujoco',
    'MujocoPlant': 'arm',
    'PLANT_KINDS': 'choice',
    'PerJointFriction': '..model.friction',
    'Plant': '..core',
    'PlantFriction': '..model.friction',
    'ReferenceArm': 'reference',
    'StickSlipArm': 'stickslip',
    'Stribeck': '..model.friction',
    'analytic_plant': 'choice',
    'plant_for': 'choice',
    'plant_friction': '..model.friction',
}

__getattr__, __dir__ = _exports(__name__, _EXPORTS)

__all__ = ['AnalyticJoint', 'AsymmetricCoulomb', 'Coulomb', 'DriftingPlant', 'IntegratedJoint', 'LuGre', 'LuGreJoint', 'MujocoArm', 'MujocoJoint', 'MujocoPlant', 'PLANT_KINDS', 'PerJointFriction', 'Plant', 'PlantFriction', 'ReferenceArm', 'StickSlipArm', 'Stribeck', 'analytic_plant', 'plant_for', 'plant_friction']
