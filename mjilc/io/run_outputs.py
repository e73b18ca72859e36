"""What a run writes for its robot: the one choice of outputs by the number of joints.

Every robot runs the same pipeline (docs/architecture.md); what differs is what its results are shown as, and
that is chosen here, once. The single joint (n = 1, the paper's) writes the paper's figures (Fig. 3, 4 and 5,
friction.png when an approach learns friction) and keeps the documented (N,) form of its files: error_norms.csv,
a summary without per-joint entries, the plant's one friction law in the summary's "plant_friction", the
recording of the joint and its friction. A robot of n joints writes Fig. 4, the per-joint errors, the tool path,
Fig. 4 per joint and the tool-path error per iteration (friction_joints.png when it learns friction) and every
per-joint output (`PER_JOINT_OUTPUTS`).

The writers follow what `run_outputs` names (`mjilc.io.plots.figure_names`, `mjilc.experiments.runner`'s
`per_joint_outputs`, `plant_friction_of`, the summary's "arm" table, `mjilc.io.config.Experiment.arm`); none of
them decides on the number of joints again.

Examples
--------
>>> from mjilc.io.run_outputs import run_outputs
>>> run_outputs(1).figures, run_outputs(1).per_joint
(('fig3.png', 'fig4.png', 'fig5.png'), ())
>>> run_outputs(6).friction_figure, "arm" in run_outputs(6).per_joint
('friction_joints.png', True)
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PER_JOINT_OUTPUTS", "PER_JOINT_STEMS", "RunOutputs", "run_outputs"]

PER_JOINT_STEMS = ("error_norms_per_joint", "tool_path_error")  # a run's per-joint CSVs (n joints)
#: a run's per-joint outputs: its `PER_JOINT_STEMS` CSVs (and each approach's "<stem>_last" summary entry), the
#: summary's "arm" table, the recording of the robot's "bodies" (`mjilc.io.record.write_arm_recording`) and the
#: summary's "plant_friction" as one law per joint (`mjilc.model.friction.PerJointFriction`)
PER_JOINT_OUTPUTS = (*PER_JOINT_STEMS, "arm", "bodies", "plant_friction")


@dataclass(frozen=True)
class RunOutputs:
    """What a run of a robot writes.

    figures: the figures written in order (`mjilc.io.plots.experiment_figures`), before the learned-friction
    figure. friction_figure: the figure of the learned friction, written when an approach learns friction.
    per_joint: the per-joint outputs written (a subset of `PER_JOINT_OUTPUTS`, in its order)."""

    figures: tuple[str, ...]
    friction_figure: str
    per_joint: tuple[str, ...]


_ONE_JOINT = RunOutputs(("fig3.png", "fig4.png", "fig5.png"), "friction.png", ())
_JOINTS = RunOutputs(("fig4.png", "joint_errors.png", "tool_path.png", "fig4_joints.png", "tool_path_norms.png"),
                     "friction_joints.png", PER_JOINT_OUTPUTS)


def run_outputs(n_joints: int) -> RunOutputs:
    """The outputs of a run of a robot with `n_joints` joints (module docstring): the paper's for one joint,
    the per-joint ones for more."""
    return _ONE_JOINT if n_joints == 1 else _JOINTS
