"""The figures of a run are chosen by the number of joints in `mjilc.io.plots` (docs/architecture.md)."""

from __future__ import annotations

from mjilc import plots


def test_one_joint_draws_the_papers_figures():
    assert plots.figure_names(1, False) == ["fig3.png", "fig4.png", "fig5.png"]
    assert plots.figure_names(1, True) == ["fig3.png", "fig4.png", "fig5.png", "friction.png"]


def test_n_joints_draw_the_arms_figures():
    base = ["fig4.png", "joint_errors.png", "tool_path.png", "fig4_joints.png", "tool_path_norms.png"]
    for n in (2, 6):
        assert plots.figure_names(n, False) == base
        assert plots.figure_names(n, True) == [*base, "friction_joints.png"]
    assert list(plots.ARM_FIGURES) == base[:3]


# --- the one choice of a run's outputs (mjilc.io.run_outputs) and what follows it ---------------------------

def test_the_one_choice_of_outputs_by_the_number_of_joints():
    from mjilc.io.run_outputs import PER_JOINT_OUTPUTS, run_outputs

    one = run_outputs(1)
    assert one.per_joint == () and one.friction_figure == "friction.png"
    for n in (2, 3, 6):
        assert run_outputs(n).per_joint == PER_JOINT_OUTPUTS
        assert run_outputs(n).friction_figure == "friction_joints.png"
    # figure_names is what the choice names, for every n and either friction flag
    for n in (1, 2, 6):
        chosen = run_outputs(n)
        assert plots.figure_names(n, False) == list(chosen.figures)
        assert plots.figure_names(n, True) == [*chosen.figures, chosen.friction_figure]


def test_the_runs_writers_follow_the_choice():
    # the per-joint outputs, the plant's friction as the outputs show it, and the former field Experiment.arm
    # are read from the one choice: one joint has none of the per-joint outputs, one law and no ArmSetup; an
    # arm every per-joint output, PerJointFriction (one law per joint, the same laws) and its ArmSetup
    from mjilc.io.config import build, paper_experiment
    from mjilc.model.friction import PerJointFriction
    from mjilc.experiments.runner import per_joint_outputs, plant_friction_of

    joint = paper_experiment(iterations=2)
    assert per_joint_outputs(joint) == ()
    law = plant_friction_of(joint)
    assert law is joint.robot.drives[0].friction and not isinstance(law, PerJointFriction)
    assert joint.arm is None

    arm = build({"experiment": {"iterations": 2}, "plant": {"robot": "two_link"}})
    assert "arm" in per_joint_outputs(arm) and "plant_friction" in per_joint_outputs(arm)
    laws = plant_friction_of(arm)
    assert isinstance(laws, PerJointFriction)
    assert laws.laws == tuple(d.friction for d in arm.robot.drives)
    assert arm.arm is not None and arm.arm.robot == "two_link"
