"""`mjilc analyze`: convergence figures of a conventional ILC design, predicted and measured.

Predicted on the friction-free lifted loop (`mjilc.analysis`); measured by running the design for 6 trials
on the exact plant, friction-free without noise (where prediction and measurement must agree) and with the
paper's friction and noise (where they differ: Coulomb friction is not a linear system, and the noise sets
a floor).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import analysis
from ..ilc import ConventionalILC
from ..approach import Approach
from ..driver import learn
from ..errors import require
from ..outputs import prepare_output_dir, write_json
from ..params import ControllerParams, JointParams
from ..plants import AnalyticJoint
from ..reference import paper


def analyze(*, injection: str = "reference", T: float = 0.01, gamma: float = 0.5, delta: int = 2,
            cutoff: float | None = 15.0, order: int = 2, out: str | Path | None = None, force: bool = False,
            params: JointParams = JointParams()) -> dict[str, Any]:
    controller = ControllerParams(T=T)
    ilc = ConventionalILC(T=T, cutoff=cutoff, order=order, gamma=gamma, delta=delta)
    ref = paper(T)
    require(delta < ref.N, f"delta = {delta} must be < N = {ref.N} samples of the reference")
    folder = prepare_output_dir(out, force=force) if out is not None else None
    conv = analysis.analyze_conventional(ilc, ref, params=params, controller=controller, injection=injection)
    approach = Approach("conventional", cutoff=cutoff, order=order, gamma=gamma, delta=delta, injection=injection)
    free = learn(approach, plant=AnalyticJoint(JointParams(params.J, 0.0, params.fv)), reference=ref, iterations=6,
                 controller=controller, noise_variance=0.0)
    real = np.mean([learn(approach, plant=AnalyticJoint(params), reference=ref, iterations=6, seed=s,
                          controller=controller).error_norms for s in range(3)], axis=0)
    no = analysis.norm_optimal_contraction(ref, params=params, controller=controller, injection=injection)
    no_approach = Approach("norm-optimal", injection=injection)
    no_free = learn(no_approach, plant=AnalyticJoint(JointParams(params.J, 0.0, params.fv)), reference=ref,
                    iterations=6, controller=controller, noise_variance=0.0)
    result = {
        "design": ilc.describe() | {"injection": injection},
        "plant": {"J": params.J, "fc": params.fc, "fv": params.fv},
        **conv.as_dict(),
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
        from ..plots import convergence_plot

        w = np.linspace(np.pi / T / 4000, np.pi / T, 4000)
        Qm, one_minus, _ = analysis.frequency_criterion(ilc, analysis.loop_model(params, controller, injection), w)
        with np.errstate(divide="ignore"):
            inv_q = 1.0 / Qm
        convergence_plot(w, one_minus, inv_q, folder / "convergence.png", nyquist=np.pi / T)
        write_json(folder / "convergence.json", result)
    return result


def format_result(r: dict[str, Any]) -> str:
    lines = [
        f"design: {r['design']}",
        f"frequency criterion max_w |Q||1 - L T_u|  = {r['frequency_criterion_max']:.4f}"
        f"  (at w = {r['frequency_criterion_argmax']:.3g} rad/s; < 1: converges)",
        f"spectral radius rho(Q(I - L T_u))         = {r['spectral_radius']:.4f}  (< 1: asymptotic convergence)",
        f"max singular value of Q(I - L T_u)        = {r['max_singular_value']:.4f}  (< 1: monotone in 2-norm)",
        f"predicted final ||e|| (eq. 5, lifted)     = {r['predicted_final_error_norm']:.3e} rad (friction-free)",
        f"predicted rate, iterations 1-5            = {r['predicted_rate']:.4f}",
        f"measured rate, friction-free, no noise    = {r['measured_rate_friction_free']:.4f}",
        f"measured rate, paper plant (f_c, noise)   = {r['measured_rate_paper_plant']:.4f}",
        f"norm-optimal {r['norm_optimal']['weights']}: contraction per direction "
        f"{r['norm_optimal']['contraction_best']:.4f} .. {r['norm_optimal']['contraction_worst']:.4f}; rate 1-5 "
        f"predicted {r['norm_optimal']['predicted_rate']:.4f}, measured {r['norm_optimal']['measured_rate_friction_free']:.4f}",
    ]
    return "\n".join(lines)
