"""Linear theory for the coupled loop against the PUMA 560 (docs/arm-learning.md):

    python -m mjilc.experiments.arm_theory [--duration 2.0] [--iterations 10] [--json out.json]

1. T_u linearised along the reference on the friction-free arm (`mjilc.arm_lifted.linearise`), and the per-axis
   models' block-diagonal T_u (`mjilc.arm_learning.axis_loop_model`, what a per-axis design assumes);
2. sigma_max and rho of M = Q(I - L T_u) for the per-axis conventional design on both (`mjilc.guard.decide`);
3. predicted ||e_k|| (e_k = e_0 - T_u u_k) beside the measured one, for conventional ILC, on the friction-free
   arm without noise, on the arm with the table's friction, and on the friction-free arm under a feed-forward
   whose masses are 1.2 x the plant's (always the friction-free model along the exact trajectory, e_0 measured);
4. per-axis norm-optimal (each joint's own model) against MIMO norm-optimal on the lifted T_u, measured.

The setup of examples/puma560.toml: design-rule PID with ki x 0.01, gravity in the feed-forward.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from ..arm_control import InverseDynamicsFeedForward, cosine_reference, design_pid, start_pose
from ..arm_lifted import LinearisedLoop, guard_ltv, linearise, ltv_iteration_map, predicted_errors
from ..arm_learning import axis_inertia, norm_optimal_for_arm
from ..ilc import ConventionalILC, NormOptimalILC
from ..lifted import lifted_matrix
from ..loop import run_episode
from ..plants.arm import MujocoArm
from ..robots import arm_params

__all__ = ["MIMONormOptimal", "main", "theory"]


class MIMONormOptimal:
    """Norm-optimal ILC (eq. 15) on the whole lifted T_u (N n x N n): the coupling in the model."""

    def __init__(self, loop: LinearisedLoop, *, q: float = 1.0, r2: float = 10.0) -> None:
        self.shape = (loop.N, loop.n)
        self.ilc = NormOptimalILC(loop.tu, Q=q, R1=0.0, R2=r2)

    def update(self, u_k: np.ndarray, e_k: np.ndarray) -> np.ndarray:
        return self.ilc.update(np.asarray(u_k).reshape(-1), np.asarray(e_k).reshape(-1)).reshape(self.shape)


def _measured(plant, ref, ctl_factory, ff, update, iterations: int) -> tuple[np.ndarray, np.ndarray]:
    u = np.zeros((ref.N, plant.n_joints))
    norms, e0 = [], None
    for _ in range(iterations):
        ep = run_episode(plant, ref, controller=ctl_factory(), feedforward=ff, noise_variance=0.0, ilc_input=u)
        e0 = ep.e if e0 is None else e0
        norms.append(float(np.linalg.norm(ep.r - ep.x)))
        u = np.asarray(update(u, ep.e), dtype=float)
    return np.array(norms), np.asarray(e0)


def theory(*, duration: float = 2.0, iterations: int = 10, robot: str = "puma560") -> dict[str, Any]:
    params = arm_params(robot)
    q0 = start_pose(params)
    d0 = design_pid(params, q0)
    d = design_pid(params, q0, kp=list(d0.kp), kd=list(d0.kd), ki=[k * 0.01 for k in d0.ki])
    ref = cosine_reference(params, q0, duration=duration)
    ff = InverseDynamicsFeedForward(params, gravity_in_feedforward=True)
    free = MujocoArm(robot, friction="none")
    loop = linearise(free, ref, controller=d.controller(), feedforward=ff)
    N, n = ref.N, params.n_joints
    ilc = ConventionalILC(T=d.T)
    out: dict[str, Any] = {"N": N, "n": n, "duration": duration}
    # per-axis models, block-diagonal T_u (sample-major)
    per_axis = norm_optimal_for_arm(params, q0, d.controller(), N)
    tu_axis = np.zeros_like(loop.tu)
    for j, m in enumerate(per_axis.models):
        tu_axis[j::n, j::n] = lifted_matrix(m.A, m.B, m.C, N)
    out["coupling"] = {"||T_u - T_u_axis|| / ||T_u||": float(np.linalg.norm(loop.tu - tu_axis, 2) /
                                                              np.linalg.norm(loop.tu, 2))}
    axis_loop = LinearisedLoop(loop.F, loop.H, tu_axis, loop.x0, loop.injection)
    for name, lp in (("ltv", loop), ("per_axis_model", axis_loop)):
        rep = guard_ltv(ilc, lp, dense_max=N * n)
        M = ltv_iteration_map(ilc, lp).dense()
        out[f"guard_{name}"] = {"decision": rep.decision, "sigma_max": rep.figures.get("sigma_max"),
                                "spectral_radius": float(np.max(np.abs(np.linalg.eigvals(M))))}
    # predicted vs measured, conventional ILC
    ff_err = InverseDynamicsFeedForward(params.with_model_error(1.2), gravity_in_feedforward=True)
    for label, plant, f in (("friction_free", free, ff), ("friction", MujocoArm(robot), ff),
                            ("friction_free_mass_error_1.2", free, ff_err)):
        meas, e0 = _measured(plant, ref, d.controller, f, ilc.update, iterations)
        pred = predicted_errors(ilc.update, loop, e0, iterations)
        out[f"conventional_{label}"] = {"measured": meas.tolist(), "predicted": pred.tolist(),
                                        "max_relative_gap": float(np.max(np.abs(pred - meas) / meas))}
    # per-axis vs MIMO norm-optimal, measured on the friction-free arm
    mimo = MIMONormOptimal(loop)
    for label, upd in (("norm_optimal_per_axis", per_axis.update), ("norm_optimal_mimo", mimo.update)):
        meas, e0 = _measured(free, ref, d.controller, ff, upd, iterations)
        pred = predicted_errors(upd, loop, e0, iterations)
        out[label] = {"measured": meas.tolist(), "predicted": pred.tolist()}
    out["inertia_at_start"] = axis_inertia(params, q0).tolist()
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=2.0)
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--json", default="")
    args = p.parse_args(argv)
    out = theory(duration=args.duration, iterations=args.iterations)
    text = json.dumps(out, indent=1)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
