"""MujocoJoint against the exact plant: the asset, parameter writing, stick, slip and the closed loop.

Tolerances come from MuJoCo's first-order time discretisation (docs/tolerances.md M1-M5): events are resolved within one
timestep dt, so position gaps are O(speed x dt).
"""

import math

import mujoco
import numpy as np
import pytest

from mjilc import AnalyticJoint, ConfigError, JointParams, MujocoJoint
from mjilc.experiments.crosscheck import closed_loop_gap, open_loop_gap, spin_down, stick_slip_torques
from mjilc.plants.mujoco import MujocoSettings, asset_path, joint_inertia

DT = 1e-4


def test_asset_has_the_papers_values_literally():
    text = asset_path().read_text()
    assert 'frictionloss="0.2"' in text and 'damping="0.01"' in text
    m = mujoco.MjModel.from_xml_path(str(asset_path()))
    assert m.nv == 1 and m.nu == 1 and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_HINGE
    assert np.all(m.opt.gravity == 0)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert m.dof_frictionloss[0] == 0.2 and m.dof_damping[0] == 0.01
    assert m.actuator_gear[0, 0] == 1.0 and not m.actuator_ctrllimited[0]
    assert joint_inertia(m) == pytest.approx(0.0094, rel=1e-12)


def test_params_are_written_into_the_model():
    p = JointParams(J=0.05, fc=0.3, fv=0.02)
    j = MujocoJoint(p, 5e-5)
    m = j.model
    assert m.dof_frictionloss[0] == 0.3 and m.dof_damping[0] == 0.02 and m.opt.timestep == 5e-5
    assert tuple(m.dof_solref[0]) == (1e-4, 1.0)  # 2 timesteps: the stiffest refsafe allows
    assert joint_inertia(m) == pytest.approx(0.05, rel=1e-12)


def test_sub_coulomb_torque_does_not_creep():
    # the tuned friction constraint creeps 1.06e-7 rad/s (measured); 1e-5 rad in 1 s (docs/tolerances.md M5)
    j = MujocoJoint()
    j.reset()
    for _ in range(100):
        x, _ = j.step(0.1, 0.01)
    assert abs(x) < 1e-5


def test_default_friction_settings_do_creep():
    """The reason for the asset's settings: with MuJoCo's defaults the joint creeps ~0.01 rad/s (docs/mujoco-friction.md F1)."""
    j = MujocoJoint(settings=MujocoSettings(solref_friction=(0.02, 1.0), solimp_friction=(0.9, 0.95, 0.001, 0.5, 2)))
    j.reset()
    for _ in range(100):
        x, _ = j.step(0.1, 0.01)
    assert x > 1e-3


def test_friction_torque_is_exposed_and_opposes_motion():
    j = MujocoJoint()
    j.reset(0.0, 1.0)
    j.step(0.0, 0.01)
    assert j.friction_torque == pytest.approx(-0.2, abs=1e-3)
    j.reset()
    j.step(0.1, 0.01)  # stuck: friction balances the torque
    assert j.friction_torque == pytest.approx(-0.1, abs=1e-4)


def test_spin_down_final_angle():
    ts, xs = spin_down(JointParams(), 1.0)
    _, _, xm = open_loop_gap(np.zeros(10), 0.01, JointParams(), DT, 0.0, 1.0)
    assert abs(xm - xs) <= DT  # the stop is resolved within one timestep at speeds -> 0


@pytest.mark.parametrize("seed", [0, 1])
def test_open_loop_stick_slip(seed):
    gap, _, _ = open_loop_gap(stick_slip_torques(seed), 0.01, JointParams(), DT)
    assert gap <= 10 * DT  # ~40 events, each within dt at <= 2 rad/s (measured 3e-4..7e-4)


def test_closed_loop_gap_and_first_order():
    g1 = closed_loop_gap(JointParams(), DT, 2.5e-5)
    g2 = closed_loop_gap(JointParams(), DT / 2, 2.5e-5)
    assert g1 <= 1e-4  # 1 dt; measured 0.77 dt with the paper's noise (docs/tolerances.md M1)
    assert 0.8 <= math.log2(g1 / g2) <= 1.2


def test_duration_must_be_whole_number_of_timesteps():
    j = MujocoJoint(timestep=0.003)
    with pytest.raises(ConfigError, match=r"timestep = 0.003 s does not divide duration = 0.01 s"):
        j.step(0.0, 0.01)


@pytest.mark.parametrize(
    "xml, match",
    [
        ("<mujoco><worldbody><body><joint type='slide'/><inertial pos='0 0 0' mass='1'/></body></worldbody></mujoco>",
         "exactly one joint, a hinge"),
        ("<mujoco><worldbody><body><joint name='j' type='hinge'/><inertial pos='0 0 0' mass='1'/></body>"
         "</worldbody></mujoco>", "needs a motor actuator"),
        ("<mujoco><worldbody><body>", "does not load"),
    ],
)
def test_bad_mjcf_rejected(tmp_path, xml, match):
    f = tmp_path / "bad.xml"
    f.write_text(xml)
    with pytest.raises(ConfigError, match=match):
        MujocoJoint(mjcf=f)


def test_custom_mjcf_with_hinge_and_motor(tmp_path):
    f = tmp_path / "ok.xml"
    f.write_text("<mujoco><option gravity='0 0 0'/><worldbody><body name='b'><joint name='q' type='hinge' axis='1 0 0'/>"
                 "<geom type='sphere' size='0.1' contype='0' conaffinity='0'/></body></worldbody>"
                 "<actuator><motor joint='q'/></actuator></mujoco>")
    a, m = AnalyticJoint(), MujocoJoint(mjcf=f)
    a.reset(0, 1.0)
    m.reset(0, 1.0)
    for _ in range(10):
        xa, _ = a.step(0.0, 0.01)
        xm, _ = m.step(0.0, 0.01)
    assert abs(xa - xm) <= 1e-4
