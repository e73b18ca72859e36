"""The linear theory of the loop against measurements: the single joint (`analyze`, the command `mjilc analyze`)
and the arm (`coupled_theory`, `python -m mjilc.experiments.theory`; described at its section below).

`mjilc analyze`: convergence figures of a conventional ILC design, predicted and measured.

Predicted on the friction-free lifted loop (`mjilc.analysis`), decided by the divergence guard (`mjilc.analysis.guard`,
the same report `mjilc run` writes); measured by running the design for 6 trials
on the exact plant, friction-free without noise (where prediction and measurement must agree) and with the
paper's friction and noise (where they differ: Coulomb friction is not a linear system, and the noise sets
a floor).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import criteria as analysis
from ..learning.approach import Approach
from ..control.design import InverseDynamicsFeedForward, cosine_reference, design_pid, start_pose
from ..learning.per_axis import axis_inertia, per_axis_norm_optimal
from ..analysis.linearised import LinearisedLoop, guard_ltv, linearise, ltv_iteration_map, predicted_errors
from ..learning.driver import learn
from ..analysis.guard import guard_conventional
from ..learning.ilc import ConventionalILC, NormOptimalILC
from ..analysis.lifted import lifted_matrix, lifted_tr
from ..control.loop import run_episode
from ..errors import require
from ..io.outputs import prepare_output_dir, write_json
from ..control.feedback import ControllerParams
from ..model.joint import JointParams
from ..plants import AnalyticJoint
from ..plants.arm import MujocoArm
from ..control.reference import paper
from ..model.robot import arm_params


def norm_optimal_contraction(reference, *, params: JointParams = JointParams(),
                             controller: ControllerParams = ControllerParams(), injection: str = "reference",
                             q: float = 1.0, r1: float = 0.0, r2: float = 10.0, iterations: int = 5) -> dict:
    """Predicted contraction of `NormOptimalILC` on its own (friction-free) model, R1 = 0 case.

    e_{k+1} = E e_k with E = I - G M^{-1} G'Q; along the right singular vectors of G (singular values s_i)
    E contracts by r2/(r2 + q s_i^2). Returns the worst case (largest singular value of E on the reachable
    errors: e[0] is never reachable and is left out; it is ~1 because G barely reaches the highest
    frequencies), the best case r2/(r2 + q s_max^2), and the rate over iterations 1..`iterations` for
    `reference` (geometric mean of ||e_{k+1}||/||e_k|| from e_0 = r - T_r r)."""
    N = reference.N
    no = NormOptimalILC.from_loop(N, params=params, controller=controller, injection=injection, Q=q, R1=r1, R2=r2)
    E = no.error_map()
    s_max = float(np.linalg.norm(no.G, 2))
    e = reference.r - lifted_tr(N, params=params, controller=controller, injection=injection) @ reference.r
    u, norms = np.zeros(N), [np.linalg.norm(e)]
    e0 = e
    for _ in range(iterations):
        u = no.update(u, e)
        e = e0 - no.G @ u
        norms.append(np.linalg.norm(e))
    return {"worst": float(np.linalg.norm(E[1:, 1:], 2)), "best": r2 / (r2 + q * s_max**2),
            "predicted_rate": analysis.measured_rate(np.array(norms), 1, iterations)}


def analyze(*, injection: str = "reference", T: float = ControllerParams.T, gamma: float = ConventionalILC.gamma,
            delta: int = ConventionalILC.delta, cutoff: float | None = ConventionalILC.cutoff,
            order: int = ConventionalILC.order, out: str | Path | None = None, force: bool = False,
            params: JointParams = JointParams()) -> dict[str, Any]:
    controller = ControllerParams(T=T)
    ilc = ConventionalILC(T=T, cutoff=cutoff, order=order, gamma=gamma, delta=delta)
    ref = paper(T)
    require(delta < ref.N, f"delta = {delta} must be < N = {ref.N} samples of the reference")
    folder = prepare_output_dir(out, force=force) if out is not None else None
    guard = guard_conventional(ilc, analysis.loop_model(params, controller, injection), ref.N)
    conv = analysis.analyze_conventional(ilc, ref, params=params, controller=controller, injection=injection)
    approach = Approach("conventional", cutoff=cutoff, order=order, gamma=gamma, delta=delta, injection=injection)
    free = learn(approach, plant=AnalyticJoint(JointParams(params.J, 0.0, params.fv)), reference=ref, iterations=6,
                 controller=controller, noise_variance=0.0)
    real = np.mean([learn(approach, plant=AnalyticJoint(params), reference=ref, iterations=6, seed=s,
                          controller=controller).error_norms for s in range(3)], axis=0)
    no = norm_optimal_contraction(ref, params=params, controller=controller, injection=injection)
    no_approach = Approach("norm-optimal", injection=injection)
    no_free = learn(no_approach, plant=AnalyticJoint(JointParams(params.J, 0.0, params.fv)), reference=ref,
                    iterations=6, controller=controller, noise_variance=0.0)
    result = {
        "design": ilc.describe() | {"injection": injection},
        "plant": {"J": params.J, "fc": params.fc, "fv": params.fv},
        **conv.as_dict(),
        "spectral_radius_sensitivity": abs(conv.spectral_radius_deflated_perturbed - conv.spectral_radius_deflated),
        "spectral_radius_sensitivity_definition": "|rho(M_a + E) - rho(M_a)|, M_a = Q(I - L T_u) on the learnable "
                                                  "inputs, E seeded random with ||E||_F = 1e-12",
        "guard": guard.as_dict(),
        "predicted_rate_definition": "geometric mean of ||e_{k+1}||/||e_k|| over iterations 1-5, lifted loop",
        "measured_rate_friction_free": analysis.measured_rate(free.error_norms),
        "measured_rate_paper_plant": analysis.measured_rate(real),
        "measured_rate_paper_plant_definition": "same, mean norms of 3 seeds, f_c and noise of the paper",
        "norm_optimal": {"weights": {"q": no_approach.q, "r1": no_approach.r1, "r2": no_approach.r2},
                         "contraction_worst": no["worst"], "contraction_best": no["best"],
                         "predicted_rate": no["predicted_rate"],
                         "measured_rate_friction_free": analysis.measured_rate(no_free.error_norms)},
    }
    if folder is not None:
        from ..io.plots import convergence_plot

        w = np.linspace(np.pi / T / 4000, np.pi / T, 4000)
        Qm, one_minus, _ = analysis.frequency_criterion(ilc, analysis.loop_model(params, controller, injection), w)
        with np.errstate(divide="ignore"):
            inv_q = 1.0 / Qm
        convergence_plot(w, one_minus, inv_q, folder / "convergence.png", nyquist=np.pi / T)
        write_json(folder / "convergence.json", result)
    return result


def format_result(r: dict[str, Any]) -> str:
    g = r["guard"]
    lines = [
        f"design: {r['design']}",
        f"frequency criterion max_w |Q||1 - L T_u|  = {r['frequency_criterion_max']:.4f}"
        f"  (at w = {r['frequency_criterion_argmax']:.3g} rad/s; < 1: converges)",
        f"spectral radius rho(Q(I - L T_u))         = {r['spectral_radius']:.4f}  (< 1: asymptotic convergence)",
        f"max singular value of Q(I - L T_u)        = {r['max_singular_value']:.4f}  (< 1: monotone in 2-norm)",
    ]
    if r["structural_samples"]:
        lines.append(f"structural samples {r['structural_samples']}: {g['structural_reason']}; on the other "
                     f"{g['learnable_inputs']}:")
        lines.append(f"  rho, learnable inputs                    = {r['spectral_radius_deflated']:.4f}")
        lines.append(f"  max singular value, learnable inputs     = {r['max_singular_value_deflated']:.4f}")
    sens = r["spectral_radius_sensitivity"]
    if sens > 1e-6:
        lines.append(f"ill-conditioned (M is far from normal): a perturbation of norm 1e-12 moves rho from "
                     f"{r['spectral_radius_deflated']:.5f} to {r['spectral_radius_deflated_perturbed']:.5f}, so the "
                     f"computed rho is known to ~{sens:.0e} only")
    lines += [
        f"guard: {g['decision']} by {g['criterion']} = {g['value']:.4f} in {1e3 * g['wall_time_s']:.1f} ms",
        f"predicted final ||e|| (eq. 5, lifted)     = {r['predicted_final_error_norm']:.3e} rad (friction-free)",
        f"predicted rate, iterations 1-5            = {r['predicted_rate']:.4f}",
        f"measured rate, friction-free, no noise    = {r['measured_rate_friction_free']:.4f}",
        f"measured rate, paper plant (f_c, noise)   = {r['measured_rate_paper_plant']:.4f}",
        f"norm-optimal {r['norm_optimal']['weights']}: contraction per direction "
        f"{r['norm_optimal']['contraction_best']:.4f} .. {r['norm_optimal']['contraction_worst']:.4f}; rate 1-5 "
        f"predicted {r['norm_optimal']['predicted_rate']:.4f}, measured {r['norm_optimal']['measured_rate_friction_free']:.4f}",
    ]
    return "\n".join(lines)


# --- the arm (docs/arm-learning.md) -------------------------------------------------------------------------------
#
# Linear theory for the coupled loop against the PUMA 560 (docs/arm-learning.md):
#
#     python -m mjilc.experiments.theory [--duration 2.0] [--iterations 10] [--json out.json]
#
# 1. T_u linearised along the reference on the friction-free arm (`mjilc.analysis.linearised.linearise`), and the per-axis
#    models' block-diagonal T_u (`mjilc.learning.per_axis.axis_loop_model`, what a per-axis design assumes);
# 2. sigma_max and rho of M = Q(I - L T_u) for the per-axis conventional design on both (`mjilc.analysis.guard.decide`);
# 3. predicted ||e_k|| (e_k = e_0 - T_u u_k) beside the measured one, for conventional ILC, on the friction-free
#    arm without noise, on the arm with the table's friction, and on the friction-free arm under a feed-forward
#    whose masses are 1.2 x the plant's (always the friction-free model along the exact trajectory, e_0 measured);
# 4. per-axis norm-optimal (each joint's own model) against MIMO norm-optimal on the lifted T_u, measured.
#
# The setup of examples/puma560.toml: design-rule PID with ki x 0.01, gravity in the feed-forward.

ARM_THEORY_TITLE = "Linear theory for the coupled loop against the PUMA 560 (docs/arm-learning.md)"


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


def coupled_theory(*, duration: float = 2.0, iterations: int = 10, robot: str = "puma560") -> dict[str, Any]:
    """Items 1-4 of the section above for `robot` on `duration` [s] of the cosine reference and `iterations`
    trials, as plain data (lists and floats)."""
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
    per_axis = per_axis_norm_optimal(params, q0, d.controller(), N)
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


def theory_main(argv: list[str] | None = None) -> None:
    """`python -m mjilc.experiments.theory [--duration 2.0] [--iterations 10] [--json out.json]`: `coupled_theory`
    as JSON on stdout (and in --json)."""
    p = argparse.ArgumentParser(description=ARM_THEORY_TITLE)
    p.add_argument("--duration", type=float, default=2.0)
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--json", default="")
    args = p.parse_args(argv)
    out = coupled_theory(duration=args.duration, iterations=args.iterations)
    text = json.dumps(out, indent=1)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text)
    print(text)


arm_theory = coupled_theory  # former name (docs/architecture.md, "Old paths"), kept for old callers

__all__ = ["ARM_THEORY_TITLE", "MIMONormOptimal", "analyze", "coupled_theory", "format_result", "norm_optimal_contraction",
           "theory_main"]
