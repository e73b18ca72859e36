"""One MuJoCo plant for n joints (`mjilc.plants.arm.MujocoPlant`): one MjSpec editor (`write_friction`,
`write_options`), one asset lookup, one substeps check; `MujocoArm` is its former constructor by name."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.model.friction import AsymmetricCoulomb, Coulomb
from mjilc.model.joint import JointParams
from mjilc.plants import arm as arm_module
from mjilc.plants.arm import MujocoArm, MujocoPlant
from mjilc.plants.mujoco import MujocoJoint, MujocoSettings, asset_path
from mjilc.model.robot import puma560, single_joint, two_link

CASES = [
    (JointParams(), None, MujocoSettings()),
    (JointParams(J=0.02, fc=0.3, fv=0.05), None, MujocoSettings(timestep=5e-5)),
    (JointParams(), AsymmetricCoulomb(fc_pos=0.25, fc_neg=0.15, fv=0.01),
     MujocoSettings(solref_friction=(4e-4, 1.0), noslip_iterations=2, integrator="implicit")),
]


def _mass(m: mujoco.MjModel) -> np.ndarray:
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


@pytest.mark.parametrize("params, friction, settings", CASES, ids=["paper", "other-J-fc-timestep", "asymmetric"])
def test_one_link_plant_compiles_to_the_single_joints_model(params, friction, settings):
    # today's path: assets/robot_joint.xml with J, f_c, f_v and the settings written in (MujocoJoint)
    joint = MujocoJoint(params, settings=settings, friction=friction)
    law = friction if friction is not None else Coulomb.from_joint(params)
    one = MujocoPlant(single_joint(params.J, law), settings=settings)
    a, b = one.model, joint.model
    np.testing.assert_array_equal(_mass(a), _mass(b))
    np.testing.assert_array_equal(_mass(a), [[params.J]])
    for name in ("dof_frictionloss", "dof_damping", "dof_armature", "dof_solref", "dof_solimp", "jnt_type",
                 "actuator_gear", "actuator_gainprm", "actuator_biasprm"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("timestep", "integrator", "noslip_iterations", "gravity", "disableflags"):
        np.testing.assert_array_equal(getattr(a.opt, name), getattr(b.opt, name), err_msg=name)
    np.testing.assert_array_equal(one.data.qfrc_applied, joint.data.qfrc_applied)  # the asymmetric offset


def test_one_link_plant_steps_like_the_single_joint_bit_for_bit():
    # the same model and the same warm-start policy (MujocoJoint starts every sample from a zero warm start, as
    # mujoco.rollout does; MujocoPlant carries it, as MujocoArm did) give the same doubles
    joint, one = MujocoJoint(), MujocoPlant(single_joint())
    u = np.random.default_rng(0).uniform(-0.5, 0.5, 200)
    for k in range(u.size):
        one.data.qacc_warmstart[:] = 0.0
        q, qd = one.step([u[k]], 0.01)
        assert (q[0], qd[0]) == joint.step(float(u[k]), 0.01)


@pytest.mark.parametrize("name, table", [("puma560", puma560), ("two_link", two_link)])
def test_the_former_constructor_is_a_named_one(name, table):
    for old, new in ((MujocoArm(name), MujocoPlant.bundled(name)),
                     (MujocoArm(name, params=table()), MujocoPlant(table())),
                     (MujocoArm(name, mjcf=asset_path(name), timestep=5e-5),
                      MujocoPlant.from_mjcf(asset_path(name), table(), settings=MujocoSettings(timestep=5e-5)))):
        assert isinstance(old, MujocoPlant)
        for attr in ("dof_frictionloss", "dof_damping", "dof_armature", "body_mass", "body_inertia"):
            np.testing.assert_array_equal(getattr(old.model, attr), getattr(new.model, attr), err_msg=attr)
        assert old.model.opt.timestep == new.model.opt.timestep and old.describe() == new.describe()
    assert arm_module.asset_path(name) == asset_path(name)


def test_one_substeps_check_and_bad_inputs():
    with pytest.raises(ConfigError, match=r"does not divide duration = 0.01005 s \(not a whole number of MuJoCo"):
        MujocoPlant(two_link()).step([0.0, 0.0], 0.01005)
    with pytest.raises(ConfigError, match="robot must be a Robot"):
        MujocoPlant("two_link")
    with pytest.raises(ConfigError, match="unknown robot 'puma'"):
        asset_path("puma")
    assert asset_path() == asset_path("single_joint") and asset_path().name == "robot_joint.xml"
