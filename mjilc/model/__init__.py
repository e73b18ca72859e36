"""What the robot is: data only, nothing simulated. `mjilc.model.friction` holds the plant's friction laws, one
per joint (Coulomb, asymmetric Coulomb, Stribeck, LuGre) with one sign convention (docs/architecture.md)."""

from __future__ import annotations

from .friction import (
    AsymmetricCoulomb,
    Coulomb,
    LuGre,
    PerJointFriction,
    PlantFriction,
    Stribeck,
    plant_friction,
)

__all__ = ["AsymmetricCoulomb", "Coulomb", "LuGre", "PerJointFriction", "PlantFriction", "Stribeck",
           "plant_friction"]
