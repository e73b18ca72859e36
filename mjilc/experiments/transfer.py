"""`mjilc transfer`: what a learned input carries over to motions never seen in learning.

Learn on the paper reference — conventional ILC (20 iterations) and a B-spline friction model (a
`SignedBSplineBasis` over 0.1-1.6 rad/s, two estimation trials) — then run, with no further learning, on references never used in learning. On each
reference the error ||r - x||_2 is measured with PD + FF only, with the learned ILC signal replayed
(resampled in time to the new trial: u(t) interpolated on the training grid, zero past its end), and with
the learned friction model evaluated at the new reference velocity. The ILC signal is a function of time,
fitted to one motion; the friction model is a function of velocity, a property of the joint.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..learning import friction_model as fr
from ..control import reference as refs
from ..errors import require
from ..learning.approach import Approach
from ..learning.driver import learn
from ..control.loop import PAPER_NOISE_VARIANCE, run_episode
from ..io.outputs import prepare_output_dir, write_csv, write_json
from ..control.feedback import ControllerParams
from ..plants import Plant
from ..control.reference import Reference

TRANSFER_SEEDS = 3  # noise realisations per evaluation; the columns share them


def unseen_references(T: float) -> dict[str, Reference]:
    """Motions never used in learning: another amplitude, a faster and a slower period, point-to-point."""
    return {
        "amplitude 0.5 rad": refs.paper(T, amplitude=0.5),
        "faster, period 1.6 s": refs.paper(T, period=1.6, duration=4.0),
        "slower, period 4 s": refs.paper(T, period=4.0, duration=4.0),
        "point-to-point 0.8 rad with dwells": refs.point_to_point(T, distance=0.8, move_time=0.8, dwell=0.4),
    }


def resample(u: np.ndarray, T: float, N: int) -> np.ndarray:
    """u sampled at n T (n < len(u)) evaluated at the new grid n T, n < N: linear interpolation, 0 beyond."""
    t_old = np.arange(u.size) * T
    t_new = np.arange(N) * T
    return np.interp(t_new, t_old, u, left=0.0, right=0.0)


def evaluate(plant: Plant, reference: Reference, *, controller: ControllerParams, noise_variance: float,
             seed: int, u_ilc: np.ndarray | None = None, u_fric: np.ndarray | None = None) -> float:
    """Mean ||r - x||_2 over TRANSFER_SEEDS noise realisations (seeded by (seed, 10_000 + s))."""
    return float(np.mean([run_episode(plant, reference, controller=controller, ilc_input=u_ilc,
                                      friction_feedforward=u_fric, noise_variance=noise_variance,
                                      seed=(seed, 10_000 + s)).error_norm for s in range(TRANSFER_SEEDS)]))


def run_transfer(make_plant: Callable[[], Plant], out: str | Path, *, iterations: int = 20, seed: int = 0,
                 controller: ControllerParams = ControllerParams(), noise_variance: float = PAPER_NOISE_VARIANCE,
                 basis: Any = None, true_friction: Callable | None = None, force: bool = False,
                 plant_name: str = "") -> dict[str, Any]:
    """Learn on the paper reference, evaluate on `unseen_references`; write transfer.csv, transfer.png and
    transfer.json into `out`. Returns the rows and the learned model."""
    require(isinstance(iterations, int) and iterations >= 2, f"iterations must be an integer >= 2, got {iterations!r}")
    folder = prepare_output_dir(out, force=force)
    T = controller.T
    train = refs.paper(T)
    basis = basis or fr.SignedBSplineBasis(fr.speed_breakpoints())
    plant = make_plant()
    ilc = learn(Approach("conventional"), plant=plant, reference=train, iterations=iterations, seed=seed,
                controller=controller, noise_variance=noise_variance)
    param = learn(Approach("parametric", basis=basis, estimations=2), plant=plant, reference=train,
                  iterations=2, seed=seed, controller=controller, noise_variance=noise_variance)
    model = param.friction_model
    rows = []
    for name, ref in {"paper (training)": train, **unseen_references(T)}.items():
        kw = dict(controller=controller, noise_variance=noise_variance, seed=seed)
        pd_only = evaluate(plant, ref, **kw)
        replay = evaluate(plant, ref, u_ilc=resample(ilc.u_ilc, T, ref.N), **kw)
        ff = evaluate(plant, ref, u_fric=model.torque(ref.velocity), **kw)
        rows.append([name, pd_only, replay, ff])
    write_csv(folder / "transfer.csv", ["reference", "pd_only", "ilc_signal", "friction_model"], rows)
    from ..io.plots import transfer_figure

    curves = {"learned B-spline model": model.torque}
    transfer_figure(rows, curves, true_friction, folder / "transfer.png")
    result = {"plant": plant_name, "iterations": iterations, "seed": seed, "noise_variance": noise_variance,
              "evaluation": f"mean ||r - x||_2 [rad] over {TRANSFER_SEEDS} noise seeds",
              "model": model.describe(), "rows": rows,
              "ilc_training_norms": ilc.error_norms.tolist()}
    write_json(folder / "transfer.json", result)
    return result


def format_rows(rows) -> str:
    w = max(len(r[0]) for r in rows)
    out = [f"{'reference':<{w}}  {'PD + FF':>8}  {'ILC replay':>10}  {'friction FF':>11}"]
    for r in rows:
        out.append(f"{r[0]:<{w}}  {r[1]:8.4f}  {r[2]:10.4f}  {r[3]:11.4f}")
    return "\n".join(out)


__all__ = ["TRANSFER_SEEDS", "evaluate", "format_rows", "resample", "run_transfer", "unseen_references"]
