"""Former home of the plant friction laws, kept so `from mjilc.plants.joint_friction import ...` keeps working:
the laws now live in `mjilc.model.friction` (docs/architecture.md, "What moved where")."""

from __future__ import annotations

from ..model.friction import (
    KINDS,
    AsymmetricCoulomb,
    Coulomb,
    LuGre,
    PerJointFriction,
    PlantFriction,
    Stribeck,
    as_plant_friction,
    plant_friction,
)

__all__ = ["KINDS", "AsymmetricCoulomb", "Coulomb", "LuGre", "PerJointFriction", "PlantFriction", "Stribeck",
           "as_plant_friction", "plant_friction"]
