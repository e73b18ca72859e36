"""One robot description for any number of joints (`mjilc.model.robot.Robot`): the paper's joint is a one-link robot."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import mjilc
from mjilc.errors import ConfigError
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from mjilc.model.joint import JointParams
from mjilc.plants.arm import mjcf_text
from mjilc.plants.mujoco import asset_path
from mjilc.model.robot import ArmParams, Robot, puma560, single_joint, two_link


def test_the_former_name_is_the_class():
    assert ArmParams is Robot and isinstance(puma560(), Robot) and isinstance(two_link(), Robot)
    assert mjilc.Robot is Robot and mjilc.single_joint is single_joint


def test_single_joint_is_the_papers_joint():
    r = single_joint()
    assert r.n_joints == 1 and r.gravity == 0.0
    assert r.joint_params == JointParams()  # J, f_c, f_v of Section 6
    assert r.friction.laws == (Coulomb(),)
    for law in (Stribeck(), AsymmetricCoulomb(), LuGre()):
        assert single_joint(0.02, law).joint_params == law.joint_params(0.02)
        assert single_joint(0.02, law).drives[0].friction is law


def test_joint_params_is_the_inertia_about_the_axis():
    # a link off the axis: J = I_zz + m r^2 + armature (parallel axes), r the centre of mass's distance
    r = single_joint(0.01)
    link = r.links[0].__class__(d=0.3, a=0.2, alpha=0.0, mass=2.0, com=(0.1, 0.0, 0.0), inertia=(1e-3, 2e-3, 3e-3))
    drive = r.drives[0].__class__(armature=0.05, friction=Coulomb())
    off = Robot(name="off_axis", links=(link,), drives=(drive,))
    assert off.joint_params.J == pytest.approx(3e-3 + 2.0 * 0.3 ** 2 + 0.05, rel=1e-15)
    with pytest.raises(ConfigError, match="one-link robot; puma560 has 6 joints"):
        _ = puma560().joint_params
    with pytest.raises(ConfigError, match="J must be > 0"):
        single_joint(0.0)


def test_single_joint_compiles_like_the_bundled_joint():
    # the MJCF generated from the one-link robot and assets/robot_joint.xml: the same inertia, friction, damping
    # and options (the solver settings of both are 2 timesteps and d = 0.9999)
    a = mujoco.MjModel.from_xml_string(mjcf_text(single_joint()))
    b = mujoco.MjModel.from_xml_path(str(asset_path()))
    for m in (a, b):
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        M = np.zeros((1, 1))
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_array_equal(M, [[0.0094]])
    for name in ("dof_frictionloss", "dof_damping", "dof_armature", "dof_solref", "dof_solimp", "body_mass",
                 "body_inertia"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.opt.timestep, a.opt.integrator, tuple(a.opt.gravity)) == (b.opt.timestep, b.opt.integrator,
                                                                         tuple(b.opt.gravity))
