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
