"""The ablation of Section 3 on the PUMA 560: friction learned from u_p = u_fb - u_I + u_fric against the whole
controller output u_c = u_fb + u_fric, with and without the learner's gravity in the feed-forward, with a payload
the model does not know, and with the design rule's integral part or one 100 times slower (docs/arm-learning.md).

    python -m mjilc.experiments.ablation [--estimations 3] [--duration 2.0]

prints, per case, each joint's learned Coulomb levels relative to the table's |G| Tc+- (in %). Twin experiments:
the MuJoCo arm without noise, the asymmetric Coulomb + viscous basis per joint, approach II (model correction
only) for `estimations` trials.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.design import InverseDynamicsFeedForward, cosine_reference, design_pid, start_pose
from ..learning.per_axis import AsymmetricViscousBasis, true_friction_parameters
from ..learning.approach import Approach
from ..learning.driver import Learner, drive
from ..plants.arm import MujocoArm
from ..model.robot import arm_params

__all__ = ["AblationCase", "CASES", "friction_bias", "main"]


@dataclass(frozen=True)
class AblationCase:
    """measurement "u_p" or "u_c"; gravity in the feed-forward; the plant's payload [kg] (unknown to the model);
    the design rule's ki times integral_scale."""

    measurement: str
    gravity_in_feedforward: bool
    payload: float = 0.0
    integral_scale: float = 1.0

    @property
    def label(self) -> str:
        return (f"{self.measurement}, gravity {'in ff' if self.gravity_in_feedforward else 'to u_I'}, "
                f"payload {self.payload:g} kg, ki x {self.integral_scale:g}")


CASES = tuple(AblationCase(m, g, p, s) for s in (1.0, 0.01) for p in (0.0, 2.0) for g in (False, True)
              for m in ("u_p", "u_c"))


def friction_bias(case: AblationCase, *, estimations: int = 3, duration: float = 2.0, robot: str = "puma560"
                  ) -> dict[str, Any]:
    """Learned (fc_pos, fc_neg, fv) per joint after `estimations` trials and their relative errors against the
    table: {"theta": (n, 3), "relative": (n, 3), "error_norms": (estimations + 1,)}."""
    params = arm_params(robot)
    q0 = start_pose(params)
    d = design_pid(params, q0)
    if case.integral_scale != 1.0:
        d = design_pid(params, q0, kp=list(d.kp), kd=list(d.kd), ki=[k * case.integral_scale for k in d.ki])
    plant_params = params.with_model_error(1.0, case.payload) if case.payload else params
    plant = MujocoArm(robot, params=plant_params) if case.payload else MujocoArm(robot)
    ref = cosine_reference(params, q0, duration=duration)
    from ..learning.approach import FrictionLearner

    a = Approach(name="II", friction=FrictionLearner(AsymmetricViscousBasis(), estimations=estimations,
                                                     measurement=case.measurement))
    L = Learner(a, plant=plant, reference=ref, controller=d.controller(),
                feedforward=InverseDynamicsFeedForward(params, gravity_in_feedforward=case.gravity_in_feedforward),
                model=params, noise_variance=0.0)
    drive([L], estimations + 1)
    res = L.result()
    theta = np.array(res.estimates[-1])
    true = np.array([[t["fc_pos"], t["fc_neg"], t["fv"]] for t in true_friction_parameters(params)])
    return {"theta": theta, "relative": theta / true - 1, "error_norms": res.error_norms}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--estimations", type=int, default=3)
    p.add_argument("--duration", type=float, default=2.0)
    args = p.parse_args(argv)
    print("learned Coulomb levels vs the table, (fc_pos, fc_neg) relative error in % per joint; final ||r - x||")
    for case in CASES:
        out = friction_bias(case, estimations=args.estimations, duration=args.duration)
        rel = out["relative"][:, :2] * 100
        cells = "  ".join(f"{a:+6.1f}/{b:+6.1f}" for a, b in rel)
        print(f"{case.label:48s} {cells}  {out['error_norms'][-1]:.4f}")


if __name__ == "__main__":
    main()
