"""`mjilc.plants.plant_for`: the plant class chosen by the robot and the kind, and the `Experiment` that holds
one `Robot` (its former fields `joint`, `friction`, `arm` as read-only aliases). docs/architecture.md."""

from __future__ import annotations

import numpy as np
import pytest

from mjilc.io.config import build, paper_experiment
from mjilc.plants.drift import DriftingPlant, ScheduleDrift
from mjilc.errors import ConfigError
from mjilc.experiments.runner import make_plant
from mjilc.model.friction import AsymmetricCoulomb, Coulomb, LuGre, Stribeck
from mjilc.model.joint import JointParams
from mjilc.plants import (AnalyticJoint, IntegratedJoint, LuGreJoint, MujocoArm, MujocoJoint, MujocoPlant,
                          ReferenceArm, plant_for)
from mjilc.plants.choice import coulomb_or_law
from mjilc.plants.disturbances import DelayedDrive
from mjilc.plants.drive import ClippedDrive
from mjilc.model.robot import single_joint, two_link

J = JointParams()


@pytest.mark.parametrize("law, kind, cls", [
    (Coulomb(), "mujoco", MujocoJoint), (Coulomb(), "analytic", AnalyticJoint), (Coulomb(), "exact", AnalyticJoint),
    (Stribeck(), "analytic", IntegratedJoint), (AsymmetricCoulomb(0.25, 0.15), "analytic", IntegratedJoint),
    (LuGre(), "analytic", LuGreJoint), (Coulomb(), "integrated", IntegratedJoint), (LuGre(), "lugre", LuGreJoint),
    (Stribeck(), "mujoco", MujocoJoint)])
def test_the_single_joint_class_by_kind_and_law(law, kind, cls):
    assert type(plant_for(single_joint(J.J, law), kind)) is cls


def test_a_coulomb_joint_is_handed_over_as_the_plants_default_friction():
    # None, as `Experiment.friction` was for Coulomb friction of the file's f_c, f_v (the plants' default path)
    robot = single_joint(J.J, Coulomb(0.3, 0.02))
    assert coulomb_or_law(robot) is None and plant_for(robot, "mujoco").friction == Coulomb(0.3, 0.02)
    assert plant_for(robot, "mujoco").params == JointParams(J.J, 0.3, 0.02)
    law = Stribeck(fs=0.3)
    assert coulomb_or_law(single_joint(J.J, law)) is law
    assert plant_for(single_joint(J.J, law), "mujoco").friction == law


def test_the_exact_joint_steps_to_the_same_doubles_as_the_class_made_by_hand():
    # the same class on the same JointParams: equal to the last bit (rtol = 0)
    a, b = plant_for(single_joint(0.02, Coulomb(0.3, 0.05)), "analytic"), AnalyticJoint(JointParams(0.02, 0.3, 0.05))
    for u in (0.5, -0.1, 0.31, 0.0, -2.0):
        assert a.step(u, 0.01) == b.step(u, 0.01)


def test_wrappers_around_the_joint():
    robot = single_joint()
    assert type(plant_for(robot, "analytic", delay=2)) is DelayedDrive
    assert type(plant_for(robot, "mujoco", drive_limit=(-1.0, 1.0))) is ClippedDrive
    drifting = plant_for(robot, "analytic", drift=ScheduleDrift(fc=(0.2, 0.3)))
    assert type(drifting) is DriftingPlant


def test_the_arm_class_by_kind():
    # the one MuJoCo class for every n (docs/architecture.md): the arm's is MujocoPlant, the joint's its one-link case;
    # the former constructor MujocoArm builds the same model (same frictionloss, damping, armature, masses)
    arm = plant_for(two_link(), "mujoco")
    assert type(arm) is MujocoPlant and isinstance(plant_for(single_joint(), "mujoco"), MujocoPlant)
    old = MujocoArm("two_link")
    for attr in ("dof_frictionloss", "dof_damping", "dof_armature", "body_mass", "body_inertia", "body_pos"):
        np.testing.assert_array_equal(getattr(arm.model, attr), getattr(old.model, attr), err_msg=attr)
    assert arm.describe() == old.describe()
    robot = two_link()
    ref = plant_for(robot, "analytic")
    assert type(ref) is ReferenceArm and ref.params is robot


@pytest.mark.parametrize("robot, kind, kw, match", [
    (single_joint(), "bogus", {}, "plant must be one of"),
    (single_joint(), "pinocchio", {}, "arms' reference"),
    (single_joint(J.J, Coulomb()), "lugre", {}, "needs a LuGre friction law"),
    (single_joint(J.J, LuGre()), "integrated", {}, "static friction law"),
    (two_link(), "integrated", {}, "single joint's"),
    (two_link(), "mujoco", {"delay": 1}, "single joint's"),
])
def test_refused_with_one_line(robot, kind, kw, match):
    with pytest.raises(ConfigError, match=match):
        plant_for(robot, kind, **kw)


def test_experiment_holds_one_robot_and_the_former_fields_are_aliases():
    exp = paper_experiment(iterations=1)
    assert exp.robot.name == "single_joint" and exp.n_joints == 1
    assert exp.robot.joint_params == J and exp.robot.drives[0].friction == Coulomb(J.fc, J.fv)
    assert exp.joint == J and exp.friction is None and exp.arm is None
    asym = build({"plant": {"friction": "asymmetric", "fc_pos": 0.25, "fc_neg": 0.15}})
    assert asym.friction == AsymmetricCoulomb(0.25, 0.15, J.fv)
    assert isinstance(make_plant(asym, "mujoco"), MujocoJoint) and make_plant(asym, "mujoco").friction == asym.friction
    arm = build({"plant": {"robot": "two_link"}, "reference": {"duration": 0.5}})
    assert arm.robot.name == "two_link" and arm.n_joints == 2
    for view in ("joint", "friction"):  # an arm has no one-joint view: the robot's ConfigError, one line
        with pytest.raises(ConfigError, match="joint_params is the view of a one-link robot; two_link has 2 joints"):
            getattr(arm, view)
    assert arm.arm.robot == "two_link" and arm.arm.params is arm.robot and arm.arm.design is arm.controller
    assert arm.arm.nominal is arm.model and arm.arm.start == arm.start
    np.testing.assert_array_equal(arm.reference.r[0], np.asarray(arm.start))
    with pytest.raises(AttributeError):
        arm.joint = J  # read-only


def test_the_robot_says_which_keys_a_file_may_give():
    with pytest.raises(ConfigError, match="plant.fc is for the single joint"):
        build({"plant": {"robot": "two_link", "fc": 0.3}})
    with pytest.raises(ConfigError, match="noise.per_joint is for an arm"):
        build({"noise": {"per_joint": [1e-6]}})
    # an arm's drive limit is per joint (every joint the same number) and is checked against the arm's need
    assert build({"plant": {"robot": "two_link", "u_max": 500.0}}).drive_limit == (-500.0, 500.0)
    with pytest.raises(ConfigError, match=r"plant.u_max = 0.5 N m excludes the .* N m joint \d needs"):
        build({"plant": {"robot": "two_link", "u_max": 0.5}})
