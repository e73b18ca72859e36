"""Every default is typed once: a schema key that stands for a dataclass field reads its default from the field
(`Key.owner`), and the paper's joint values are typed in `JointParams` only (the friction laws read them)."""

from __future__ import annotations

import dataclasses

import pytest

from mjilc.plants.drift import ThermalDrift
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.mujoco import MujocoSettings
from mjilc.io.schema import SCHEMA

# written out here, independently of the schema: which key stands for which field
OWNERS = {
    ("plant", "J"): (JointParams, "J"),
    ("plant", "fc"): (Coulomb, "fc"),
    ("plant", "fv"): (Coulomb, "fv"),
    ("plant", "fs"): (Stribeck, "fs"),
    ("plant", "vs"): (Stribeck, "vs"),
    ("plant", "sigma0"): (LuGre, "sigma0"),
    ("plant", "sigma1"): (LuGre, "sigma1"),
    ("plant", "sigma2"): (LuGre, "sigma2"),
    ("plant", "fc_pos"): (AsymmetricCoulomb, "fc_pos"),
    ("plant", "fc_neg"): (AsymmetricCoulomb, "fc_neg"),
    ("plant.mujoco", "timestep"): (MujocoSettings, "timestep"),
    ("plant.mujoco", "integrator"): (MujocoSettings, "integrator"),
    ("plant.mujoco", "solimp_friction"): (MujocoSettings, "solimp_friction"),
    ("plant.mujoco", "noslip_iterations"): (MujocoSettings, "noslip_iterations"),
    ("plant.drift", "C"): (ThermalDrift, "C"),
    ("plant.drift", "R"): (ThermalDrift, "R"),
    ("plant.drift", "theta_amb"): (ThermalDrift, "theta_amb"),
    ("plant.drift", "rest"): (ThermalDrift, "rest"),
    ("plant.drift", "alpha_c"): (ThermalDrift, "alpha_c"),
    ("plant.drift", "alpha_v"): (ThermalDrift, "alpha_v"),
    ("controller", "kp"): (ControllerParams, "kp"),
    ("controller", "kd"): (ControllerParams, "kd"),
    ("controller", "T"): (ControllerParams, "T"),
    ("controller", "J_ff"): (ControllerParams, "J_ff"),
    ("controller", "ki"): (ControllerParams, "ki"),
}


def _default(cls, name):
    value = {f.name: f for f in dataclasses.fields(cls)}[name].default
    return list(value) if isinstance(value, tuple) else value


@pytest.mark.parametrize("where", sorted(OWNERS), ids=lambda w: ".".join(w))
def test_schema_default_is_the_fields(where):
    table, key = where
    cls, name = OWNERS[where]
    k = SCHEMA[table][key]
    assert k.owner == f"{cls.__name__}.{name}"
    assert k.default == _default(cls, name) and type(k.default) is type(_default(cls, name))


def test_every_owned_key_is_listed_here():
    owned = {(t, n) for t, keys in SCHEMA.items() for n, k in keys.items() if k.owner}
    assert owned == set(OWNERS)


def test_the_paper_joint_is_typed_once():
    # the laws' defaults are JointParams's, so changing one value there changes them all
    j = JointParams()
    assert (Coulomb().fc, Coulomb().fv) == (j.fc, j.fv)
    assert (Stribeck().fc, Stribeck().fv, LuGre().fc, LuGre().sigma2) == (j.fc, j.fv, j.fc, j.fv)
    assert AsymmetricCoulomb().fv == j.fv and (LuGre().fs, LuGre().vs) == (Stribeck().fs, Stribeck().vs)
    assert LuGre.for_joint() == LuGre.for_joint(j.J, fc=j.fc, fs=Stribeck.fs, vs=Stribeck.vs, sigma2=j.fv)
