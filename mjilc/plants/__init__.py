"""Plants: what produces the data. One protocol; the exact eq. 28-29 (`AnalyticJoint`), MuJoCo (`MujocoJoint`)
and, for richer plant friction (`mjilc.model.friction`: Stribeck, asymmetric Coulomb), an accurate numerical
integration with stick/slip events (`IntegratedJoint`); for LuGre friction (a bristle state) a stiff
integration (`LuGreJoint`)."""

from __future__ import annotations

from ..core import Plant
from ..params import JointParams
from .analytic import AnalyticJoint
from .arm import MujocoArm, MujocoPlant
from .choice import PLANT_KINDS, plant_for
from ..model.friction import (
    AsymmetricCoulomb,
    Coulomb,
    LuGre,
    PerJointFriction,
    PlantFriction,
    Stribeck,
    as_plant_friction,
    plant_friction,
)
from .integrated import IntegratedJoint
from .lugre import LuGreJoint
from .mujoco import MujocoJoint
from .reference_arm import ReferenceArm
from .stickslip import StickSlipArm


def analytic_plant(params: JointParams = JointParams(), friction: PlantFriction | None = None
                   ) -> AnalyticJoint | IntegratedJoint | LuGreJoint:
    """The non-MuJoCo plant for `friction`: `AnalyticJoint` (exact, closed form) for None or Coulomb friction,
    `LuGreJoint` (LSODA, ~1e-11 rad) for LuGre friction, else `IntegratedJoint` (DOP853 with stop events,
    ~1e-11 rad). J comes from `params`; a given `friction` replaces params.fc and params.fv (as in
    `MujocoJoint(..., friction=)`)."""
    fr = as_plant_friction(friction, params)
    if friction is None:
        return AnalyticJoint(params)
    if isinstance(fr, Coulomb):
        return AnalyticJoint(fr.joint_params(params.J))
    if isinstance(fr, LuGre):
        return LuGreJoint(params, fr)
    return IntegratedJoint(params, fr)


__all__ = ["AnalyticJoint", "AsymmetricCoulomb", "Coulomb", "IntegratedJoint", "LuGre", "LuGreJoint", "MujocoArm",
           "MujocoJoint", "MujocoPlant", "PLANT_KINDS", "PerJointFriction", "Plant", "PlantFriction", "ReferenceArm", "StickSlipArm", "Stribeck", "analytic_plant",
           "plant_for", "plant_friction"]
