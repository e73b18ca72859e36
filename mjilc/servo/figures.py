"""The servo's figures (PNG): a replay's measured against simulated position per log.

Written with matplotlib's object API (`Figure` + `FigureCanvasAgg`: no pyplot state, no process-wide backend) and
atomically (`mjilc.io.outputs.atomic_write`), like `mjilc.io.plots`; kept beside the servo code so the servo package
stands on its own.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..io.outputs import atomic_write
from .logs import ServoLog

DPI = 120


def replay_figure(log: ServoLog, q_sim: np.ndarray, path: str | os.PathLike, *, title: str) -> Path:
    """Top: measured position, simulated position and the goal [rad] against t [s], torque-off stretches shaded.
    Bottom: the error q_sim - position [mrad]. Returns the written path."""
    fig = Figure(figsize=(8.0, 5.2), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    for a, b in log.torque_off_segments():
        for ax in (top, bottom):
            ax.axvspan(log.t[a], log.t[b - 1], color="0.9", lw=0)
    top.plot(log.t, log.goal, color="0.55", lw=1.0, ls="--", label="goal")
    top.plot(log.t, log.position, color="C0", lw=1.6, label="measured")
    top.plot(log.t, q_sim, color="C3", lw=1.2, label="simulated")
    if log.torque_off_segments():
        top.plot([], [], color="0.9", lw=6, label="torque off")
    top.set(ylabel="position [rad]", title=title)
    top.legend(loc="best", fontsize=8)
    bottom.plot(log.t, 1e3 * (q_sim - log.position), color="C3", lw=1.0)
    bottom.axhline(0.0, color="0.5", lw=0.6)
    bottom.set(xlabel="time t [s]", ylabel="simulated - measured [mrad]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=DPI))
    return Path(path)


__all__ = ["replay_figure"]
