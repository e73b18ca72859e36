"""One MuJoCo plant for n joints (`mjilc.plants.arm.MujocoPlant`): one MjSpec editor (`write_friction`,
`write_options`), one asset lookup, one substeps check; `MujocoArm` is its former constructor by name."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjilc.errors import ConfigError
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from mjilc.model.joint import JointParams
from mjilc.plants import arm as arm_module
from mjilc.plants.arm import MujocoArm, MujocoPlant
from mjilc.plants.disturbances import Cogging
from mjilc.plants.mujoco import LUGRE_SETTINGS, MujocoJoint, MujocoSettings, asset_path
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


# --- the one MjSpec editor for every law, cogging and delay, for any n ----------------------------------------

T = 0.01
MODEL_FIELDS = ("dof_frictionloss", "dof_damping", "dof_armature", "dof_solref", "dof_solimp", "jnt_type",
                "actuator_trntype", "actuator_dyntype", "actuator_gaintype", "actuator_biastype", "actuator_gear",
                "actuator_dynprm", "actuator_gainprm", "actuator_biasprm", "actuator_damping", "actuator_delay",
                "actuator_history", "actuator_actadr", "actuator_actnum")


@pytest.mark.parametrize("law, extra", [
    (Stribeck(fs=0.35, vs=0.05), {}),
    (LuGre(), {}),
    (Coulomb(), {"cogging": Cogging(0.02, 6.0, 0.4)}),
    (AsymmetricCoulomb(fc_pos=0.25, fc_neg=0.15), {"delay": 2, "T": T}),
], ids=["stribeck", "lugre", "cogging", "asymmetric-delay"])
def test_every_law_cogging_and_delay_of_the_one_link_plant_are_the_single_joints(law, extra):
    # The one editor (`edit_spec`) writes the single joint of robot_joint.xml and the generated one-link robot:
    # the compiled fields agree exactly, and with the warm start zeroed per sample (MujocoJoint's policy) the two
    # step to the same doubles (rtol = 0: the same model fields and the same MuJoCo calls in the same order).
    joint = MujocoJoint(JointParams(), friction=law, **extra)
    one = MujocoPlant(single_joint(JointParams.J, law), **extra)
    assert isinstance(joint, MujocoPlant) and one.settings == joint.settings  # LuGre: LUGRE_SETTINGS for both
    for name in MODEL_FIELDS:
        np.testing.assert_array_equal(getattr(one.model, name), getattr(joint.model, name), err_msg=name)
    np.testing.assert_array_equal(one.data.qfrc_applied, joint.data.qfrc_applied)
    u = np.random.default_rng(1).uniform(-0.6, 0.6, 60)
    for k in range(u.size):
        one.data.qacc_warmstart[:] = 0.0
        q, qd = one.step([u[k]], T)
        assert (q[0], qd[0]) == joint.step(float(u[k]), T), k
        assert one.friction_torque[0] == joint.friction_torque
    np.testing.assert_array_equal(one.state(), joint.state())  # LuGre: (x, x', z) in both


def test_an_arm_carries_stribeck_and_lugre_joints_written_as_the_single_joints():
    # joint 1 Stribeck, joint 2 LuGre: the LuGre element of joint 2 is the one-link element (same compiled
    # parameters), joint 1's frictionloss starts at f_s (at rest) and follows eq. 6 at its velocity before the
    # last substep; the state is (q, qd, z) and round-trips; Stribeck has no lock-step lanes
    st, lu = Stribeck(fs=0.4, vs=0.05, fc=0.2, fv=0.01), LuGre()
    robot = two_link()
    arm = MujocoPlant(robot, friction=(st, lu))
    one = MujocoPlant(single_joint(JointParams.J, lu))
    lug2 = mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "lugre2")
    # nu counts the controls (the two motors); the LuGre element has no input and one state
    assert lug2 == 2 and arm.model.nu == 2 and arm.model.actuator_trnid.shape[0] == 3 and arm.model.na == 1
    for name in ("actuator_dynprm", "actuator_gainprm", "actuator_biasprm", "actuator_damping", "actuator_dyntype"):
        np.testing.assert_array_equal(getattr(arm.model, name)[lug2], getattr(one.model, name)[1], err_msg=name)
    assert arm.model.dof_frictionloss[0] == st.fs and arm.model.dof_frictionloss[1] == 0.0  # LuGre: on its element
    assert arm.model.dof_damping[1] == 0.0 and arm.model.dof_damping[0] == st.fv
    assert arm.settings == LUGRE_SETTINGS and arm.lockstep() is None
    assert arm.state().shape == (5,)
    arm.set_state([0.1, -0.2, 0.3, 0.4, 1e-4])
    np.testing.assert_array_equal(arm.state(), [0.1, -0.2, 0.3, 0.4, 1e-4])
    arm.reset()
    for _ in range(5):
        q, qd = arm.step([3.0, 0.5], T)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
    # one substep: the level written before it is eq. 6 at the velocity the last sample ended with (the same
    # float operations as the plant's, so exact)
    v = float(arm.data.qvel[0])
    arm.step([3.0, 0.5], arm.timestep)
    w = v / st.vs
    assert abs(v) > 1e-3 and arm.model.dof_frictionloss[0] == st.fc + (st.fs - st.fc) * math.exp(-w * w)
    # LuGre joint's read-out: -(sigma0 z + sigma1 z'), z' = v - sigma0 |v| z / g(v), written out here; 1e-12
    # relative: the plant computes sigma0 z + sigma1 z' + sigma2 v - sigma2 v (two more roundings of ~1e-16)
    z, v2 = float(arm.data.act[0]), float(arm.data.qvel[1])
    g = lu.fc + (lu.fs - lu.fc) * math.exp(-(v2 / lu.vs) ** 2)
    assert arm.friction_torque[1] == pytest.approx(-(lu.sigma0 * z + lu.sigma1 * (v2 - lu.sigma0 * abs(v2) * z / g)),
                                                   rel=1e-12, abs=1e-15)


def test_a_law_mujoco_cannot_represent_is_refused_naming_the_joint():
    from mjilc.model.friction import PlantFriction

    class Odd(Coulomb):
        kind = "odd"

    with pytest.raises(ConfigError, match="joint 1: MuJoCo cannot represent plant friction Odd"):
        MujocoPlant(two_link(), friction=(Coulomb(), Odd()))
    with pytest.raises(ConfigError, match="friction has 1 joints, two_link has 2"):
        MujocoPlant(two_link(), friction=(Coulomb(),))
    with pytest.raises(ConfigError, match="a delay in samples needs T="):
        MujocoPlant(two_link(), delay=1)
    assert issubclass(Odd, PlantFriction)
