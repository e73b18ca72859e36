"""One friction law per joint, one sign convention (`mjilc.model.friction`): the arm's former forms
(`ArmFriction`, `FrictionTable`, `Drive`'s fields, `ArmParams.friction_torque`) are views of `PerJointFriction`."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, PerJointFriction, Stribeck
from mjilc.plants.arm import FrictionTable, MujocoArm
from mjilc.plants.stickslip import ArmFriction, StickSlipArm
from mjilc.model.robot import puma560, two_link

LAWS = (Coulomb(), Stribeck(), AsymmetricCoulomb(), LuGre())


@pytest.mark.parametrize("law", LAWS, ids=lambda f: f.kind)
def test_one_sign_convention_tau_F_resists_motion(law):
    # tau_F is what J v' = u - tau_F subtracts: positive moving positive, negative moving negative, for every law
    v = np.array([-2.0, -0.3, 0.3, 2.0])
    tau = law.torque(v)
    assert np.all(tau[v > 0] > 0) and np.all(tau[v < 0] < 0)
    assert law.torque(0.0) == 0.0


def test_coulomb_has_the_asymmetric_band_views():
    c, a = Coulomb(fc=0.2, fv=0.01), AsymmetricCoulomb(fc_pos=0.2, fc_neg=0.2, fv=0.01)
    assert (c.fc_pos, c.fc_neg, c.symmetric, c.offset) == (a.fc_pos, a.fc_neg, a.symmetric, a.offset)
    v = np.linspace(-1, 1, 9)
    np.testing.assert_array_equal(c.torque(v), a.torque(v))


def test_former_names_build_the_one_form():
    fv, hi, lo = (0.01, 0.005), (0.2, 0.1), (0.15, 0.12)
    ref = PerJointFriction.from_levels(fv, hi, lo)
    for made in (ArmFriction(fv, hi, lo), FrictionTable(fv, hi, lo)):
        assert type(made) is PerJointFriction and made == ref
    assert ref.laws == (AsymmetricCoulomb(0.2, 0.15, 0.01), AsymmetricCoulomb(0.1, 0.12, 0.005))
    assert ref.describe() == {"fv": list(fv), "fc_pos": list(hi), "fc_neg": list(lo)}  # the summary's form, kept
    np.testing.assert_array_equal(ref.frictionloss, 0.5 * (np.array(hi) + np.array(lo)))
    np.testing.assert_array_equal(ref.offset, 0.5 * (np.array(hi) - np.array(lo)))
    assert FrictionTable.none(3) == PerJointFriction.none(3) and FrictionTable.none(3).fc_pos == (0.0,) * 3
    p = two_link()
    assert FrictionTable.viscous_only(p).fv == tuple(p.damping) and FrictionTable.viscous_only(p).fc_pos == (0, 0)
    assert FrictionTable.of(p) == p.friction


@pytest.mark.parametrize("params", [puma560(), two_link()], ids=lambda p: p.name)
def test_drive_fields_and_friction_torque_are_views_of_the_law(params):
    law = params.friction
    assert law.n_joints == params.n_joints
    np.testing.assert_array_equal(params.damping, law.fv)
    np.testing.assert_array_equal(params.fc_pos, law.fc_pos)
    np.testing.assert_array_equal(params.fc_neg, law.fc_neg)
    for d, f in zip(params.drives, law):
        assert d.friction is f and d.frictionloss == f.symmetric and d.offset == f.offset
    qd = np.random.default_rng(0).normal(size=(20, params.n_joints))
    qd[3] = 0.0
    # the former formula, -(f_v qd + c(sign qd)): the torque friction exerts on the joint, the law's -tau_F
    coulomb = np.where(qd > 0, params.fc_pos, np.where(qd < 0, -params.fc_neg, 0.0))
    np.testing.assert_array_equal(params.friction_torque(qd), -(params.damping * qd + coulomb))
    np.testing.assert_array_equal(law.torque(qd), params.damping * qd + coulomb)


def test_arm_plants_take_one_law_per_joint():
    laws = (Coulomb(fc=0.3, fv=0.1), AsymmetricCoulomb(fc_pos=0.5, fc_neg=0.3, fv=0.2))
    arm = MujocoArm("two_link", friction=laws)
    assert arm.friction == PerJointFriction(laws)
    np.testing.assert_array_equal(arm.model.dof_frictionloss, [0.3, 0.4])
    np.testing.assert_array_equal(arm.model.dof_damping, [0.1, 0.2])
    np.testing.assert_allclose(arm.data.qfrc_applied, [0.0, -0.1], rtol=0, atol=1e-15)  # -(f_c+ - f_c-)/2
    # the one MuJoCo plant takes every law MuJoCo models on any joint (docs/architecture.md; tests/test_mujoco_plant.py):
    # Stribeck's frictionloss starts at the breakaway level f_s; the exact arms keep the static Coulomb laws
    assert MujocoArm("two_link", friction=(Stribeck(), Coulomb())).model.dof_frictionloss[0] == Stribeck().fs
    with pytest.raises(ConfigError, match="stribeck friction is not simulated on an arm"):
        PerJointFriction.coerce((Stribeck(), Coulomb()), 2, table=PerJointFriction(laws), robot="two_link")
    with pytest.raises(ConfigError, match="friction has 1 joints, two_link has 2"):
        MujocoArm("two_link", friction=(Coulomb(),))
    with pytest.raises(ConfigError, match="friction must be 'table', 'none'"):
        MujocoArm("two_link", friction="tabel")
    s = StickSlipArm(lambda q: np.eye(2), lambda q, qd: np.zeros(2), (0.1, 0.2), (0.3, 0.5), (0.3, 0.3))
    assert s.params == PerJointFriction.from_levels((0.1, 0.2), (0.3, 0.5), (0.3, 0.3))
    np.testing.assert_array_equal(s.params.torque(np.array([1.0, -1.0])), [0.1 + 0.3, -0.2 - 0.3])


def test_per_joint_friction_rejects_what_is_not_a_law():
    with pytest.raises(ConfigError, match=r"laws\[1\] must be a PlantFriction"):
        PerJointFriction((Coulomb(), 0.2))
    with pytest.raises(ConfigError, match="fc_pos has 1 values but the arm has 2 joints"):
        PerJointFriction.from_levels((0.1, 0.2), (0.3,), (0.3, 0.3))
    with pytest.raises(ConfigError, match="band views"):
        _ = PerJointFriction((LuGre(), Coulomb())).fc_pos
    assert PerJointFriction((LuGre(), Coulomb())).describe()["laws"][0]["kind"] == "lugre"
